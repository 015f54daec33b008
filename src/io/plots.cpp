#include "flexarm/io/plots.hpp"

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

namespace flexarm {
namespace {

namespace fs = std::filesystem;

struct Series {
  std::string file, column, title;
};

std::string plot_cmd(const std::vector<Series>& s) {
  std::string out = "plot ";
  for (size_t i = 0; i < s.size(); ++i)
    out += fmt::format("{}'{}' using 't':'{}' with lines lw 1.5 title '{}'", i ? ", " : "", s[i].file, s[i].column,
                       s[i].title);
  return out + "\n";
}

std::string header(const std::string& png, int w, int h) {
  // `reset` first: one gnuplot process draws several scripts, and a range or log scale one script sets
  // (the payload figure's yrange [0:*]) must not carry over into the next (it cut every overlay's
  // negative half).
  return fmt::format(
      "reset\nset terminal pngcairo noenhanced size {},{} font 'Sans,9'\nset output '{}'\nset datafile separator ','\n"
      "set datafile columnheaders\nset grid\nset key top right\n",
      w, h, png);
}

bool has(const ControllerRun& r, const std::string& c) { return r.result.log.column(c) >= 0; }

/// The script with every path inside `dir` made relative to it.
std::string relative_to(const fs::path& dir, std::string script) {
  const std::string prefix = dir.string() + "/";
  for (size_t at = script.find(prefix); at != std::string::npos; at = script.find(prefix, at))
    script.erase(at, prefix.size());
  return script;
}

}  // namespace

std::string make_plots(const StagedDirectory& dir, const std::vector<ControllerRun>& runs) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) return "gnuplot not found: no figures";
  const fs::path pd = dir.path() / "plots";
  fs::create_directories(pd);
  std::vector<std::string> scripts;
  // Paths in the scripts are relative to the run directory and gnuplot runs there, so that the scripts
  // still work after the staged directory is renamed into place.
  auto add = [&](const std::string& name, const std::string& text) {
    write_file_atomic(pd / (name + ".gp"), relative_to(dir.path(), text));
    scripts.push_back("plots/" + name + ".gp");
  };
  for (const auto& r : runs) {
    const std::string f = (dir.path() / (r.name + ".csv")).string();
    std::string s = header((pd / (r.name + ".png")).string(), 1400, 1500);
    s += fmt::format("set multiplot layout 4,2 title '{}: the paper''s Fig. 5-7 panels'\nset xlabel 't [s]'\n", r.name);
    s += "set title '(a) joint tracking errors [rad]'\n" + plot_cmd({{f, "e1", "e1"}, {f, "e2", "e2"}});
    s += "set title '(b) joint 1 [rad]'\n" + plot_cmd({{f, "theta1_ref", "reference"}, {f, "theta1", "theta1"}});
    s += "set title '(c) joint 2 [rad]'\n" + plot_cmd({{f, "theta2_ref", "reference"}, {f, "theta2", "theta2"}});
    s += "set title '(d) tip deflections [m]'\n" + plot_cmd({{f, "tip_defl1", "link 1"}, {f, "tip_defl2", "link 2"}});
    for (int link = 1; link <= 2; ++link) {
      std::vector<Series> modes;
      for (int j = 1; j <= 4; ++j) {
        const std::string c = fmt::format("delta{}_{}", link, j);
        if (has(r, c)) modes.push_back({f, c, c});
      }
      s += fmt::format("set title '({}) link-{} mode deflections'\n", link == 1 ? 'e' : 'f', link);
      s += modes.empty() ? "set label 1 'rigid link' at graph 0.5,0.5 center\nplot NaN notitle\nunset label 1\n"
                         : plot_cmd(modes);
    }
    s += "set title '(g) joint 1 torque [N m]'\n" + plot_cmd({{f, "tau1", "applied"}, {f, "tau1_cmd", "commanded"}});
    s += "set title '(h) joint 2 torque [N m]'\n" + plot_cmd({{f, "tau2", "applied"}, {f, "tau2_cmd", "commanded"}});
    s += "unset multiplot\n";
    add(r.name, s);
    if (has(r, "mass_hat")) {
      add(r.name + "_estimate", header((pd / (r.name + "_estimate.png")).string(), 900, 450) +
                                     "set title 'adaptive payload-mass estimate [kg]'\nset xlabel 't [s]'\n" +
                                     plot_cmd({{f, "payload", "true tip mass"}, {f, "mass_hat", "estimate"}}));
    }
    if (has(r, "rl_k_err")) {
      // The learned gain's distance to the optimum of the current payload; the payload steps marked.
      std::string marks;
      for (const auto& step : r.payload_steps) marks += fmt::format("set arrow from {0},graph 0 to {0},graph 1 nohead dt 2\n", step);
      add(r.name + "_convergence", header((pd / (r.name + "_convergence.png")).string(), 900, 450) +
                                        "set title 'rl\\_modal: scaled ||K - K*|| / ||K*|| (K* of the current payload; steps dashed)'\n"
                                        "set xlabel 't [s]'\nset logscale y\n" + marks +
                                        plot_cmd({{f, "rl_k_err", "||K - K*|| / ||K*||"}, {f, "rl_cost_gap", "J(K)/J* - 1"}}) +
                                        "unset logscale y\nunset arrow\n");
    }
    if (has(r, "rl_kp1")) {
      add(r.name + "_gains", header((pd / (r.name + "_gains.png")).string(), 900, 450) +
                                  "set title 'RL policy gains u = -K x'\nset xlabel 't [s]'\n" +
                                  plot_cmd({{f, "rl_kp1", "K_p1"}, {f, "rl_kp2", "K_p2"}, {f, "rl_kd1", "K_d1"},
                                            {f, "rl_kd2", "K_d2"}}));
    }
  }
  if (!runs.empty()) {
    const std::string f0 = (dir.path() / (runs.front().name + ".csv")).string();
    add("payload", header((pd / "payload.png").string(), 900, 400) +
                       "set title 'tip payload (Fig. 8) [kg]'\nset xlabel 't [s]'\nset yrange [0:*]\n" +
                       plot_cmd({{f0, "payload", "tip mass"}}));
    for (const char* q : {"e1", "e2", "tip_defl1", "tip_defl2", "tau1", "tau2"}) {
      std::vector<Series> s;
      for (const auto& r : runs) s.push_back({(dir.path() / (r.name + ".csv")).string(), q, r.name});
      add(std::string("overlay_") + q, header((pd / (std::string("overlay_") + q + ".png")).string(), 1000, 450) +
                                           fmt::format("set title '{}: all controllers'\nset xlabel 't [s]'\n", q) +
                                           plot_cmd(s));
    }
  }
  // Two gnuplot processes (2 cores), each on half of the scripts.
  std::string half[2] = {"gnuplot", "gnuplot"};
  for (size_t i = 0; i < scripts.size(); ++i) half[i % 2] += " '" + scripts[i] + "'";
  const std::string log = "plots/gnuplot.log";
  const std::string cmd = "cd '" + dir.path().string() + "' && ( " + half[0] + " > '" + log + ".0' 2>&1 & " + half[1] + " > '" + log +
                          ".1' 2>&1; s1=$?; wait $!; s0=$?; cat '" + log + ".0' '" + log + ".1' > '" + log +
                          "'; rm -f '" + log + ".0' '" + log + ".1'; [ $s0 -eq 0 ] && [ $s1 -eq 0 ] )";
  if (std::system(cmd.c_str()) != 0) return "gnuplot failed (see plots/gnuplot.log)";
  return {};
}

std::string run_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) return "gnuplot not found: no figure";
  write_file_atomic(dir / (name + ".gp"), relative_to(dir, script));
  const std::string cmd = fmt::format("cd '{}' && gnuplot '{}.gp' > gnuplot.log 2>&1", dir.string(), name);
  if (std::system(cmd.c_str()) != 0) return "gnuplot failed (see gnuplot.log)";
  return {};
}

}  // namespace flexarm
