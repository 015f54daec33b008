// The flexarm executable as a user runs it: JSON output, a short paper run, and bad input that
// exits non-zero with a clear message and leaves no output behind.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <csignal>
#include <tuple>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flexarm/schema/problem.hpp"
#include "cli_support.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSource = FLEXARM_SOURCE_DIR;
const std::string kBinary = FLEXARM_BINARY;

using flexarm::testing::CmdResult;
using flexarm::testing::run;
using flexarm::testing::run_shell;
using flexarm::testing::slurp;
using flexarm::testing::scratch;

TEST(Cli, ModelJsonHasTheDocumentedKeysAndTheDeLucaFrequencies) {
  const CmdResult r = run("model " + kSource + "/problems/deluca_siciliano.yaml --json --q 0,0.5,0.001,0,0,0");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"modes", "K", "M", "h"}) EXPECT_TRUE(j.contains(k)) << k;
  ASSERT_EQ(j["modes"].size(), 2u);
  for (const char* k : {"frequencies_hz", "phi_tip", "dphi_tip", "int_rho_phi", "int_rho_x_phi"})
    EXPECT_TRUE(j["modes"][0].contains(k)) << k;
  EXPECT_NEAR(j["modes"][0]["frequencies_hz"][0].get<double>(), 0.48, 0.005);
  EXPECT_NEAR(j["modes"][1]["frequencies_hz"][1].get<double>(), 15.91, 0.005);
  EXPECT_EQ(j["M"].size(), 6u);
  EXPECT_EQ(j["M"][0].size(), 6u);
}

TEST(Cli, ShortPaperRunWritesTheRunDirectory) {
  const fs::path out = scratch("run");
  const CmdResult r = run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"pd.csv", "summary.json", "problem.resolved.yaml", "versions.json", "plots/pd.png",
                        "plots/overlay_e1.png", "plots/payload.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // One gnuplot process draws several scripts: each starts from gnuplot's defaults, so that no range or
  // scale of one (the payload figure's yrange [0:*]) cuts the next (the overlays' negative half).
  for (const auto& e : fs::directory_iterator(out / "plots")) {
    if (e.path().extension() != ".gp") continue;
    std::ifstream gp(e.path());
    std::string first;
    std::getline(gp, first);
    EXPECT_EQ(first, "reset") << e.path();
  }
  std::ifstream s(out / "summary.json");
  const auto j = nlohmann::json::parse(s);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_GT(j["controllers"]["pd"]["integrator"]["steps"].get<long>(), 0);
  // 2 s at 0.01 s: 201 rows plus the header.
  std::ifstream csv(out / "pd.csv");
  long lines = 0;
  std::string line;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 202);
  std::ifstream v(out / "versions.json");
  const auto vj = nlohmann::json::parse(v);
  EXPECT_EQ(vj["sundials"], "6.4.1");
  EXPECT_TRUE(vj.contains("ipopt") && vj.contains("ceres") && vj.contains("nlopt") && vj.contains("cli11"));
  // Tracking within a loose bound of the joint PD (about 5 rad/s bandwidth, slow 10 deg sine).
  EXPECT_LT(j["controllers"]["pd"]["metrics"]["e1"]["max_abs"].get<double>(), 2e-3);
}

// --set KEY=VALUE on every command that reads a problem: the value takes effect, is written into the
// resolved problem beside the results, and a bad one is the file's error naming the key and the value.
TEST(Cli, SetOverridesAProblemValueEverywhereAndIsRecorded) {
  const fs::path d = scratch("set");
  const std::string paper = kSource + "/problems/paper.yaml";
  const CmdResult s = run("simulate " + paper + " --controller pd --t-end 0.2 --no-plots --set plant.payload.mass=0.5 "
                          "--set controllers.pd.kp=[9,0.6] --out " + (d / "sim").string());
  ASSERT_EQ(s.code, 0) << s.out;
  const flexarm::Problem p = flexarm::load_problem((d / "sim" / "problem.resolved.yaml").string());
  EXPECT_EQ(p.plant.payload.mass, 0.5);
  EXPECT_EQ(p.controllers.pd.kp[0], 9.0);
  EXPECT_EQ(p.controllers.pd.kp[1], 0.6);
  // run: the run list itself is a value.
  const CmdResult rr = run("run " + paper + " --set run.controllers=[pd] --t-end 0.2 --no-plots --out " + (d / "run").string());
  ASSERT_EQ(rr.code, 0) << rr.out;
  EXPECT_TRUE(fs::exists(d / "run" / "pd.csv"));
  EXPECT_FALSE(fs::exists(d / "run" / "ct_pid.csv"));
  // model: four times link 2's EI doubles its clamped-mass frequencies.
  auto freq = [&](const std::string& extra) {
    const CmdResult m = run("model " + paper + " --json" + extra);
    EXPECT_EQ(m.code, 0) << m.out;
    return nlohmann::json::parse(m.out)["modes"][1]["frequencies_hz"][0].get<double>();
  };
  EXPECT_NEAR(freq(" --set plant.links[1].EI=1.8456252917742921") / freq(""), 2.0, 1e-9);
  // riccati --plant: the payload reaches the linearisation.
  const CmdResult r0 = run("riccati --plant " + paper + " --json"), r1 = run("riccati --plant " + paper + " --json --set plant.payload.mass=0.5");
  ASSERT_EQ(r0.code, 0) << r0.out;
  ASSERT_EQ(r1.code, 0) << r1.out;
  EXPECT_NE(nlohmann::json::parse(r0.out)["X"], nlohmann::json::parse(r1.out)["X"]);
  // Refused: the payload given twice (both named), an unknown key, a word for a number, no '='.
  const std::vector<std::pair<std::string, std::vector<std::string>>> bad = {
      {"payload_schedule=[{t: 0, mass: 0.3}]", {"given twice", "payload_schedule[0]", "plant.payload", "0.3", "0.157"}},
      {"plant.payload.weight=1", {"--set plant.payload.weight=1", "not in the problem"}},
      {"plant.payload.mass=heavy", {"--set plant.payload.mass=heavy", "holds a number"}},
      {"plant.payload.mass", {"expected KEY=VALUE"}},
  };
  for (const auto& [set, expect] : bad) {
    const CmdResult r = run("simulate " + paper + " --controller pd --t-end 0.2 --no-plots --set '" + set + "' --out " +
                            (d / "bad").string());
    EXPECT_EQ(r.code, 2) << set << "\n" << r.out;
    for (const auto& e : expect) EXPECT_NE(r.out.find(e), std::string::npos) << set << ": " << e << "\n" << r.out;
    EXPECT_FALSE(fs::exists(d / "bad")) << set;
  }
}

TEST(Cli, BadProblemExitsNonZeroAndWritesNothing) {
  const fs::path out = scratch("bad");
  const CmdResult r = run("simulate " + kSource + "/tests/data/bad_problems/negative_EI.yaml --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("plant.links[1].EI"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp-" + std::to_string(0)));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find("bad"), std::string::npos) << e.path();
}

TEST(Cli, BadTorqueProfileNamesRowAndColumn) {
  const fs::path dir = scratch("torque");
  fs::create_directories(dir);
  std::ofstream(dir / "tau.csv") << "t,tau1,tau2\n0,0.1,0\n0.5,abc,0\n";
  const CmdResult r = run("simulate " + kSource + "/problems/deluca_siciliano.yaml --torque " + (dir / "tau.csv").string() +
                    " --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("tau.csv:3: column 'tau1': not a number: 'abc'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Cli, OpenLoopTorqueProfileIsApplied) {
  const fs::path dir = scratch("open");
  fs::create_directories(dir);
  std::ofstream(dir / "tau.csv") << "t,tau1,tau2\n0,0.05,-0.01\n0.5,0,0\n";
  const CmdResult r = run("simulate " + kSource + "/problems/deluca_siciliano.yaml --t-end 1 --torque " +
                    (dir / "tau.csv").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream csv(dir / "out" / "open_loop.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header.rfind("t,theta1,theta2,delta1_1", 0), 0u);
  // First row: t = 0, torque 0.05 on joint 1 already held.
  std::stringstream ss(row);
  std::vector<double> v;
  for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
  EXPECT_DOUBLE_EQ(v[13], 0.05);
  EXPECT_DOUBLE_EQ(v[14], -0.01);
}

TEST(Cli, ShortenedPaperScenarioMatchesTheRecordedSummary) {
  // Regression guard: the five controllers on the paper's arm for 20 s (pick-up at 15 s) against
  // tests/regression/paper_20s_expected.json, written by the same command when the behaviour last
  // changed on purpose. Deterministic (seeded probing), so the tolerance only absorbs round-off.
  const fs::path out = scratch("paper20");
  const CmdResult r = run("run " + kSource + "/problems/paper.yaml --t-end 20 --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream s(out / "summary.json");
  const auto got = nlohmann::json::parse(s);
  std::ifstream e(kSource + "/tests/regression/paper_20s_expected.json");
  const auto want = nlohmann::json::parse(e);
  for (const auto& [name, c] : want.items()) {
    SCOPED_TRACE(name);
    const auto& g = got["controllers"][name];
    EXPECT_EQ(g["status"], "ok");
    for (const auto& [metric, v] : c.items()) {
      const double x = g["metrics"][metric]["rms"].get<double>(), y = v.get<double>();
      EXPECT_NEAR(x, y, 1e-3 * std::abs(y) + 1e-12) << metric;
    }
  }
  EXPECT_EQ(got["controllers"].size(), 5u);
  // The vibration-weighted controllers on the modal state vibrate less than every other controller.
  for (const char* modal : {"lqr", "rl_modal"})
    for (const char* w : {"tip_defl1", "tip_defl2"})
      for (const char* other : {"ct_pid", "adaptive", "rl"})
        EXPECT_LT(got["controllers"][modal]["metrics"][w]["rms"].get<double>(),
                  got["controllers"][other]["metrics"][w]["rms"].get<double>())
            << modal << " " << w << " vs " << other;
  EXPECT_TRUE(fs::exists(out / "lqr_design.json"));
  EXPECT_TRUE(fs::exists(out / "rl_modal_updates.csv"));
  EXPECT_GT(got["controllers"]["rl_modal"]["policy_updates"]["accepted"].get<int>(), 0);
  {
    // Every proposal's reason in words beside its time: empty when accepted, else the refusal's words.
    std::ifstream d(out / "rl_modal_design.json");
    const auto design = nlohmann::json::parse(d);
    const auto& proposals = design["proposals"];
    ASSERT_FALSE(proposals.empty());
    int refused = 0;
    for (const auto& q : proposals) {
      const bool accepted = q["refusal"].get<int>() == 0;
      EXPECT_EQ(q["reason"].get<std::string>().empty(), accepted) << q.dump();
      refused += accepted ? 0 : 1;
    }
    int counted = 0;
    for (const auto& [kind, n] : design["refusals"].items()) counted += n.get<int>();
    EXPECT_EQ(counted, refused);
  }
  // The paper's RL accepts none of its updates on the flexible arm: said, not hidden behind "ok".
  ASSERT_EQ(got["controllers"]["rl"]["warnings"].size(), 1u);
  EXPECT_NE(got["controllers"]["rl"]["warnings"][0].get<std::string>().find("accepted none"), std::string::npos);
  EXPECT_NE(r.out.find("rl         warning: the learner accepted none"), std::string::npos) << r.out;
  EXPECT_TRUE(got["controllers"]["lqr"]["warnings"].empty());
  EXPECT_TRUE(got["controllers"]["rl_modal"]["warnings"].empty());
  // rl_modal's adaptation per payload segment and what its probing costs, in the summary and the text.
  const auto& adapt = got["controllers"]["rl_modal"]["adaptation"];
  ASSERT_EQ(adapt.size(), 2u);  // 0-15 s and, after the pick-up, 15-20 s
  for (const auto& g : adapt) {
    ASSERT_TRUE(g["within_1pct_after_s"].is_number()) << g.dump();
    EXPECT_LT(g["within_1pct_after_s"].get<double>(), 5.0) << g.dump();
    EXPECT_LT(g["gain_error_at_end"].get<double>(), 0.01) << g.dump();
  }
  const auto& probing = got["controllers"]["rl_modal"]["probing"];
  for (int i = 0; i < 2; ++i) {
    const double share = probing["tip_variance_share"][i].get<double>();
    EXPECT_GT(share, 0.0);
    EXPECT_LT(share, 1.0);
  }
  EXPECT_NE(r.out.find("rl_modal probing: rms w1e"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rl_modal gain against each payload's K*"), std::string::npos) << r.out;
}

TEST(Cli, HelpAndVersion) {
  EXPECT_EQ(run("--version").code, 0);
  const CmdResult h = run("--help");
  EXPECT_EQ(h.code, 0);
  for (const char* s : {"model", "simulate", "run"}) EXPECT_NE(h.out.find(s), std::string::npos);
  EXPECT_NE(run("frobnicate").code, 0);
}

// A learner that accepted nothing is said in the table's notes column, not only in a warning below it.
TEST(Cli, TheRunTableNotesWhatOkDoesNotSay) {
  const fs::path d = scratch("notes");
  const CmdResult r = run("run " + kSource + "/problems/paper.yaml --set run.controllers=[rl,pd] --t-end 3 --no-plots --out " +
                          (d / "run").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(d / "run" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_FALSE(j["controllers"]["rl"]["warnings"].empty()) << r.out;
  EXPECT_EQ(j["controllers"]["rl"]["notes"], nlohmann::json::array({"learned nothing"}));
  EXPECT_TRUE(j["controllers"]["pd"]["notes"].empty());
  std::istringstream lines(r.out);
  std::string line, rl_row, pd_row;
  while (std::getline(lines, line)) {
    if (line.rfind("rl ", 0) == 0 && line.find(" ok ") != std::string::npos) rl_row = line;
    if (line.rfind("pd ", 0) == 0 && line.find(" ok ") != std::string::npos) pd_row = line;
  }
  EXPECT_NE(rl_row.find("learned nothing"), std::string::npos) << r.out;
  EXPECT_EQ(pd_row.substr(pd_row.size() - 3), "  -") << r.out;
  EXPECT_NE(r.out.find("notes (warnings below)"), std::string::npos) << r.out;
}

// linearize's zeros are s in rad/s with their sign, right-half-plane ones marked (the tau1 -> tip pair is
// non-minimum-phase: real zeros at +-154.9 and +-588.6 rad/s); the joint angles alone are a configuration.
TEST(Cli, LinearizeZerosKeepTheirSignAndJointAnglesAloneAreAConfiguration) {
  const fs::path d = scratch("linearize_zeros");
  const CmdResult r = run("linearize " + kSource + "/problems/paper.yaml --q 0.3,-0.2 --no-plots --out " + (d / "z").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::istringstream lines(r.out);
  std::string line, tip;
  while (std::getline(lines, line))
    if (line.find("tau1_tip_defl2") != std::string::npos) tip = line;
  EXPECT_NE(tip.find(" (RHP)"), std::string::npos) << r.out;
  EXPECT_NE(tip.find("+154.8"), std::string::npos) << tip;
  EXPECT_NE(tip.find("-154.8"), std::string::npos) << tip;
  EXPECT_EQ(tip.find(" Hz"), std::string::npos) << tip;
  EXPECT_NE(r.out.find("zeros per input-output pair, s [rad/s]"), std::string::npos) << r.out;
  const CmdResult far = run("linearize " + kSource + "/problems/paper.yaml --q 0,4 --no-plots --out " + (d / "far").string());
  EXPECT_EQ(far.code, 2) << far.out;
  EXPECT_NE(far.out.find("--q: the initial angle of joint 2"), std::string::npos) << far.out;
}

// A mistyped option or command gets the nearest real one (exit 2 as before); a word nothing is near
// gets no guess.
TEST(Cli, AMistypedOptionOrCommandGetsTheNearestOne) {
  const std::string paper = kSource + "/problems/paper.yaml";
  const CmdResult o = run("simulate " + paper + " --t-edn 1 --no-plots");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.out.find("did you mean --t-end? (flexarm simulate has no option --t-edn)"), std::string::npos) << o.out;
  const CmdResult e = run("linearize " + paper + " --output=theta1");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.out.find("did you mean --outputs?"), std::string::npos) << e.out;
  const CmdResult c = run("simualte " + paper);
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.out.find("did you mean 'simulate'?"), std::string::npos) << c.out;
  const CmdResult n = run("simulate " + paper + " --frobnicate 3");
  EXPECT_EQ(n.code, 2);
  EXPECT_EQ(n.out.find("did you mean"), std::string::npos) << n.out;
}

}  // namespace

namespace {

TEST(Cli, RiccatiJsonHasTheDocumentedKeys) {
  const std::string f = (flexarm::testing::shared_data() / "rl/subudhi_double_integrator.json").string();
  FLEXARM_REQUIRE_DATA(f);
  const CmdResult r = run("riccati " + f + " --method all --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"status", "X", "K", "closed_loop_eigenvalues", "residual_rel", "stabilizing", "method", "methods"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["status"], "ok");
  EXPECT_NEAR(j["K"][0][2].get<double>(), std::sqrt(3.0), 1e-12);
  for (const char* m : {"schur", "qz", "newton", "ipopt-p", "ipopt-gain"}) {
    EXPECT_EQ(j["methods"][m]["status"], "ok") << m;
    EXPECT_LE(j["methods"][m]["agreement_rel"].get<double>(), 1e-9) << m;
  }
}

TEST(Cli, RiccatiBadInputNamesTheKey) {
  const fs::path dir = scratch("ric");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.json") << R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1, 2]]})";
  const CmdResult r = run("riccati " + (dir / "bad.json").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("key 'R' is 1x2, expected 1x1"), std::string::npos) << r.out;
  std::ofstream(dir / "unstab.json") << R"({"A": [[1, 0], [0, 1]], "B": [[1], [0]], "Q": [[1, 0], [0, 1]], "R": [[1]]})";
  const CmdResult u = run("riccati " + (dir / "unstab.json").string());
  EXPECT_EQ(u.code, 3) << u.out;
  EXPECT_NE(u.out.find("not stabilisable"), std::string::npos) << u.out;
}

TEST(Cli, RiccatiOfTheLinearisedArm) {
  const CmdResult r = run("riccati --plant " + kSource + "/problems/paper.yaml --linearize-at 0.1,0.2,0,0,0,0 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["X"].size(), 12u);
  EXPECT_TRUE(j["stabilizing"].get<bool>());
}

TEST(Cli, RiccatiOfTheLinearisedArmTakesQAndRFromTheProblemFile) {
  // The paper's problem with an lqr key: the full 12-state Q (diagonal) and R; a wrong size is refused
  // with the key named, and nothing else changes.
  const fs::path dir = scratch("ric_lqr");
  fs::create_directories(dir);
  std::ifstream src(kSource + "/problems/paper.yaml");
  const std::string paper((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  std::ofstream(dir / "lqr.yaml") << paper << "\nlqr: {Q: [100, 100, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0], R: [1, 1]}\n";
  const CmdResult r = run("riccati --plant " + (dir / "lqr.yaml").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NE(j["weights"].get<std::string>().find("key 'lqr'"), std::string::npos);
  // Without the key: controllers.lqr's weights when the problem defines that controller (paper.yaml
  // does), else controllers.rl's (Q = 1 on the joints); Q = 100 on the angles raises rl's angle gains.
  const CmdResult v = run("riccati --plant " + kSource + "/problems/paper.yaml --json");
  ASSERT_EQ(v.code, 0) << v.out;
  EXPECT_NE(nlohmann::json::parse(v.out)["weights"].get<std::string>().find("controllers.lqr"), std::string::npos);
  // paper.yaml without its modal controllers: drop the lqr line, and everything from rl_modal on
  // (sensors and run follow it), then run the paper's three.
  std::string no_lqr = paper;
  const auto lqr_at = no_lqr.find("  lqr: {weights: vibration");
  ASSERT_NE(lqr_at, std::string::npos);
  no_lqr.erase(lqr_at, no_lqr.find('\n', lqr_at) + 1 - lqr_at);
  no_lqr.erase(no_lqr.find("  rl_modal: {"));
  no_lqr += "run: {controllers: [ct_pid, adaptive, rl]}\n";
  std::ofstream(dir / "no_lqr.yaml") << no_lqr;
  const CmdResult d = run("riccati --plant " + (dir / "no_lqr.yaml").string() + " --json");
  ASSERT_EQ(d.code, 0) << d.out;
  const auto jd = nlohmann::json::parse(d.out);
  EXPECT_NE(jd["weights"].get<std::string>().find("controllers.rl"), std::string::npos);
  EXPECT_GT(std::abs(j["K"][0][0].get<double>()), 5 * std::abs(jd["K"][0][0].get<double>()));
  std::ofstream(dir / "bad.yaml") << paper << "\nlqr: {Q: [1, 1, 1], R: [1, 1]}\n";
  const CmdResult b = run("riccati --plant " + (dir / "bad.yaml").string());
  EXPECT_EQ(b.code, 2) << b.out;
  EXPECT_NE(b.out.find("lqr.Q"), std::string::npos) << b.out;
}

TEST(Cli, RiccatiJsonOfAFailedMethodIsStillJson) {
  // DAREX 1.4 has a singular R and a known X: ipopt-gain refuses it; the JSON says why (exit 3).
  const std::string f = (flexarm::testing::shared_data() / "riccati/darex/darex_1_4.json").string();
  FLEXARM_REQUIRE_DATA(f);
  const CmdResult r = run("riccati " + f + " --method ipopt-gain --json");
  EXPECT_EQ(r.code, 3) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NE(j["status"].get<std::string>(), "ok");
  EXPECT_FALSE(j.contains("relerr_X_known"));
}

TEST(Cli, LearnReachesTheRiccatiSolutionAndWritesItsRunDirectory) {
  const std::string f = (flexarm::testing::shared_data() / "rl/subudhi_double_integrator.json").string();
  FLEXARM_REQUIRE_DATA(f);
  const fs::path out = scratch("learn");
  const CmdResult r = run("learn " + f + " --json --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  ASSERT_TRUE(j["algorithms"].contains("off-policy")) << r.out;  // the default learner in continuous time
  const auto& a = j["algorithms"]["off-policy"];
  for (const char* k : {"status", "P", "K", "P_star", "K_star", "rel_err_P", "rel_err_K", "iterations"})
    EXPECT_TRUE(a.contains(k)) << k;
  // The goal for the default learner: 1e-8 within 5 policy iterations and 100 samples.
  EXPECT_LE(a["rel_err_P"].get<double>(), 1e-8);
  EXPECT_NEAR(a["K"][0][2].get<double>(), std::sqrt(3.0), 1e-8);
  int reached = 0;
  for (const auto& it : a["iterations"])
    if (!reached && it["rel_err_P"].get<double>() <= 1e-8) reached = it["iteration"].get<int>();
  EXPECT_GE(reached, 1);
  EXPECT_LE(reached, 5);
  EXPECT_LE(a["samples_to_1e-8"].get<long>(), 100);
  for (const char* file : {"trace.csv", "summary.json", "problem.resolved.yaml", "versions.json"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  // The resolved problem reproduces the run exactly (same seed, same data).
  const fs::path again = scratch("learn_again");
  const CmdResult r2 = run("learn " + (out / "problem.resolved.yaml").string() + " --json --no-plots --out " +
                           again.string());
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_EQ(nlohmann::json::parse(r2.out)["algorithms"]["off-policy"]["K"], a["K"]);
}

TEST(Cli, LearnBadInputExitsWithTheKeyAndWritesNothing) {
  const fs::path dir = scratch("learn_bad");
  fs::create_directories(dir);
  std::ofstream(dir / "k0.yaml") << "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n"
                                    "initial_gain_K0: [[-1, 0]]\n";
  const fs::path out = dir / "out";
  const CmdResult r = run("learn " + (dir / "k0.yaml").string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("initial_gain_K0"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  std::ofstream(dir / "size.yaml") << "A: [[0, 1], [0, 0]]\nB: [[0], [1], [2]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n";
  const CmdResult s = run("learn " + (dir / "size.yaml").string() + " --out " + out.string());
  EXPECT_EQ(s.code, 2) << s.out;
  EXPECT_NE(s.out.find("key 'B'"), std::string::npos) << s.out;
  std::ofstream(dir / "few.yaml") << "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n"
                                     "initial_gain_K0: [[1, 1]]\nlearn: {samples: 3}\n";
  const CmdResult f = run("learn " + (dir / "few.yaml").string() + " --out " + out.string());
  EXPECT_EQ(f.code, 2) << f.out;
  EXPECT_NE(f.out.find("learn.samples"), std::string::npos) << f.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, LearnOnTheRigidArmFindsTheGainOfTheErrorDynamicsItReallyHas) {
  // Payload mismatch (the arm carries 0.357 kg, the inner loop assumes 0.157 kg): Q-learning on the
  // recorded error dynamics matches the DARE of the model identified from the same data, not the
  // nominal double integrator's.
  const CmdResult r = run("learn " + kSource + "/problems/learn/rigid_payload_mismatch.yaml --json --no-plots --out " +
                          scratch("learn_rigid").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& q = j["algorithms"]["q-learning"];
  EXPECT_LE(q["identified_model"]["one_step_residual_rel"].get<double>(), 1e-3);
  EXPECT_LE(q["identified_model"]["rel_err_K"].get<double>(), 1e-2);
  EXPECT_GE(q["rel_err_K"].get<double>(), 0.1);
}

TEST(Cli, LearnOnTheFlexibleArmsModalStateTracksHewerAndEndsNearTheDare) {
  // 5 s of the nonlinear arm at rest (0.357 kg) under the joint PD + 2 % probing, the true modal state:
  // every Q-learning iterate follows Hewer's on the physics' linearisation and on the identified model,
  // and the last is within 1 % of the DARE; not within the 1e-3 that `learn` calls ok, so exit 3.
  const CmdResult r = run("learn " + kSource + "/problems/learn/tlfm_modal.yaml --json --no-plots --out " +
                          scratch("learn_modal").string());
  EXPECT_EQ(r.code, 3) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& q = j["algorithms"]["q-learning"];
  EXPECT_LE(q["identified_model"]["one_step_residual_rel"].get<double>(), 1e-4);
  EXPECT_LE(q["rel_err_K"].get<double>(), 1e-2);
  EXPECT_LE(q["identified_model"]["rel_err_K"].get<double>(), 1e-2);
  ASSERT_GE(q["iterations"].size(), 5u);
  for (const auto& it : q["iterations"]) {
    EXPECT_LE(it["rel_dev_K_newton"].get<double>(), 2e-2) << it["iteration"];
    EXPECT_LE(it["rel_dev_K_newton_identified"].get<double>(), 2e-2) << it["iteration"];
  }
  EXPECT_EQ(q["K"].size(), 2u);
}

TEST(Cli, LearnFromACsvLogReachesTheDareOfThePlantThatProducedIt) {
  // A log of x+ = A x + B u under u = -K0 x + noise (2 states, 1 input): q-learning on it reaches the DARE
  // of (A, B), which is also what least squares identifies from the log.
  const fs::path dir = scratch("learn_csv");
  fs::create_directories(dir);
  std::mt19937 g(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  double x0 = 1.0, x1 = 0.0;
  {
    std::ofstream f(dir / "log.csv");
    f << "t,pos,vel,force\n";
    f.precision(17);
    for (int k = 0; k <= 60; ++k) {
      const double u = -(1.0 * x0 + 1.5 * x1) + noise(g);
      f << 0.1 * k << "," << x0 << "," << x1 << "," << u << "\n";
      const double n0 = x0 + 0.1 * x1 + 0.005 * u, n1 = x1 + 0.1 * u;
      x0 = n0;
      x1 = n1;
    }
  }
  std::ofstream(dir / "p.yaml") << "time_domain: discrete\nA: [[1, 0.1], [0, 1]]\nB: [[0.005], [0.1]]\n"
                                   "Q: [[1, 0], [0, 1]]\nR: [[1]]\ninitial_gain_K0: [[1.0, 1.5]]\n"
                                   "csv: {file: log.csv, states: [pos, vel], inputs: [force]}\n";
  const CmdResult r = run("learn " + (dir / "p.yaml").string() + " --json --no-plots --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& q = j["algorithms"]["q-learning"];
  EXPECT_LE(q["rel_err_P"].get<double>(), 1e-8) << r.out;
  EXPECT_LE(q["rel_err_K"].get<double>(), 1e-8) << r.out;
  EXPECT_LE(q["identified_model"]["rel_err_K"].get<double>(), 1e-8);
  // A bad cell names the row and the column.
  std::ofstream(dir / "log.csv", std::ios::app) << "6.1,0.5,abc,0\n";
  const CmdResult b = run("learn " + (dir / "p.yaml").string() + " --out " + (dir / "out2").string());
  EXPECT_EQ(b.code, 2) << b.out;
  EXPECT_NE(b.out.find("log.csv:63: column 'vel': not a number: 'abc'"), std::string::npos) << b.out;
  EXPECT_FALSE(fs::exists(dir / "out2"));
}

}  // namespace

namespace flexarm {
namespace {

TEST(Cli, IdentifyModalOnTheDaisyRobotArmWritesItsRunDirectory) {
  const std::string f = (flexarm::testing::shared_data() / "daisy_robot_arm/robot_arm.dat").string();
  FLEXARM_REQUIRE_DATA(f);
  const fs::path out = scratch("identify_arm");
  const CmdResult r = run("identify " + f + " --modal 2 --columns u,y --json --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"status", "parameters", "fit_percent", "vaf_percent", "frequencies_per_sample", "damping",
                        "protocol", "split_record", "singular_values", "uncertainty"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["status"], "ok");
  EXPECT_GE(j["fit_percent"]["y"].get<double>(), 96.43);
  EXPECT_GE(j["vaf_percent"]["y"].get<double>(), 99.8);
  EXPECT_NEAR(j["frequencies_per_sample"][1].get<double>(), 0.1267, 5e-4);
  EXPECT_GT(j["parameters"]["mode2.damping"]["sigma"].get<double>(), 0.0);
  EXPECT_NE(j["time"].get<std::string>().find("cycles/sample"), std::string::npos);
  for (const char* file : {"summary.json", "validation.csv", "model.yaml", "job.yaml", "versions.json"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
}

TEST(Cli, IdentifyModalMimoCdPlayerArmReportsPerOutputFit) {
  const std::string f = (flexarm::testing::shared_data() / "daisy_cd_player_arm/CD_player_arm.csv").string();
  FLEXARM_REQUIRE_DATA(f);
  const fs::path out = scratch("identify_cd");
  const CmdResult r =
      run("identify " + f + " --modal 2 --inputs u1,u2 --outputs y1,y2 --json --no-plots --out " + out.string());
  ASSERT_TRUE(r.code == 0 || r.code == 3) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  // Two outputs, each with its own FIT and VAF, better than nothing and not above 100.
  for (const char* y : {"y1", "y2"}) {
    EXPECT_GT(j["fit_percent"][y].get<double>(), 50.0) << y;
    EXPECT_LT(j["fit_percent"][y].get<double>(), 100.0) << y;
    EXPECT_GT(j["vaf_percent"][y].get<double>(), 80.0) << y;
  }
}

// "ok" is earned by the modal fit too: a constant input (nothing identifiable: no covariance) and an
// output unrelated to the input (held-out FIT negative, and worse than the subspace start) each end
// with a named status, exit 3, every reason in summary.json — the results still written.
TEST(Cli, IdentifyModalSaysWhyAFitIsNotToBeTrusted) {
  const fs::path d = scratch("identify_trust");
  fs::create_directories(d);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> G(0.0, 1.0);
  {
    std::ofstream c(d / "constant.csv"), u(d / "unrelated.csv");
    c << "t,u,y\n";
    u << "t,u,y\n";
    double x = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const double t = 0.01 * k;
      x = 0.99 * x + 0.01;
      c << fmt::format("{:.2f},1,{:.6f}\n", t, x + 0.05 * G(rng) + 0.2 * std::sin(0.7 * t));
      u << fmt::format("{:.2f},{},{:.6f}\n", t, (rng() & 1) ? 1 : -1, std::sin(0.9 * t) + (t > 10 ? 0.8 : 0.0) + 0.05 * G(rng));
    }
  }
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"constant", {"no_covariance"}}, {"unrelated", {"poor_validation", "poor_validation"}}};
  for (const auto& [name, statuses] : cases) {
    const CmdResult r = run("identify " + (d / (name + ".csv")).string() + " --modal 1 --inputs u --outputs y --json --no-plots --out " +
                            (d / name).string());
    EXPECT_EQ(r.code, 3) << name << "\n" << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["status"], statuses.front()) << name;
    ASSERT_GE(j["reasons"].size(), statuses.size()) << name << j["reasons"];
    for (size_t k = 0; k < statuses.size(); ++k) EXPECT_EQ(j["reasons"][k]["status"], statuses[k]) << name;
    EXPECT_TRUE(fs::exists(d / name / "summary.json")) << name;
  }
}

TEST(Cli, IdentifyBadLogsGiveAClearErrorAndNoOutput) {
  const fs::path dir = scratch("identify_bad");
  fs::create_directories(dir);
  const auto check = [&](const std::string& name, const std::string& content, const std::string& args,
                         const std::string& expected) {
    SCOPED_TRACE(name);
    std::ofstream(dir / name) << content;
    const fs::path out = dir / (name + ".out");
    const CmdResult r = run("identify " + (dir / name).string() + " --modal 1 " + args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(expected), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out));
  };
  std::string good = "t,u,y\n";
  for (int i = 0; i < 40; ++i) good += fmt::format("{},{},{}\n", 0.01 * i, std::sin(i), std::cos(0.3 * i));
  check("empty.csv", "", "--inputs u --outputs y", "empty file");
  check("missing.csv", good, "--inputs u --outputs z", "'z': no such column");
  std::string nan = good;
  {  // the u cell of the row at t = 0.05 (row 7) becomes nan
    const size_t u0 = nan.find("\n0.05,") + 6, u1 = nan.find(',', u0);
    nan.replace(u0, u1 - u0, "nan");
  }
  check("nan.csv", nan, "--inputs u --outputs y", ":7: column 'u': not finite");
  std::string zero = good;
  zero.replace(zero.find("\n0.05,"), 6, "\n0.04,");
  check("zero_step.csv", zero, "--inputs u --outputs y", "does not increase");
  std::string gap = good;
  gap.replace(gap.find("\n0.05,"), 6, "\n0.055,");
  check("jitter.csv", gap, "--inputs u --outputs y", "differs from the first one");
  check("short_row.dat", "1 2\n3\n", "--columns u,y", ":2: 1 values, expected 2");
  check("bad_segment.csv", good, "--inputs u --outputs y --segments 1-10,5-40", "overlaps");
  check("bad_segment2.csv", good, "--inputs u --outputs y --segments 1:10", "is not FIRST-LAST");
}

}  // namespace
}  // namespace flexarm

// ---- flexarm tune / merge (issue #7) ----

namespace {

/// The known-optimum tuning job with a smaller budget, written into `dir`.
fs::path small_tune_job(const fs::path& dir, const std::string& search) {
  std::string text = slurp(kSource + "/problems/tune/rigid_ct_lqr.yaml");
  const std::string from = "search: {algorithm: LN_BOBYQA, max_evaluations: 200, xtol_rel: 1.0e-6}";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), "search: " + search);
  fs::create_directories(dir);
  const fs::path job = dir / "job_in.yaml";
  std::ofstream(job) << text;
  return job;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

size_t count_lines(const fs::path& p) {
  std::ifstream in(p);
  size_t n = 0;
  std::string l;
  while (std::getline(in, l)) ++n;
  return n;
}

// flexarm linearize: the linear model in JSON and Octave text, poles, zeros, PBH, Bode, and with a
// controller the loop margins. The collocated zeros are checked against `model`'s locked-joint
// frequencies (another command, another eigenproblem); the margins' numbers against known loops are
// analysis_test's.
TEST(Cli, LinearizeWritesTheModelZerosBodeAndTheLoopsMargins) {
  const fs::path d = scratch("linearize");
  const std::string paper = kSource + "/problems/paper.yaml";
  const CmdResult r = run("linearize " + paper + " --controller lqr --json --out " + (d / "lqr").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  for (const char* k : {"poles", "poles_sampled", "pbh", "zeros_per_pair", "controller", "warnings"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["poles"].size(), 12u);
  EXPECT_TRUE(j["warnings"].empty()) << j["warnings"];
  ASSERT_EQ(j["controller"]["loops"].size(), 2u);
  for (const auto& l : j["controller"]["loops"]) {
    EXPECT_TRUE(l["closed_loop_stable"].get<bool>());
    EXPECT_GT(l["disk_margin"]["alpha"].get<double>(), 0.1) << l;
    EXPECT_GT(l["phase_margin_deg"].get<double>(), 30.0) << l;
    EXPECT_GT(l["gain_margin_db"].get<double>(), 3.0) << l;
  }
  EXPECT_LT(j["controller"]["spectral_radius"].get<double>(), 1.0);
  for (const char* f : {"summary.json", "linear_model.json", "linear_model.m", "bode.csv", "loops.csv",
                        "problem.resolved.yaml", "versions.json", "plots/bode.png", "plots/loops.png"})
    EXPECT_TRUE(fs::exists(d / "lqr" / f)) << f;
  const auto lm = read_json(d / "lqr" / "linear_model.json");
  EXPECT_EQ(lm["continuous"]["A"].size(), 12u);
  EXPECT_EQ(lm["sampled"]["B"][0].size(), 2u);
  const std::string m = slurp(d / "lqr" / "linear_model.m");
  for (const char* k : {"A = [", "Bd = [", "T = 0.001", "output_names = {'theta1'"}) EXPECT_NE(m.find(k), std::string::npos) << k;
  EXPECT_EQ(count_lines(d / "lqr" / "bode.csv"), 401u);

  // The square torque -> joint angle system: zeros at the locked-joint frequencies.
  const CmdResult z = run("linearize " + paper + " --outputs theta1,theta2 --json --no-plots --out " + (d / "z").string());
  ASSERT_EQ(z.code, 0) << z.out;
  const auto jz = nlohmann::json::parse(z.out)["transmission_zeros"];
  const auto locked = nlohmann::json::parse(run("model " + paper + " --json").out)["locked_joint_frequencies_hz"];
  ASSERT_EQ(jz.size(), 2 * locked.size());
  for (size_t k = 0; k < locked.size(); ++k)
    EXPECT_NEAR(jz[2 * k]["freq_hz"].get<double>(), locked[k].get<double>(), 1e-8 * locked[k].get<double>()) << k;

  // A loop that the hold destabilises (joint 2's PD rate gain far above its 1 ms limit): exit 3, status named.
  const CmdResult u = run("linearize " + paper + " --controller pd --set controllers.pd.kd=[3,2] --json --no-plots --out " +
                          (d / "unstable").string());
  EXPECT_EQ(u.code, 3) << u.out;
  EXPECT_EQ(nlohmann::json::parse(u.out)["status"], "closed_loop_unstable");

  // Bad input: exit 2, named, nothing written.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {" --outputs theta1,speed", "'speed' is not an output"},
      {" --bode tau3:theta1", "--bode 'tau3:theta1'"},
      {" --controller lqr --q 0.1,0,0,0,0,0", "--q and --controller"},
      {" --q 0,0,0.001,0,0,0", "deflections must be zero"},
      {" --controller nonesuch", "--controller 'nonesuch'"},
      {" --points 3", "--points 3"},
  };
  for (const auto& [args, expect] : bad) {
    const CmdResult b = run("linearize " + paper + args + " --out " + (d / "bad").string());
    EXPECT_EQ(b.code, 2) << args << "\n" << b.out;
    EXPECT_NE(b.out.find(expect), std::string::npos) << args << "\n" << b.out;
    EXPECT_FALSE(fs::exists(d / "bad")) << args;
  }
}

TEST(Cli, TuneJsonHasTheDocumentedKeysAndTheRunDirectoryIsComplete) {
  const fs::path d = scratch("tune_json");
  const fs::path job = small_tune_job(d, "{algorithm: LN_BOBYQA, max_evaluations: 12}");
  const CmdResult r = run("tune " + job.string() + " --json --progress none --no-plots --out " + (d / "run").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"status", "best", "objective", "evaluations", "scenarios", "starts", "start", "time_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["best"].size(), 4u);
  ASSERT_EQ(j["scenarios"].size(), 2u);
  for (const char* k : {"before", "after"}) {
    EXPECT_TRUE(j["scenarios"][0][k]["terms"].contains("ise_joint")) << k;
    EXPECT_TRUE(j["scenarios"][0][k]["constraints"].contains("peak_torque")) << k;
  }
  EXPECT_LE(j["objective"].get<double>(), j["start_objective"].get<double>());
  for (const char* f : {"job.yaml", "run.json", "journal.jsonl", "versions.json", "problem.resolved.yaml", "summary.json",
                        "history.csv", "scenarios.csv", "best.problem.yaml"})
    EXPECT_TRUE(fs::exists(d / "run" / f)) << f;
  EXPECT_EQ(count_lines(d / "run" / "journal.jsonl"), static_cast<size_t>(j["simulated"].get<int>()));
  // The tuned problem is a problem: it simulates.
  const CmdResult s = run("simulate " + (d / "run" / "best.problem.yaml").string() + " --t-end 1 --no-plots --out " +
                          (d / "sim").string());
  EXPECT_EQ(s.code, 0) << s.out;
}

// tune --set / --problem / --max-evaluations / --max-time: the job file is not edited, and the run
// directory's job.yaml (from which --resume rebuilds the job) holds what was run.
TEST(Cli, TuneOverridesTheProblemAndTheBudgetFromTheCommandLine) {
  const fs::path d = scratch("tune_over");
  const fs::path job = small_tune_job(d, "{algorithm: LN_BOBYQA, max_evaluations: 12}");
  const CmdResult a = run("tune " + job.string() + " --set plant.payload.mass=0.4 --max-evaluations 3 --max-time 600"
                          " --json --progress none --no-plots --out " + (d / "a").string());
  ASSERT_EQ(a.code, 0) << a.out;
  const auto ja = nlohmann::json::parse(a.out);
  EXPECT_LE(ja["evaluations"].get<int>(), 1 + 3) << a.out;  // the start point + 3 per start (one start)
  const flexarm::Problem pa = flexarm::load_problem((d / "a" / "problem.resolved.yaml").string());
  EXPECT_EQ(pa.plant.payload.mass, 0.4);
  const std::string job_a = slurp(d / "a" / "job.yaml");
  EXPECT_NE(job_a.find("max_evaluations: 3"), std::string::npos) << job_a;
  EXPECT_NE(job_a.find("max_time_s: 600"), std::string::npos) << job_a;
  // --problem swaps the base problem: the job's own (inline, 0.157 kg) is not used.
  const CmdResult b = run("tune " + job.string() + " --problem " + (d / "a" / "problem.resolved.yaml").string() +
                          " --max-evaluations 2 --json --progress none --no-plots --out " + (d / "b").string());
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_EQ(flexarm::load_problem((d / "b" / "problem.resolved.yaml").string()).plant.payload.mass, 0.4);
  EXPECT_LE(nlohmann::json::parse(b.out)["evaluations"].get<int>(), 3);
  // Bad overrides: exit 2, the option and the value named, nothing written.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {" --set plant.payload.weight=1", "'plant.payload.weight' is not in the problem"},
      {" --set plant.payload.mass=-1", "plant.payload.mass = -1"},
      {" --problem " + (d / "none.yaml").string(), "none.yaml"},
      {" --max-evaluations 0", "--max-evaluations"},
      {" --max-time -1", "--max-time"},
  };
  for (const auto& [args, expect] : bad) {
    const CmdResult r = run("tune " + job.string() + args + " --progress none --no-plots --out " + (d / "bad").string());
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(d / "bad")) << args;
  }
  const CmdResult resumed = run("tune --resume " + (d / "a").string() + " --max-evaluations 5");
  EXPECT_EQ(resumed.code, 2) << resumed.out;
}

// A move reference end to end: simulate reports the step response; the shipped move-tuning job improves
// its own objective, its comparison shows every scenario it tuned; a step-response term on a sine
// reference and a move that ends after t_end are refused before any work.
TEST(Cli, MovesAreSimulatedWithStepResponseMetricsAndTuned) {
  const fs::path d = scratch("move");
  const std::string paper = kSource + "/problems/paper.yaml";
  const std::string move = " --set 'trajectory={type: joint_move, from_deg: [0, 0], to_deg: [30, -20], t_start: 0.5, duration: 1.5}'"
                           " --set simulation.t_end=4 --set payload_schedule=[]";
  const CmdResult s = run("simulate " + paper + " --controller pd --no-plots" + move + " --out " + (d / "sim").string());
  ASSERT_EQ(s.code, 0) << s.out;
  EXPECT_NE(s.out.find("step response of the move"), std::string::npos) << s.out;
  const auto sj = read_json(d / "sim" / "summary.json")["controllers"]["pd"]["metrics"]["move"];
  for (const char* k : {"overshoot_pct", "rise_time_s", "settling_time_s", "residual_vibration_m"}) EXPECT_TRUE(sj.contains(k)) << k;
  EXPECT_GT(sj["rise_time_s"][0].get<double>(), 0.0);
  // The arm starts at the move's start (no initial_state given): no error before t_start.
  EXPECT_LT(read_json(d / "sim" / "summary.json")["controllers"]["pd"]["metrics"]["segments"][0]["e1"]["max_abs"].get<double>(), 0.6);

  const CmdResult t = run("tune " + kSource + "/problems/tune/paper_move_pd.yaml --max-evaluations 6 --json --progress none "
                          "--no-plots --out " + (d / "tune").string());
  ASSERT_EQ(t.code, 0) << t.out;
  const auto tj = nlohmann::json::parse(t.out);
  EXPECT_LE(tj["objective"].get<double>(), tj["start_objective"].get<double>());
  for (const char* run_name : {"start_nominal", "tuned_nominal", "start_heavy", "tuned_heavy"})
    EXPECT_TRUE(fs::exists(d / "tune" / "comparison" / (std::string(run_name) + ".csv"))) << run_name;

  std::string job = slurp(kSource + "/problems/tune/paper_move_pd.yaml");
  const std::string from = "terms: {overshoot: 1, settling_move: 1, residual_vibration: 1}";
  ASSERT_NE(job.find(from), std::string::npos);
  job.replace(job.find(from), from.size(), "terms: {overshoot: 1}");
  job.replace(job.find("scenarios:"), std::string("scenarios:").size(), "scenarios:\n  - {name: sine}");
  fs::create_directories(d / "jobs");
  std::ofstream(d / "jobs" / "sine.yaml") << std::regex_replace(job, std::regex("problem: \\.\\./paper.yaml"), "problem: " + paper);
  const CmdResult bad = run("tune " + (d / "jobs" / "sine.yaml").string() + " --progress none --out " + (d / "bad").string());
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("'overshoot' is a step-response term: scenario 'sine' tracks a sine reference"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(d / "bad"));
  // A tip move: the tip ends where it was told (rigid kinematics of the final joint angles).
  const CmdResult tip = run("simulate " + paper + " --controller lqr --no-plots --set simulation.t_end=4 --set payload_schedule=[]"
                            " --set 'trajectory={type: tip_move, from: [0.55, 0.10], to: [0.45, 0.30], t_start: 0.5, duration: 1.5}'"
                            " --out " + (d / "tip").string());
  ASSERT_EQ(tip.code, 0) << tip.out;
  {
    std::ifstream log(d / "tip" / "lqr.csv");
    std::string header, line, last, move_end;
    std::getline(log, header);
    while (std::getline(log, line)) {
      if (line.rfind("2,", 0) == 0) move_end = line;  // t = 2 s: the move's end
      last = line;
    }
    ASSERT_FALSE(move_end.empty());
    std::vector<std::string> names;
    std::stringstream hs(header);
    for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
    auto at = [&](const std::string& row, const std::string& n) {
      std::vector<std::string> cells;
      std::stringstream ls(row);
      for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
      return std::stod(cells[static_cast<size_t>(std::find(names.begin(), names.end(), n) - names.begin())]);
    };
    const double l1 = 0.3493, l2 = 0.2975, t1 = at(last, "theta1_ref"), t2 = at(last, "theta2_ref");
    EXPECT_NEAR(l1 * std::cos(t1) + l2 * std::cos(t1 + t2), 0.45, 1e-9);
    EXPECT_NEAR(l1 * std::sin(t1) + l2 * std::sin(t1 + t2), 0.30, 1e-9);
    // After the move the tip keeps closing in on its target (the modal LQR's vibration weights make it
    // a slow tracker: 6.5 mm off at the move's end, 2.2 mm 2 s later).
    auto miss = [&](const std::string& row) { return std::hypot(at(row, "tip_x") - 0.45, at(row, "tip_y") - 0.30); };
    EXPECT_LT(miss(last), 0.5 * miss(move_end));
  }
  const CmdResult late = run("simulate " + paper + " --controller pd --no-plots" + move + " --set simulation.t_end=1.5 --out " +
                             (d / "late").string());
  EXPECT_EQ(late.code, 2) << late.out;
  EXPECT_NE(late.out.find("the move ends at t_start + duration = 2 s"), std::string::npos) << late.out;
}

TEST(Cli, TuneTheModalLqrsScalesImprovesTheObjectiveAlsoThroughTheFilterWithTheLqgStabilityCheck) {
  const fs::path d = scratch("tune_lqr");
  std::ifstream in(kSource + "/problems/tune/paper_lqr.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("max_evaluations: 20"), 19, "max_evaluations: 6");
  text.replace(text.find("problem: ../paper.yaml"), 22, "problem: " + kSource + "/problems/paper.yaml");
  fs::create_directories(d);
  std::ofstream(d / "job.yaml") << text;
  const CmdResult r = run("tune " + (d / "job.yaml").string() + " --json --progress none --no-plots --out " + (d / "run").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["objective"].get<double>(), j["start_objective"].get<double>());
  EXPECT_TRUE(fs::exists(d / "run" / "best.problem.yaml"));
  // Through the Kalman filter: the linearised-loop constraint checks the LQG loop (the filter as the
  // compensator), and the search runs.
  std::string kf = text;
  kf.replace(kf.find("problem: " + kSource + "/problems/paper.yaml"), 9 + kSource.size() + 20,
             "problem: " + kSource + "/problems/paper_sensors.yaml");
  std::ofstream(d / "job_kf.yaml") << kf;
  const CmdResult b = run("tune " + (d / "job_kf.yaml").string() + " --json --progress none --no-plots --out " + (d / "kf").string());
  ASSERT_EQ(b.code, 0) << b.out;
  const auto k = nlohmann::json::parse(b.out);
  EXPECT_LE(k["objective"].get<double>(), k["start_objective"].get<double>());
  EXPECT_TRUE(fs::exists(d / "kf" / "best.problem.yaml"));
}

TEST(Cli, TuneProgressJsonIsOneLinePerEvaluation) {
  const fs::path d = scratch("tune_progress");
  const fs::path job = small_tune_job(d, "{algorithm: LN_NELDERMEAD, max_evaluations: 6}");
  const CmdResult r = run("tune " + job.string() + " --progress json --no-plots --out " + (d / "run").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::istringstream lines(r.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    const auto j = nlohmann::json::parse(line);
    for (const char* k : {"evaluation", "budget", "start", "value", "best", "status", "elapsed_s"}) EXPECT_TRUE(j.contains(k)) << k;
    ++n;
  }
  EXPECT_EQ(n, 1 + 6);  // the start point's reference, then the budget
}

TEST(Cli, TuneResumedAfterKillNineEndsWhereTheUninterruptedRunEnds) {
  const fs::path d = scratch("tune_resume");
  const fs::path job = small_tune_job(d, "{algorithm: LN_BOBYQA, max_evaluations: 40, xtol_rel: 1.0e-6}");
  const fs::path whole = d / "whole", cut = d / "cut";
  ASSERT_EQ(run("tune " + job.string() + " --progress none --no-plots --out " + whole.string()).code, 0);

  // Start the same job, kill -9 it once some evaluations are journaled, then resume.
  const std::string start = "sh -c '" + kBinary + " tune " + job.string() + " --progress none --no-plots --out " +
                            cut.string() + " > /dev/null 2>&1 & echo $!'";
  FILE* p = popen(start.c_str(), "r");
  ASSERT_NE(p, nullptr);
  long pid = 0;
  ASSERT_EQ(fscanf(p, "%ld", &pid), 1);
  pclose(p);
  for (int i = 0; i < 600 && count_lines(cut / "journal.jsonl") < 8; ++i) usleep(50000);
  ASSERT_GE(count_lines(cut / "journal.jsonl"), 8u) << "the run did not start";
  ASSERT_EQ(kill(static_cast<pid_t>(pid), SIGKILL), 0);
  for (int i = 0; i < 200 && kill(static_cast<pid_t>(pid), 0) == 0; ++i) usleep(20000);
  EXPECT_FALSE(fs::exists(cut / "summary.json"));
  const size_t journaled = count_lines(cut / "journal.jsonl");
  const CmdResult r = run("tune --resume " + cut.string() + " --progress none --no-plots");
  ASSERT_EQ(r.code, 0) << r.out;

  const auto a = read_json(whole / "summary.json"), b = read_json(cut / "summary.json");
  EXPECT_EQ(a["best"], b["best"]);  // bit for bit: the JSON numbers round-trip
  EXPECT_EQ(a["objective"], b["objective"]);
  EXPECT_EQ(a["evaluations"], b["evaluations"]);
  EXPECT_GE(b["replayed"].get<int>(), static_cast<int>(journaled));
  EXPECT_EQ(count_lines(cut / "journal.jsonl"), count_lines(whole / "journal.jsonl"));  // nothing journaled twice
}

TEST(Cli, TuneShardsRunWithXargsAndMergedEqualTheSingleRun) {
  // Four shards of a three-start job: shard 3 holds no start, must succeed (a failing array task would
  // block a dependent merge for ever) and merge as an empty shard.
  const fs::path d = scratch("tune_shards");
  const fs::path job = small_tune_job(d, "{algorithm: LN_BOBYQA, max_evaluations: 10, starts: 3}");
  ASSERT_EQ(run("tune " + job.string() + " --progress none --no-plots --out " + (d / "single").string()).code, 0);
  const std::string shards = "printf '0\\n1\\n2\\n' | xargs -P 2 -I{} " + kBinary + " tune " + job.string() +
                             " --shard {}/4 --threads 1 --progress none --no-plots --out " + (d / "shard").string() +
                             "{} > /dev/null";
  ASSERT_EQ(std::system(shards.c_str()), 0);
  const CmdResult empty = run("tune " + job.string() + " --shard 3/4 --threads 1 --progress none --no-plots --out " +
                              (d / "shard3").string());
  ASSERT_EQ(empty.code, 0) << empty.out;
  EXPECT_NE(empty.out.find("no starts in this shard"), std::string::npos) << empty.out;
  const auto e = read_json(d / "shard3" / "summary.json");
  EXPECT_EQ(e["status"], "ok");
  EXPECT_TRUE(e["starts"].empty());
  EXPECT_TRUE(e["starts_in_shard"].empty());
  EXPECT_EQ(e["evaluations"], 1);  // the start point only
  EXPECT_NE(e["note"].get<std::string>().find("held no starts"), std::string::npos);

  std::string dirs;
  for (int i = 0; i < 4; ++i) dirs += " " + (d / ("shard" + std::to_string(i))).string();
  const CmdResult m = run("merge" + dirs + " --no-plots --out " + (d / "merged").string());
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NE(m.out.find("shard 1/4 (" + (d / "shard1").string() + ") held 1 start(s): 1"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("shard 3/4 (" + (d / "shard3").string() + ") held no starts"), std::string::npos) << m.out;
  const auto one = read_json(d / "single" / "summary.json"), merged = read_json(d / "merged" / "summary.json");
  EXPECT_EQ(merged["best"], one["best"]);
  EXPECT_EQ(merged["value"], one["value"]);
  EXPECT_EQ(merged["evaluations"], one["evaluations"]);
  EXPECT_EQ(merged["simulated"], 0);  // a merge replays, it does not simulate
  EXPECT_EQ(merged["starts"].size(), 3u);
  EXPECT_EQ(read_json(d / "shard1" / "summary.json")["starts"].size(), 1u);  // start 1 of 0, 1, 2

  // A merge with a shard missing says which.
  const CmdResult partial = run("merge " + (d / "shard0").string() + " --no-plots --out " + (d / "partial").string());
  EXPECT_EQ(partial.code, 2) << partial.out;
  EXPECT_NE(partial.out.find("shard(s) 1/4, 2/4, 3/4 missing"), std::string::npos) << partial.out;
  EXPECT_FALSE(fs::exists(d / "partial"));
}

TEST(Cli, TuneBadJobsExitTwoBeforeAnyWorkAndWriteNothing) {
  const fs::path d = scratch("tune_bad");
  const fs::path job = small_tune_job(d, "{algorithm: LN_BOBYQA, max_evaluations: 10}");
  const std::string good = slurp(job);
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"controllers.ct_pid.kd[1]", "controllers.ct_pid.kx[1]", "'controllers.ct_pid.kx' is not in the problem"},
      {"lower: 0.1, upper: 10, log: true}\n  - {key: \"controllers.ct_pid.kd[0]\"", "lower: 10, upper: 1, log: true}\n  - {key: \"controllers.ct_pid.kd[0]\"", "empty bounds"},
  };
  for (size_t i = 0; i < 2; ++i) {
    const auto& [from, to, message] = cases[i];
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    const fs::path bad = d / fmt::format("bad{}.yaml", i);
    std::ofstream(bad) << text;
    const CmdResult r = run("tune " + bad.string() + " --no-plots --out " + (d / "out").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(bad.string() + ":"), std::string::npos) << r.out;  // file:line:column
    EXPECT_FALSE(fs::exists(d / "out"));
  }
  // An infeasible start (motors of 1 mA) is found by simulating the start point, before the search
  // and before the run directory exists.
  std::string text = good;
  const std::string payload = "payload: {mass: 0.157, inertia: 0.0}";
  text.replace(text.find(payload), payload.size(), payload + "\n    actuators: {max_current: [0.001, 0.001]}");
  std::ofstream(d / "infeasible.yaml") << text;
  const CmdResult r = run("tune " + (d / "infeasible.yaml").string() + " --no-plots --out " + (d / "out").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("not feasible in scenario 'offset'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
  // --out on a run directory refuses and points at --resume.
  fs::create_directories(d / "taken");
  std::ofstream(d / "taken" / "journal.jsonl") << "\n";
  const CmdResult t = run("tune " + job.string() + " --out " + (d / "taken").string());
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.out.find("--resume"), std::string::npos) << t.out;
}

}  // namespace

// ---- flexarm identify --problem/--estimate (grey-box, issue #6) ----

namespace {

/// A recorded log as a user would have it: the simulator's log cut to t, tau1, tau2, theta1, theta2,
/// tip_defl1, tip_defl2, with Gaussian noise of `fraction` x each output's standard deviation.
void write_noisy_log(const fs::path& sim_csv, const fs::path& out_csv, double fraction, std::mt19937_64& rng) {
  std::ifstream log(sim_csv);
  std::string header, line;
  std::getline(log, header);
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  std::vector<std::vector<double>> rows;
  while (std::getline(log, line)) {
    std::vector<double> r;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) r.push_back(std::stod(c));
    rows.push_back(r);
  }
  const std::vector<std::string> keep = {"t", "tau1", "tau2", "theta1", "theta2", "tip_defl1", "tip_defl2"};
  std::vector<size_t> idx;
  for (const auto& k : keep) idx.push_back(static_cast<size_t>(std::find(names.begin(), names.end(), k) - names.begin()));
  std::normal_distribution<double> G(0.0, 1.0);
  std::vector<double> sd(keep.size(), 0.0);
  for (size_t c = 3; c < keep.size(); ++c) {
    double m = 0, m2 = 0;
    for (const auto& r : rows) {
      m += r[idx[c]];
      m2 += r[idx[c]] * r[idx[c]];
    }
    m /= static_cast<double>(rows.size());
    sd[c] = std::sqrt(m2 / static_cast<double>(rows.size()) - m * m);
  }
  std::ofstream out(out_csv);
  out << "t,tau1,tau2,theta1,theta2,tip_defl1,tip_defl2\n";
  for (const auto& r : rows) {
    for (size_t c = 0; c < keep.size(); ++c)
      out << (c ? "," : "") << fmt::format("{:.12g}", r[idx[c]] + (c >= 3 ? fraction * sd[c] * G(rng) : 0.0));
    out << "\n";
  }
}

TEST(Cli, IdentifyGreyBoxRecoversTheArmThatMadeTheLog) {
  const fs::path d = scratch("greybox");
  fs::create_directories(d);
  // The truth: the paper's arm with link 1 10 % stiffer, 2 % modal damping and a 0.357 kg tip body.
  std::string truth = slurp(kSource + "/problems/paper.yaml");
  auto replace = [&](const std::string& a, const std::string& b) {
    const auto at = truth.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    truth.replace(at, a.size(), b);
  };
  replace("E: 2.0684e11, density: 7850.0, section: {width: 0.0762", "E: 2.27524e11, density: 7850.0, section: {width: 0.0762");
  replace("modal_zeta: 0.0", "modal_zeta: 0.02");
  replace("payload: {mass: 0.157, inertia: 0.0}", "payload: {mass: 0.357, inertia: 0.0}");
  replace("payload_schedule:\n  - {t: 15.0, mass: 0.357}\n  - {t: 35.0, mass: 0.157}\n", "payload_schedule: []\n");
  replace("simulation: {t_end: 50.0, control_period: 0.001, rtol: 1.0e-6, atol: 1.0e-9, output_period: 0.01,",
          "simulation: {t_end: 4.0, control_period: 0.001, rtol: 1.0e-10, atol: 1.0e-12, output_period: 0.005, saturate: false,");
  std::ofstream(d / "truth.yaml") << truth;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  {
    std::ofstream tq(d / "torque.csv");
    tq << "t,tau1,tau2\n";
    for (int k = 0; k < 200; ++k) tq << fmt::format("{:.2f},{:.6f},{:.6f}\n", 0.02 * k, 0.5 * U(rng), 0.05 * U(rng));
  }
  ASSERT_EQ(run("simulate " + (d / "truth.yaml").string() + " --torque " + (d / "torque.csv").string() +
                " --no-plots --out " + (d / "sim").string())
                .code,
            0);
  // 2 % measurement noise on the four outputs, the log cut to the columns a user would have.
  write_noisy_log(d / "sim" / "open_loop.csv", d / "log.csv", 0.02, rng);
  const std::string keys = "plant.links[0].EI,plant.links[1].EI,plant.damping.modal_zeta,plant.payload.mass";
  const CmdResult r = run("identify " + (d / "log.csv").string() + " --problem " + kSource + "/problems/paper.yaml --estimate " +
                          keys + " --starts 2 --json --progress json --no-plots --out " + (d / "id").string());
  ASSERT_EQ(r.code, 0) << r.out;
  // --progress json: one object per Levenberg-Marquardt iteration of every fit, in order, before the result.
  const size_t result_at = r.out.find("\n{\n") + 1;
  ASSERT_GT(result_at, 0u) << r.out;
  std::stringstream lines(r.out.substr(0, result_at));
  std::vector<nlohmann::json> progress;
  for (std::string l; std::getline(lines, l);)
    if (!l.empty() && l.front() == '{') progress.push_back(nlohmann::json::parse(l));
  ASSERT_FALSE(progress.empty());
  // The starts run in parallel, so their lines interleave: each fit's own lines are checked in order.
  std::map<std::string, nlohmann::json> last;
  std::set<std::string> fits;
  for (size_t k = 0; k < progress.size(); ++k) {
    const nlohmann::json& p = progress[k];
    const std::string fit = p["fit"];
    fits.insert(fit);
    if (k > 0) {
      EXPECT_GE(p["elapsed_s"].get<double>(), progress[k - 1]["elapsed_s"].get<double>());
    }
    const auto before = last.find(fit);
    if (before == last.end()) {  // a fit's first line: stage 0, iteration 0
      EXPECT_EQ(p["stage"], 0) << fit;
      EXPECT_EQ(p["iteration"], 0) << fit;
    } else {
      // Within a fit the continuity-weight stages come in order, each from iteration 0, and the accepted
      // cost never rises within a stage (a stage raises the weight, and with it the cost of the gaps).
      const nlohmann::json& q = before->second;
      const int stage = p["stage"], was = q["stage"];
      if (stage == was) {
        EXPECT_EQ(p["iteration"].get<int>(), q["iteration"].get<int>() + 1) << fit;
        EXPECT_LE(p["cost"].get<double>(), q["cost"].get<double>() * (1 + 1e-12)) << fit;
      } else {
        EXPECT_EQ(stage, was + 1) << fit;
        EXPECT_EQ(p["iteration"].get<int>(), 0) << fit;
      }
    }
    last[fit] = p;
  }
  for (const char* f : {"start 1/2", "start 2/2"}) EXPECT_TRUE(fits.count(f)) << f;
  for (const char* f : {"mode basis refit 1", "half 1/2", "half 2/2"}) EXPECT_TRUE(fits.count(f)) << f;
  const auto j = nlohmann::json::parse(r.out.substr(result_at));
  for (const char* k : {"status", "parameters", "fit_percent", "vaf_percent", "frequencies_hz", "damping", "identifiability",
                        "split_record", "correlation", "protocol"})
    EXPECT_TRUE(j.contains(k)) << k;
  const std::map<std::string, double> truth_values = {{"plant.links[0].EI", 1.1 * 2.6904158772220002},
                                                      {"plant.links[1].EI", 0.46140632294357303},
                                                      {"plant.damping.modal_zeta", 0.02},
                                                      {"plant.payload.mass", 0.357}};
  for (const auto& [k, v] : truth_values) {
    const double est = j["parameters"][k]["value"], sigma = j["parameters"][k]["sigma"];
    EXPECT_LE(std::abs(est - v), 3 * sigma) << k << " " << est << " +- " << sigma;
  }
  for (const char* o : {"theta1", "theta2", "tip_defl1", "tip_defl2"}) EXPECT_GT(j["fit_percent"][o].get<double>(), 80.0) << o;
  for (const char* f : {"summary.json", "validation.csv", "identified.problem.yaml", "job.yaml", "versions.json"})
    EXPECT_TRUE(fs::exists(d / "id" / f)) << f;
  // The fit's modes are those of the estimated payload (the truth's are those of 0.357 kg, the start's of
  // 0.157 kg: a fixed basis biased the damping by 7 sigma), and the identified problem carries it.
  EXPECT_NE(r.out.find("mode basis solved for the estimated plant.payload.mass"), std::string::npos);
  EXPECT_EQ(r.out.find("NOT settled"), std::string::npos);
  const flexarm::Problem identified = flexarm::load_problem((d / "id" / "identified.problem.yaml").string());
  EXPECT_DOUBLE_EQ(identified.plant.payload.mass, j["parameters"]["plant.payload.mass"]["value"].get<double>());
  EXPECT_DOUBLE_EQ(identified.schedule().at(0.0).mass, identified.plant.payload.mass);
  // The identified problem is a problem.
  EXPECT_EQ(run("model " + (d / "id" / "identified.problem.yaml").string()).code, 0);
}

// The engineer's loop of the README, end to end: a noisy log of the "true" arm (the paper's arm carrying
// 0.3 kg with link 1 10 % stiffer), identify its payload and stiffness, retune the PD for a move on the
// identified problem (tune --problem), and verify the tuned gains on the true arm: better than the
// start gains there too, by the job's own measure.
TEST(Cli, TheEngineersLoopIdentifiesRetunesAndVerifiesOnTheTrueArm) {
  const fs::path d = scratch("loop");
  fs::create_directories(d);
  const std::string paper = kSource + "/problems/paper.yaml";
  const double truth_mass = 0.3, truth_ei = 1.1 * 2.6904158772220002;
  const std::string truth = fmt::format(" --set plant.payload.mass={} --set payload_schedule=[] --set plant.links[0].EI={:.17g}",
                                        truth_mass, truth_ei);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  {
    std::ofstream tq(d / "torque.csv");
    tq << "t,tau1,tau2\n";
    for (int k = 0; k < 100; ++k) tq << fmt::format("{:.2f},{:.6f},{:.6f}\n", 0.02 * k, 0.5 * U(rng), 0.05 * U(rng));
  }
  const CmdResult sim = run("simulate " + paper + truth + " --torque " + (d / "torque.csv").string() +
                            " --set simulation.t_end=2 --set simulation.output_period=0.005 --set simulation.rtol=1e-10"
                            " --set simulation.atol=1e-12 --set simulation.saturate=false --no-plots --out " + (d / "lab").string());
  ASSERT_EQ(sim.code, 0) << sim.out;
  write_noisy_log(d / "lab" / "open_loop.csv", d / "log.csv", 0.01, rng);

  // 1. identify
  const CmdResult id = run("identify " + (d / "log.csv").string() + " --problem " + paper +
                           " --set payload_schedule=[] --estimate plant.payload.mass,plant.links[0].EI --json --no-plots --out " +
                           (d / "id").string());
  ASSERT_EQ(id.code, 0) << id.out;
  const auto ij = nlohmann::json::parse(id.out);
  const double mass = ij["parameters"]["plant.payload.mass"]["value"], mass_sigma = ij["parameters"]["plant.payload.mass"]["sigma"];
  const double ei = ij["parameters"]["plant.links[0].EI"]["value"], ei_sigma = ij["parameters"]["plant.links[0].EI"]["sigma"];
  EXPECT_LE(std::abs(mass - truth_mass), std::max(3 * mass_sigma, 0.0)) << mass << " +- " << mass_sigma;
  EXPECT_LE(std::abs(ei - truth_ei), 3 * ei_sigma) << ei << " +- " << ei_sigma;
  EXPECT_LT(std::abs(ei - truth_ei) / truth_ei, 0.03);
  const fs::path identified = d / "id" / "identified.problem.yaml";
  EXPECT_DOUBLE_EQ(flexarm::load_problem(identified.string()).plant.payload.mass, mass);  // it takes effect

  // 2. retune on the identified arm
  const CmdResult tune = run("tune " + kSource + "/problems/tune/paper_move_pd.yaml --problem " + identified.string() +
                             " --max-evaluations 12 --json --progress none --no-plots --out " + (d / "tune").string());
  ASSERT_EQ(tune.code, 0) << tune.out;
  const auto tj = nlohmann::json::parse(tune.out);
  EXPECT_LT(tj["objective"].get<double>(), tj["start_objective"].get<double>());
  EXPECT_EQ(flexarm::load_problem((d / "tune" / "problem.resolved.yaml").string()).plant.payload.mass, mass);

  // 3. verify on the true arm: the tuned and the start gains on the job's move, the truth's plant.
  const std::string move = " --set 'trajectory={type: joint_move, from_deg: [0, 0], to_deg: [30, -20], t_start: 0.5, duration: 1.5}'"
                           " --set simulation.t_end=5 --controller pd --no-plots";
  auto step_response = [&](const fs::path& problem, const std::string& name) {
    const CmdResult v = run("simulate " + problem.string() + move + truth + " --out " + (d / name).string());
    EXPECT_EQ(v.code, 0) << v.out;
    return read_json(d / name / "summary.json")["controllers"]["pd"]["metrics"]["move"];
  };
  const auto tuned = step_response(d / "tune" / "best.problem.yaml", "verify_tuned");
  const auto start = step_response(identified, "verify_start");
  auto worst = [](const nlohmann::json& a) { return std::max(a[0].get<double>(), a[1].get<double>()); };
  const double ratio = (worst(tuned["overshoot_pct"]) / worst(start["overshoot_pct"]) +
                        worst(tuned["settling_time_s"]) / worst(start["settling_time_s"]) +
                        tuned["residual_vibration_m"].get<double>() / start["residual_vibration_m"].get<double>()) / 3;
  EXPECT_LT(ratio, 1.0) << "tuned " << tuned << "\nstart " << start;
}

// Every "ok" is earned (#15): real records that provoke each not-ok reason of the grey-box fit, each
// with exit 3 and its reason in summary.json — a payload the box cannot hold (at_bound), a payload
// picked up inside the estimation part (the halves disagree), and a validation part from another arm
// (a much heavier payload from the split on: poor_validation).
TEST(Cli, IdentifyGreyBoxSaysWhyAFitIsNotToBeTrusted) {
  const fs::path d = scratch("greybox_not_ok");
  fs::create_directories(d);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  {
    std::ofstream tq(d / "torque.csv");
    tq << "t,tau1,tau2\n";
    for (int k = 0; k < 200; ++k) tq << fmt::format("{:.2f},{:.6f},{:.6f}\n", 0.02 * k, 0.5 * U(rng), 0.05 * U(rng));
  }
  const std::string base = kSource + "/problems/paper.yaml --set payload_schedule=[]";
  const std::string sim_opts = " --set simulation.t_end=4 --set simulation.output_period=0.005 --set simulation.rtol=1e-10 "
                               "--set simulation.atol=1e-12 --set simulation.saturate=false --no-plots";
  struct Case {
    std::string name, truth, start, reason;
  };
  const std::vector<Case> cases = {
      {"bound", " --set plant.payload.mass=1.5", " --set plant.payload.mass=0.05", "at_bound"},
      {"split", " --set plant.payload.mass=0.157 --set 'payload_schedule=[{t: 1.0, mass: 0.6}]'", "", "split_inconsistent"},
      {"validation", " --set plant.payload.mass=0.157 --set 'payload_schedule=[{t: 2.0, mass: 5.0}]'", "", "poor_validation"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    ASSERT_EQ(run("simulate " + base + c.truth + sim_opts + " --torque " + (d / "torque.csv").string() + " --out " +
                  (d / ("sim_" + c.name)).string())
                  .code,
              0);
    write_noisy_log(d / ("sim_" + c.name) / "open_loop.csv", d / (c.name + ".csv"), 0.01, rng);
    const fs::path out = d / ("id_" + c.name);
    const CmdResult r = run("identify " + (d / (c.name + ".csv")).string() + " --problem " + base + c.start +
                            " --estimate plant.payload.mass --starts 2 --json --no-plots --out " + out.string());
    EXPECT_EQ(r.code, 3) << r.out;
    const auto j = read_json(out / "summary.json");
    std::set<std::string> reasons;
    for (const auto& why : j["reasons"]) reasons.insert(why["status"].get<std::string>());
    EXPECT_TRUE(reasons.count(c.reason)) << j["reasons"].dump();
    EXPECT_NE(j["status"], "ok");
  }
}

TEST(Cli, IdentifyGreyBoxBadInputIsAClearErrorAndWritesNothing) {
  const fs::path d = scratch("greybox_bad");
  fs::create_directories(d);
  {
    std::ofstream log(d / "log.csv");
    log << "t,tau1,tau2,theta1\n";
    for (int k = 0; k < 400; ++k) log << fmt::format("{},{},0,{}\n", 0.005 * k, k % 7 ? 0.1 : -0.1, 1e-4 * k);
  }
  const std::string base = "identify " + (d / "log.csv").string() + " --out " + (d / "out").string() + " ";
  const std::string paper = " --problem " + kSource + "/problems/paper.yaml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {paper + " --estimate plant.links[0].length", "cannot be estimated by the grey-box fit"},
      {paper + " --estimate plant.links[0].EI,plant.links[0].EI", "is given twice"},
      {" --estimate plant.links[0].EI", "needs --problem"},
      {paper, "name the parameters with --estimate"},
      {paper + " --estimate plant.links[0].EI --outputs theta9", "no such column"},
      {paper + " --estimate plant.links[0].EI --outputs tau1 --inputs tau1,tau2", "is not an output of the grey-box model"},
      {paper + " --estimate plant.links[0].EI --modal 2", "either --modal"},
  };
  for (const auto& [args, message] : cases) {
    const CmdResult r = run(base + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(d / "out")) << args;
  }
}

}  // namespace

namespace flexarm {
namespace {

// Output safety (issue #14): nothing a user has is deleted, no name reaches a shell or leaves results/.
CmdResult run_in(const fs::path& dir, const std::string& args) {
  return run_shell("cd '" + dir.string() + "' && " + kBinary + " " + args);
}

// The default run directory is relative (results/<name>-<time>) and gnuplot runs in its plots/ folder:
// the figures of tune (convergence) and identify (validation) read the run's CSV from there. With the
// path kept relative to the caller's folder they had no data (found when the figures began to be
// checked complete: the Slurm test's tune tasks failed); every figure is complete now.
TEST(Cli, FiguresInTheDefaultRelativeRunDirectoryHaveTheirData) {
  const fs::path d = scratch("relative_runs");
  fs::create_directories(d);
  const CmdResult t = run_in(d, "tune " + kSource + "/problems/tune/rigid_ct_lqr.yaml --max-evaluations 3");
  ASSERT_EQ(t.code, 0) << t.out;
  {
    std::ofstream log(d / "log.csv");
    log << "t,u,y\n";
    for (int k = 0; k < 200; ++k) log << fmt::format("{},{},{}\n", 0.01 * k, std::sin(0.37 * k) > 0 ? 1 : -1, std::sin(0.05 * k));
  }
  const CmdResult i = run_in(d, "identify log.csv --modal 1 --inputs u --outputs y");
  EXPECT_NE(i.code, 2) << i.out;
  int figures = 0;
  for (const auto& run : fs::directory_iterator(d / "results"))
    for (const char* f : {"plots/convergence.png", "plots/validation.png"})
      if (fs::exists(run.path() / f)) {
        ++figures;
        EXPECT_EQ(slurp(run.path() / "plots" / "gnuplot.log").find("Cannot find or open file"), std::string::npos)
            << run.path() << "\n" << slurp(run.path() / "plots" / "gnuplot.log");
      }
  EXPECT_EQ(figures, 2);
}

TEST(Cli, AnExistingOutputFolderIsNeverDeletedWithoutForce) {
  const fs::path d = scratch("out_safety");
  fs::create_directories(d / "keep");
  std::ofstream(d / "keep" / "precious.txt") << "mine";
  std::ofstream(d / "a_file") << "also mine";
  const std::string problem = kSource + "/problems/deluca_siciliano.yaml";
  const std::vector<std::string> commands = {
      "simulate " + problem + " --t-end 0.05 --no-plots",
      "run " + problem + " --t-end 0.05 --no-plots",
      "learn " + kSource + "/problems/learn/double_integrator.yaml --no-plots",
      "identify " + (d / "no_such_log.csv").string() + " --modal 2 --no-plots",
      "merge " + (d / "no_such_shard").string() + " --no-plots",
  };
  for (const auto& c : commands) {
    for (const fs::path& out : {d / "keep", d / "a_file"}) {
      const CmdResult r = run(c + " --out " + out.string());
      EXPECT_EQ(r.code, 2) << c << "\n" << r.out;
      EXPECT_NE(r.out.find("--out " + out.string()), std::string::npos) << r.out;
      EXPECT_NE(r.out.find(out == d / "keep" ? "--force" : "not a folder"), std::string::npos) << r.out;
    }
    EXPECT_EQ(slurp(d / "keep" / "precious.txt"), "mine") << c;
    EXPECT_EQ(slurp(d / "a_file"), "also mine") << c;
  }
  // --force replaces a folder (never a file), and an empty folder is simply used.
  EXPECT_EQ(run("simulate " + problem + " --t-end 0.05 --no-plots --out " + (d / "a_file").string() + " --force").code, 2);
  EXPECT_EQ(slurp(d / "a_file"), "also mine");
  const CmdResult forced = run("simulate " + problem + " --t-end 0.05 --no-plots --force --out " + (d / "keep").string());
  ASSERT_EQ(forced.code, 0) << forced.out;
  EXPECT_FALSE(fs::exists(d / "keep" / "precious.txt"));
  EXPECT_TRUE(fs::exists(d / "keep" / "summary.json"));
  fs::create_directories(d / "empty");
  EXPECT_EQ(run("simulate " + problem + " --t-end 0.05 --no-plots --out " + (d / "empty").string()).code, 0);
  EXPECT_TRUE(fs::exists(d / "empty" / "summary.json"));
}

TEST(Cli, ProblemNamesAndOutputPathsReachNoShellAndStayInsideResults) {
  const fs::path d = scratch("names");
  fs::create_directories(d / "work");
  std::string text = slurp(kSource + "/problems/deluca_siciliano.yaml");
  const std::string from = "name: deluca_siciliano";
  ASSERT_NE(text.find(from), std::string::npos);
  for (const auto& [file, name] : std::vector<std::pair<std::string, std::string>>{
           {"inject.yaml", "\"pwn'; touch INJECTED; echo '\""}, {"traverse.yaml", "../../escaped"},
           {"absolute.yaml", (d / "absolute_escape").string()}}) {
    std::string t = text;
    t.replace(t.find(from), from.size(), "name: " + name);
    std::ofstream(d / file) << t;
    const CmdResult r = run_in(d / "work", "simulate " + (d / file).string() + " --t-end 0.05");
    ASSERT_EQ(r.code, 0) << file << "\n" << r.out;
    // One folder under work/results, with its figure drawn (gnuplot ran on the quoted path).
    ASSERT_TRUE(fs::is_directory(d / "work" / "results")) << r.out;
    size_t runs = 0;
    for (const auto& e : fs::directory_iterator(d / "work" / "results")) {
      ++runs;
      EXPECT_TRUE(fs::exists(e.path() / "summary.json"));
      if (fs::exists("/usr/bin/gnuplot")) {
        EXPECT_TRUE(fs::exists(e.path() / "plots" / "none.png")) << e.path();
      }
    }
    EXPECT_EQ(runs, 1u) << file;
    fs::remove_all(d / "work" / "results");
  }
  EXPECT_FALSE(fs::exists(d / "work" / "INJECTED"));
  EXPECT_FALSE(fs::exists(d / "INJECTED"));
  EXPECT_FALSE(fs::exists(d / "escaped"));
  EXPECT_FALSE(fs::exists(d.parent_path() / "escaped"));
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().rfind("absolute_escape", 0), std::string::npos) << e.path();
  // A quote in --out is a path like any other.
  const fs::path quoted = d / "o'q; touch INJECTED2";
  const CmdResult q = run_in(d / "work", "simulate " + kSource + "/problems/deluca_siciliano.yaml --t-end 0.05 --out \"" +
                                             quoted.string() + "\"");
  ASSERT_EQ(q.code, 0) << q.out;
  EXPECT_TRUE(fs::exists(quoted / "summary.json"));
  if (fs::exists("/usr/bin/gnuplot")) {
    EXPECT_TRUE(fs::exists(quoted / "plots" / "none.png"));
  }
  EXPECT_FALSE(fs::exists(d / "work" / "INJECTED2"));
}

TEST(Cli, SampleCountsThatWouldOverflowAreRefusedNotRunAsNothing) {
  const fs::path d = scratch("counts");
  fs::create_directories(d);
  const std::string text = slurp(kSource + "/problems/deluca_siciliano.yaml");
  const std::string from = "simulation: {t_end: 5.0, control_period: 0.001, rtol: 1.0e-8, atol: 1.0e-10, output_period: 0.01}";
  ASSERT_NE(text.find(from), std::string::npos);
  for (const auto& [sim, key] : std::vector<std::pair<std::string, std::string>>{
           {"simulation: {t_end: 1.0e20}", "simulation.t_end"},
           {"simulation: {t_end: 5.0, control_period: 1.0e-300}", "simulation.control_period"},
           {"simulation: {t_end: 5.0, output_period: 1.0e-300}", "simulation.output_period"}}) {
    std::string t = text;
    t.replace(t.find(from), from.size(), sim);
    std::ofstream(d / "p.yaml") << t;
    const CmdResult r = run("simulate " + (d / "p.yaml").string() + " --no-plots --out " + (d / "out").string());
    EXPECT_EQ(r.code, 2) << sim << "\n" << r.out;
    EXPECT_NE(r.out.find(key), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("at most"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(d / "out"));
  }
  for (const char* bad : {"nan", "inf", "-1"}) {
    const CmdResult r = run("simulate " + kSource + "/problems/deluca_siciliano.yaml --no-plots --t-end " + bad +
                            " --out " + (d / "out").string());
    EXPECT_NE(r.code, 0) << bad << "\n" << r.out;
    EXPECT_FALSE(fs::exists(d / "out")) << bad;
  }
  const CmdResult big = run("simulate " + kSource + "/problems/deluca_siciliano.yaml --no-plots --t-end 1e20 --out " +
                            (d / "out").string());
  EXPECT_EQ(big.code, 2) << big.out;
  EXPECT_NE(big.out.find("--t-end"), std::string::npos) << big.out;
}

TEST(Cli, CommandLineErrorsExitTwoAndBadValuesAreNeverIgnored) {
  // CLI11's own codes (105 no subcommand, 109 unknown option, ...) become the documented 2.
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("tune x.yaml --max-evaluations 20").code, 2);
  EXPECT_EQ(run("simulate").code, 2);
  EXPECT_EQ(run("--version").code, 0);
  EXPECT_EQ(run("--help").code, 0);
  const fs::path d = scratch("cli_values");
  fs::create_directories(d);
  std::ofstream(d / "care.yaml") << "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n";
  EXPECT_EQ(run("riccati " + (d / "care.yaml").string() + " --discount 0.5").code, 0);
  for (const char* v : {"nan", "-1", "inf"}) {
    const CmdResult r = run("riccati " + (d / "care.yaml").string() + " --discount " + v);
    EXPECT_EQ(r.code, 2) << v << "\n" << r.out;
    EXPECT_NE(r.out.find("--discount"), std::string::npos) << r.out;
  }
  const CmdResult q = run("simulate " + kSource + "/problems/deluca_siciliano.yaml --q0 0,nan,0,0,0,0 --no-plots --out " +
                          (d / "out").string());
  EXPECT_EQ(q.code, 2) << q.out;
  EXPECT_NE(q.out.find("--q: value 2 is nan"), std::string::npos) << q.out;
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(Cli, AFailedReferenceIsNullAndUnknownNeverAZeroError) {
  // A scalar integrator with Q = 0: K0 = 1 stabilises, but the CARE has no stabilising solution (its
  // eigenvalues sit on the imaginary axis). The learner's error against it is unknown, not 0.
  const fs::path d = scratch("no_reference");
  fs::create_directories(d);
  std::ofstream(d / "p.yaml") << "name: no_reference\ntime_domain: continuous\nA: [[0]]\nB: [[1]]\nQ: [[0]]\nR: [[1]]\n"
                                 "initial_gain_K0: [[1]]\nx0: [1]\nsample_time: 0.001\nlearn: {algorithms: [off-policy], seed: 1}\n";
  const CmdResult r = run("learn " + (d / "p.yaml").string() + " --no-plots --out " + (d / "out").string());
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("no reference"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unknown"), std::string::npos) << r.out;
  const auto j = read_json(d / "out" / "summary.json");
  const std::string text = j.dump();
  EXPECT_EQ(text.find("\"rel_err_P\":0.0"), std::string::npos) << text.substr(0, 2000);
  EXPECT_NE(text.find("\"rel_err_P\":null"), std::string::npos);
}

// Starts the binary with `args` (no shell), stdout/stderr to /dev/null. @return its pid.
pid_t spawn_flexarm(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {kBinary};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> c;
  for (auto& x : argv) c.push_back(x.data());
  c.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open("/dev/null", O_WRONLY);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(c[0], c.data());
    _exit(127);
  }
  return pid;
}

bool any_with_prefix(const fs::path& dir, const std::string& prefix) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) return true;
  return false;
}

TEST(Cli, AnInterruptedRunLeavesNothingAndStopsItsGnuplots) {
  // SIGTERM, SIGINT and SIGHUP during the simulations, and SIGTERM while gnuplot draws: no staging
  // folder, no results folder, no gnuplot left, and the exit status is the signal's.
  const fs::path d = scratch("interrupted");
  fs::create_directories(d);
  struct Case {
    int sig;
    bool while_plotting;
  };
  for (const Case c : {Case{SIGTERM, false}, Case{SIGINT, false}, Case{SIGHUP, false}, Case{SIGTERM, true}}) {
    const std::string name = fmt::format("out{}{}", c.sig, c.while_plotting ? "p" : "");
    const fs::path out = d / name;
    const pid_t pid = spawn_flexarm({"run", kSource + "/problems/paper.yaml", "--out", out.string()});
    ASSERT_GT(pid, 0);
    fs::path staging;
    bool ready = false;
    for (int i = 0; i < 400 && !ready; ++i) {  // up to 20 s
      usleep(50000);
      for (const auto& e : fs::directory_iterator(d))
        if (e.path().filename().string().rfind(name + ".tmp-", 0) == 0) {
          staging = e.path();
          ready = !c.while_plotting || (fs::exists(staging / "plots") && !fs::is_empty(staging / "plots"));
        }
    }
    ASSERT_TRUE(ready) << name;
    ASSERT_EQ(kill(pid, c.sig), 0);
    int status = 0;
    pid_t done = 0;
    for (int i = 0; i < 600 && done == 0; ++i) {  // a watchdog: a handler that hangs fails, not blocks
      done = waitpid(pid, &status, WNOHANG);
      if (done == 0) usleep(50000);
    }
    if (done == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      FAIL() << name << ": still running 30 s after the signal";
    }
    ASSERT_EQ(done, pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == c.sig) << name << " status " << status;
    EXPECT_FALSE(any_with_prefix(d, name + ".tmp-")) << name;
    EXPECT_FALSE(fs::exists(out)) << name;
  }
  // No process of ours is left running in a staging folder (gnuplot runs with the run folder as its cwd).
  for (const auto& e : fs::directory_iterator("/proc")) {
    std::error_code ec;
    const auto cwd = fs::read_symlink(e.path() / "cwd", ec).string();
    if (!ec) {
      EXPECT_NE(cwd.rfind(d.string(), 0), 0u) << e.path() << " runs in " << cwd;
    }
  }
}

TEST(Cli, InputFilesMustBeRegularAndCsvCellsStrict) {
  const fs::path d = scratch("inputs");
  fs::create_directories(d);
  const std::string problem = kSource + "/problems/deluca_siciliano.yaml";
  for (const std::string& bad : std::vector<std::string>{"/dev/zero", d.string()}) {  // a device (used to hang), a folder
    const CmdResult r = run("simulate " + bad + " --no-plots --out " + (d / "out").string());
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.out;
    EXPECT_NE(r.out.find("regular file"), std::string::npos) << r.out;
  }
  // A torque profile with a UTF-8 byte-order mark reads its 't' column; a repeated column, a hex cell
  // and a repeated --columns entry are errors that name what is wrong.
  std::ofstream(d / "bom.csv") << "\xEF\xBB\xBFt,tau1,tau2\n0,0.01,0\n0.02,0,0\n";
  EXPECT_EQ(run("simulate " + problem + " --torque " + (d / "bom.csv").string() + " --t-end 0.05 --no-plots --out " +
                (d / "bom_out").string()).code, 0);
  std::ofstream(d / "dup.csv") << "t,tau1,tau1,tau2\n0,0,0,0\n";
  const CmdResult dup = run("simulate " + problem + " --torque " + (d / "dup.csv").string() + " --no-plots --out " +
                            (d / "out").string());
  EXPECT_EQ(dup.code, 2) << dup.out;
  EXPECT_NE(dup.out.find("'tau1' appears twice"), std::string::npos) << dup.out;
  std::ofstream(d / "hex.csv") << "t,tau1,tau2\n0,0x10,0\n";
  const CmdResult hex = run("simulate " + problem + " --torque " + (d / "hex.csv").string() + " --no-plots --out " +
                            (d / "out").string());
  EXPECT_EQ(hex.code, 2) << hex.out;
  EXPECT_NE(hex.out.find("hex.csv:2: column 'tau1': not a number: '0x10' (decimal numbers only)"), std::string::npos) << hex.out;
  std::ofstream(d / "log.csv") << "t,u,y\n0,1,2\n0.1,1,2\n0.2,1,3\n";
  const CmdResult twice = run("identify " + (d / "log.csv").string() + " --modal 1 --columns t,u,u --no-plots --out " +
                              (d / "out").string());
  EXPECT_EQ(twice.code, 2) << twice.out;
  EXPECT_FALSE(fs::exists(d / "out"));
}

}  // namespace
}  // namespace flexarm

// ---- full disks and concurrent writers (issue #14) ----

#include "flexarm/io/output_lock.hpp"

namespace flexarm {
namespace {

/// A tmpfs of `size` mounted at `dir` for the life of the object (root only: the test skips otherwise).
struct SmallDisk {
  fs::path dir;
  bool mounted{false};
  SmallDisk(fs::path d, const std::string& size) : dir(std::move(d)) {
    fs::create_directories(dir);
    mounted = ::geteuid() == 0 &&
              std::system(fmt::format("mount -t tmpfs -o size={} tmpfs '{}' 2>/dev/null", size, dir.string()).c_str()) == 0;
  }
  void resize(const std::string& size) const {
    ASSERT_EQ(std::system(fmt::format("mount -o remount,size={} '{}'", size, dir.string()).c_str()), 0);
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
    return out;
  }
  ~SmallDisk() {
    if (mounted) std::system(fmt::format("umount '{}'", dir.string()).c_str());
  }
};

// A disk that fills while the log is written, or while the figures are drawn: exit 2 with the cause,
// and nothing left (no results folder, no staging folder, no lock, no 0-byte PNG). A tuning run whose
// journal append fails stops with exit 2 and says how to continue; after space is freed, --resume ends
// where the uninterrupted run ends (the torn last line dropped).
TEST(Cli, AFullDiskIsAnErrorThatLeavesNothingOrAResumableJournal) {
  const fs::path root = scratch("full_disk");
  for (const auto& [size, cause] : {std::pair{"16k", "disk full"}, std::pair{"600k", "figure(s) missing or incomplete"}}) {
    SmallDisk disk(root / size, size);
    if (!disk.mounted) GTEST_SKIP() << "needs root to mount a small tmpfs (mount -t tmpfs -o size=16k)";
    const CmdResult r = run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 5 --out " +
                            (disk.dir / "run").string());
    EXPECT_EQ(r.code, 2) << size << ": " << r.out;
    EXPECT_NE(r.out.find(cause), std::string::npos) << size << ": " << r.out;
    EXPECT_TRUE(disk.entries().empty()) << size << ": left " << fmt::format("{}", fmt::join(disk.entries(), " "));
  }
  const std::string job = kSource + "/problems/tune/rigid_ct_lqr.yaml --max-evaluations 30 --no-plots --json";
  const CmdResult ref = run("tune " + job + " --out " + (root / "ref").string());
  ASSERT_EQ(ref.code, 0) << ref.out;
  SmallDisk disk(root / "tune", "40k");
  ASSERT_TRUE(disk.mounted);
  const CmdResult r = run("tune " + job + " --out " + (disk.dir / "t").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("cannot write the journal"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--resume"), std::string::npos) << r.out;
  disk.resize("4M");
  const CmdResult resumed = run("tune --resume " + (disk.dir / "t").string() + " --no-plots --json");
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  const auto a = nlohmann::json::parse(ref.out.substr(ref.out.find('{')));
  const auto b = nlohmann::json::parse(resumed.out.substr(resumed.out.find('{')));
  EXPECT_EQ(a["best"], b["best"]);
  EXPECT_EQ(a["value"], b["value"]);
}

// One writer per output: while another process holds the lock of an --out folder (here this test,
// through the same OutputLock the CLI takes), a run into it and a --resume of it are refused at once
// (exit 2, naming the lock) and write nothing.
TEST(Cli, ASecondWriterOfTheSameOutputIsRefused) {
  const fs::path root = scratch("locks");
  fs::create_directories(root);
  {
    const OutputLock held(root / "run");
    const CmdResult r = run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 0.1 --no-plots --out " +
                            (root / "run").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("another flexarm process is writing there now"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(root / "run"));
  }
  const std::string job = kSource + "/problems/tune/rigid_ct_lqr.yaml --max-evaluations 3 --no-plots";
  ASSERT_EQ(run("tune " + job + " --out " + (root / "t").string()).code, 0);
  const auto before = slurp(root / "t" / "journal.jsonl");
  {
    const OutputLock held(root / "t");
    const CmdResult r = run("tune --resume " + (root / "t").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("t.lock"), std::string::npos) << r.out;
  }
  EXPECT_EQ(slurp(root / "t" / "journal.jsonl"), before);
  EXPECT_FALSE(fs::exists(root / "t.lock"));  // released and removed with its holder
  // Without a holder the lock is free again: a run into a fresh folder works and leaves no lock file.
  const CmdResult ok = run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 0.1 --no-plots --out " +
                           (root / "run").string());
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_FALSE(fs::exists(root / "run.lock"));
}

}  // namespace
}  // namespace flexarm

namespace {

// Issue #35's messages, the first of them: learn given an arm problem says what it reads instead of
// "unknown key"; linearize's summary lists every figure it drew (loops.png with a controller).
TEST(Cli, LearnOnAnArmProblemAndLinearizeFiguresSayWhatTheyAre) {
  const fs::path d = scratch("polish");
  const CmdResult l = run("learn " + kSource + "/problems/paper.yaml --out " + (d / "learn").string());
  EXPECT_EQ(l.code, 2) << l.out;
  EXPECT_NE(l.out.find("this is an arm problem"), std::string::npos) << l.out;
  const CmdResult r = run("linearize " + kSource + "/problems/paper.yaml --controller pd --out " + (d / "lin").string());
  EXPECT_TRUE(r.code == 0 || r.code == 3) << r.out;
  const auto j = nlohmann::json::parse(slurp(d / "lin" / "summary.json"));
  EXPECT_EQ(j["figures"], nlohmann::json({"plots/bode.png", "plots/sigma.png", "plots/step.png", "plots/impulse.png",
                                          "plots/loops.png", "plots/nyquist.png"}))
      << j["figures"];
  for (const auto& f : j["figures"]) EXPECT_TRUE(fs::exists(d / "lin" / f.get<std::string>())) << f;
}

}  // namespace
