// The design bench from the shell: an excitation in a problem, logs with the rig's readings at the
// control period, and `flexarm frf` on them against linearize's model (PRBS on both joints, a chirp on
// one), with the bad inputs named and nothing left behind.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "flexarm/core/types.hpp"
#include "flexarm/io/csv.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSource = FLEXARM_SOURCE_DIR;
const std::string kExperiment = kSource + "/problems/experiment.yaml";
using flexarm::testing::run;
using flexarm::testing::scratch;
using flexarm::testing::slurp;

TEST(Experiment, TheLogCarriesTheRigReadingsAtTheControlPeriodWithTheExcitation) {
  const fs::path out = scratch("experiment_log");
  const auto r = run("simulate " + kExperiment + " --t-end 5 --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("excitation: prbs on the torque: ±[1, 0.1] N m, order 10 (period 1023 clocks of 0.01 s"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("logged readings: meas_theta1, meas_theta2, meas_strain1, meas_strain2"), std::string::npos) << r.out;
  const auto log = flexarm::read_csv_columns((out / "pd.csv").string(),
                                             {"t", "theta1", "meas_theta1", "meas_strain1", "tau1", "tau1_cmd"});
  ASSERT_EQ(log.rows(), 5001);  // every 1 ms hold: the default with an excitation
  EXPECT_DOUBLE_EQ(log(1, 0), 0.001);
  const double res = 2 * M_PI / 4096;
  double worst = 0;
  long switches = 0;
  for (Eigen::Index k = 0; k < log.rows(); ++k) {
    const double counts = log(k, 2) / res;
    EXPECT_NEAR(counts, std::round(counts), 1e-6) << "row " << k;  // quantised to the encoder's counts
    worst = std::max(worst, std::abs(log(k, 2) - log(k, 1)));
    if (k > 0) switches += std::abs(log(k, 5) - log(k - 1, 5)) > 1.0;  // a PRBS flip is a 2 N m jump
  }
  EXPECT_LE(worst, res / 2 + 1e-12);
  EXPECT_GT(worst, res / 4);  // and really rounded
  EXPECT_GT(switches, 100);   // ~250 flips in 5 s of a 10 ms PRBS
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_NE(summary["excitation"].get<std::string>().find("prbs"), std::string::npos);
  const std::string resolved = slurp(out / "problem.resolved.yaml");
  EXPECT_NE(resolved.find("excitation:"), std::string::npos);
  EXPECT_NE(resolved.find("resolution: 0.0015339807878856412"), std::string::npos) << resolved;
  // The resolved problem runs again to the same log (the seed and every key are in it).
  const fs::path again = scratch("experiment_log_again");
  ASSERT_EQ(run("simulate " + (out / "problem.resolved.yaml").string() + " --t-end 5 --no-plots --out " + again.string()).code, 0);
  EXPECT_EQ(slurp(out / "pd.csv"), slurp(again / "pd.csv"));
}

TEST(Experiment, AFilterLogsTheReadingsItTookAndACoarseLogIsNamed) {
  const fs::path out = scratch("experiment_filter");
  // lqr through the paper rig's encoders and strain gauges: the readings the Kalman filter used.
  const auto r = run("run " + kSource + "/problems/paper_sensors.yaml --t-end 1 --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto log = flexarm::read_csv_columns((out / "lqr.csv").string(), {"theta1", "meas_theta1"});
  double s2 = 0;
  for (Eigen::Index k = 1; k < log.rows(); ++k) s2 += std::pow(log(k, 1) - log(k, 0), 2);
  const double std_err = std::sqrt(s2 / static_cast<double>(log.rows() - 1));
  EXPECT_NEAR(std_err, 4.43e-4, 0.15 * 4.43e-4);  // sensors.encoders.noise of paper_sensors.yaml
  // An excitation logged every 10 ms while the torque changes every 1 ms: said in the table and the warnings.
  const fs::path coarse = scratch("experiment_coarse");
  const auto c = run("simulate " + kExperiment + " --t-end 2 --set simulation.output_period=0.01 --no-plots --out " +
                     coarse.string());
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("log coarser than the hold"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("identification from it assumes the torque held between rows"), std::string::npos) << c.out;
}

/// frf's summary of a log against the experiment's model.
nlohmann::json frf(const fs::path& log, const std::string& args, const std::string& name, int expect_code = 0) {
  const fs::path out = scratch(name);
  const auto r = run("frf " + log.string() + " " + args + " --problem " + kExperiment + " --no-plots --out " + out.string());
  EXPECT_EQ(r.code, expect_code) << r.out;
  if (r.code != expect_code) return {};
  const std::string csv = slurp(out / "frf.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "input,output,frequency_hz,magnitude_db,phase_deg,coherence,magnitude_db_low,magnitude_db_high,"
            "phase_error_deg,model_magnitude_db,model_phase_deg");
  EXPECT_TRUE(fs::exists(out / "versions.json") && fs::exists(out / "problem.resolved.yaml"));
  auto j = nlohmann::json::parse(slurp(out / "summary.json"));
  j["stdout"] = r.out;
  return j;
}

TEST(Experiment, TheFrfOfAPrbsOnBothJointsIsLinearizesModel) {
  const fs::path out = scratch("experiment_prbs");
  ASSERT_EQ(run("simulate " + kExperiment + " --no-plots --out " + out.string()).code, 0);
  const auto j = frf(out / "pd.csv", "--inputs tau1,tau2 --outputs meas_strain1,meas_theta2 --t-start 1", "frf_prbs");
  ASSERT_TRUE(j.contains("pairs")) << j.dump();
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["model"], "ZOH at 0.001 s");
  ASSERT_EQ(j["pairs"].size(), 4u);
  for (const auto& p : j["pairs"]) {
    // Through quantised encoders and noisy gauges, in closed loop: within a fraction of a dB where measured.
    EXPECT_GT(p["measured_frequencies"].get<long>(), 80) << p.dump();
    EXPECT_LT(p["model_median_deviation_db"].get<double>(), 0.6) << p.dump();
    EXPECT_LT(p["measured_from_hz"].get<double>(), 6.0) << p.dump();
    EXPECT_GT(p["measured_to_hz"].get<double>(), 60.0) << p.dump();
  }
}

TEST(Experiment, TheFrfOfAChirpOnOneJointSaysWhatItLeavesOut) {
  const fs::path out = scratch("experiment_chirp");
  ASSERT_EQ(run("simulate " + kExperiment +
                " --set excitation.type=chirp --set excitation.band_hz=[0.5,60] --set excitation.amplitude=[1.0,0] "
                "--no-plots --out " + out.string())
                .code,
            0);
  const auto j = frf(out / "pd.csv", "--inputs tau1 --outputs theta1,tip_defl1", "frf_chirp");
  ASSERT_TRUE(j.contains("pairs")) << j.dump();
  for (const auto& p : j["pairs"]) {
    EXPECT_GT(p["measured_frequencies"].get<long>(), 100) << p.dump();
    EXPECT_LT(p["model_median_deviation_db"].get<double>(), 0.3) << p.dump();
  }
  // Joint 2's PD torque moves with the arm: an input the estimate leaves out, named.
  EXPECT_NE(j["stdout"].get<std::string>().find("tau2 varies in the log but is not an input"), std::string::npos);
  // Both torques as inputs when only one is excited: the feedback follows the chirp, and the two columns
  // are refused at (nearly) every frequency instead of being guessed.
  const auto both = frf(out / "pd.csv", "--inputs tau1,tau2 --outputs theta1", "frf_chirp_both");
  ASSERT_TRUE(both.contains("pairs"));
  EXPECT_LT(both["pairs"][1]["measured_frequencies"].get<long>(), 10) << both.dump();
}

TEST(Experiment, FrfRefusesBadInputByName) {
  const fs::path out = scratch("experiment_bad");
  ASSERT_EQ(run("simulate " + kExperiment + " --t-end 2 --no-plots --out " + out.string()).code, 0);
  const fs::path res = scratch("frf_bad");
  auto r = run("frf " + (out / "pd.csv").string() + " --outputs strain9 --out " + res.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--outputs 'strain9': no such column in"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("meas_strain1"), std::string::npos) << r.out;  // the columns it has are listed
  r = run("frf " + (out / "pd.csv").string() + " --segment 3000 --out " + res.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--segment"), std::string::npos) << r.out;
  r = run("frf " + (out / "pd.csv").string() + " --method fft --out " + res.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--method: must be welch or etfe, got 'fft'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(res));
  // A log without excitation: nothing to estimate, said as a status (exit 3), not an estimate.
  const fs::path quiet = scratch("experiment_quiet");
  ASSERT_EQ(run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 2 --no-plots --out " + quiet.string()).code, 0);
  r = run("frf " + (quiet / "pd.csv").string() + " --inputs tau1 --outputs theta1 --no-plots --out " + res.string());
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("status not_measured"), std::string::npos) << r.out;
}

TEST(Experiment, AGreyBoxFitOfACoarseLogIsACandidateWithItsCauseAndAtTheHoldIdentified) {
  // The experiment's arm with a 0.4 kg payload, 3 s; logged every 10 ms while the PD changes the torque
  // every 1 ms, and at the 1 ms hold (the true signals: no sensor noise).
  const std::string arm = kExperiment + " --set plant.payload.mass=0.4 --set simulation.t_end=3 --set sensors.log=false";
  const fs::path coarse = scratch("gb_coarse"), fine = scratch("gb_fine");
  ASSERT_EQ(run("simulate " + arm + " --set simulation.output_period=0.01 --no-plots --out " + coarse.string()).code, 0);
  ASSERT_EQ(run("simulate " + arm + " --no-plots --out " + fine.string()).code, 0);
  const std::string fit = " --problem " + kExperiment + " --estimate plant.payload.mass --starts 1 --no-plots --progress none --out ";
  const fs::path a = scratch("gb_coarse_id");
  const auto c = run("identify " + (coarse / "pd.csv").string() + fit + a.string());
  EXPECT_EQ(c.code, 3) << c.out;  // not ok: the fit does not hold, and says why
  EXPECT_NE(c.out.find("held torque: the log's rows are 0.01 s apart, the problem's control period is 0.001 s"),
            std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(a / "identified.problem.yaml"));
  const std::string candidate = slurp(a / "candidate.problem.yaml");
  EXPECT_EQ(candidate.rfind("# NOT IDENTIFIED — status ", 0), 0u) << candidate.substr(0, 200);
  const auto j = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_NE(j["status"], "ok");
  EXPECT_EQ(j["problem_file"], "candidate.problem.yaml");
  // At the hold: the payload recovered, written as identified, no held-torque note.
  const fs::path b = scratch("gb_fine_id");
  const auto f = run("identify " + (fine / "pd.csv").string() + fit + b.string());
  ASSERT_EQ(f.code, 0) << f.out;
  EXPECT_EQ(f.out.find("held torque"), std::string::npos) << f.out;
  const auto k = nlohmann::json::parse(slurp(b / "summary.json"));
  EXPECT_NEAR(k["parameters"]["plant.payload.mass"]["value"].get<double>(), 0.4, 1e-3) << k.dump();
  EXPECT_TRUE(fs::exists(b / "identified.problem.yaml"));
}

TEST(Bench, TheConventionsEveryCommandShares) {
  // simulate and run print their summary with --json, the results folder and the figures in it.
  const fs::path sim = scratch("bench_sim");
  auto r = run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 1 --json --out " + sim.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["results"], sim.string());
  ASSERT_TRUE(j["figures"].is_array()) << j["figures"];
  for (const auto& f : j["figures"]) EXPECT_TRUE(fs::exists(sim / f.get<std::string>())) << f;
  // The resolved problem writes each number in its shortest exact form (0.119, not 0.11899999999999999).
  const fs::path set = scratch("bench_set");
  ASSERT_EQ(run("simulate " + kSource + "/problems/paper.yaml --controller pd --t-end 0.1 --set plant.payload.mass=0.119 "
                "--no-plots --out " + set.string()).code, 0);
  const std::string resolved = slurp(set / "problem.resolved.yaml");
  EXPECT_NE(resolved.find("mass: 0.119\n"), std::string::npos);
  EXPECT_EQ(resolved.find("0.11899999999999999"), std::string::npos);
  EXPECT_NE(resolved.find("t_end: 0.1\n"), std::string::npos);
  // riccati: u = -K x, X and the closed-loop eigenvalues in the text, --out writes the summary.
  const fs::path ric = scratch("bench_riccati");
  r = run("riccati --plant " + kSource + "/problems/paper.yaml --out " + ric.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("K (u = -K x)"), std::string::npos);
  EXPECT_NE(r.out.find("X of auto:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("closed-loop eigenvalues of A - B K (stable: Re < 0):"), std::string::npos) << r.out;
  const auto rj = nlohmann::json::parse(slurp(ric / "summary.json"));
  ASSERT_EQ(rj["closed_loop_eigenvalues"].size(), 12u);
  for (const auto& z : rj["closed_loop_eigenvalues"]) EXPECT_LT(z[0].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(ric / "versions.json"));
  EXPECT_EQ(run("riccati --plant " + kSource + "/problems/paper.yaml --out " + ric.string()).code, 2);  // not empty
  // tune --force replaces a non-empty --out (without it: refused, pointing at --resume and --force).
  const fs::path tune = scratch("bench_tune");
  fs::create_directories(tune);
  std::ofstream(tune / "stale.txt") << "old";
  const std::string job = "tune " + kSource + "/problems/tune/paper_move_pd.yaml --max-evaluations 2 --progress none --no-plots --out " +
                          tune.string();
  r = run(job);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("or replace it with --force"), std::string::npos) << r.out;
  r = run(job + " --force");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(tune / "stale.txt"));
  EXPECT_TRUE(fs::exists(tune / "journal.jsonl"));
}

TEST(Bench, TheRunTableNotesALinearLoopThatIsUnstable) {
  // Computed torque on the paper's undamped arm: its sampled loop has a 1.29 Hz flexible mode at -0.03 %
  // damping (the ZOH's delay against an undamped mode). 0.1 % of modal damping makes it stable.
  const std::string base = "run " + kSource + "/problems/paper.yaml --set run.controllers=[ct_pid,pd] --t-end 1 --no-plots";
  const fs::path a = scratch("notes_undamped"), b = scratch("notes_damped");
  auto r = run(base + " --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(j["controllers"]["ct_pid"]["notes"], nlohmann::json::array({"linear loop unstable"})) << r.out;
  EXPECT_NE(r.out.find("spectral radius 1.0000023"), std::string::npos) << r.out;
  EXPECT_TRUE(j["controllers"]["pd"]["notes"].empty());
  // The adaptive law's payload estimate does not follow the pick-up at 15 s (0.158 kg against 0.357 kg).
  const fs::path c = scratch("notes_adaptive");
  r = run("run " + kSource + "/problems/paper.yaml --set run.controllers=[adaptive] --t-end 20 --no-plots --out " + c.string());
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(slurp(c / "summary.json"));
  EXPECT_EQ(j["controllers"]["adaptive"]["notes"], nlohmann::json::array({"estimate not tracking"})) << r.out;
  EXPECT_NE(r.out.find("of the +0.2 kg step at 15 s by 20 s"), std::string::npos) << r.out;
  r = run(base + " --set plant.damping.modal_zeta=0.001 --out " + b.string());
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(slurp(b / "summary.json"));
  EXPECT_TRUE(j["controllers"]["ct_pid"]["notes"].empty()) << r.out;
}

}  // namespace
