#include "flexarm/schema/run_plots.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/io/process.hpp"
#include "flexarm/io/script_string.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

struct Series {
  std::string file, column, title;
  std::string style{"lw 1.5"};  ///< after `with lines`
};

/// The columns of each drawing table by its file: the scripts name columns by number, since gnuplot
/// looks a named column ('t':'e1') up again on every row — measured: half of a 4 x 2 panel figure's
/// 0.63 s (0.31 s with no output at all; 0.06 s by number).
using TableColumns = std::map<std::string, std::vector<std::string>>;

std::string plot_cmd(const std::vector<Series>& s, const TableColumns& tables) {
  auto number = [&](const Series& x, const std::string& c) {
    const auto& cols = tables.at(x.file);
    const auto it = std::find(cols.begin(), cols.end(), c);
    FLEXARM_CHECK(it != cols.end(), "plots: column " + c + " not in " + x.file);
    return static_cast<long>(it - cols.begin()) + 1;
  };
  std::string out = "plot ";
  for (size_t i = 0; i < s.size(); ++i)
    out += fmt::format("{}{} using {}:{} with lines {} title {}", i ? ", " : "", script_string(s[i].file),
                       number(s[i], "t"), number(s[i], s[i].column), s[i].style, script_string(s[i].title));
  return out + "\n";
}

bool has(const ControllerRun& r, const std::string& c) { return r.result.log.column(c) >= 0; }

std::string data_file(const std::string& run) { return "plots/" + run + ".dat"; }
std::string png_file(const std::string& figure) { return "plots/" + figure + ".png"; }

/// The figures' scripts as they are written, with their outputs and estimated cost (seconds: 0.1 per
/// figure, 0.015 per drawn series). Paths in the scripts are relative to the run directory and gnuplot
/// runs there, so that the scripts still work after the staged directory is renamed into place.
struct FigureSet {
  const StagedDirectory& dir;
  fs::path pd;
  TableColumns columns;
  std::vector<std::string> scripts;
  std::vector<fs::path> pngs;
  std::vector<double> costs;

  void add(const std::string& name, const std::string& script) {
    write_file_atomic(pd / (name + ".gp"), script);
    scripts.push_back("plots/" + name + ".gp");
    double cost = 0.0;
    for (size_t at = script.find("set output"); at != std::string::npos; at = script.find("set output", at + 1)) cost += 0.1;
    for (size_t at = script.find(" with lines"); at != std::string::npos; at = script.find(" with lines", at + 1))
      cost += 0.015;
    costs.push_back(cost);
    for (auto& png : script_outputs(script, dir.path())) pngs.push_back(std::move(png));
  }
  std::string plot(const std::vector<Series>& s) const { return plot_cmd(s, columns); }

  /// The paper's Fig. 5-7 panels of one controller, and its estimate, convergence and gains figures.
  void controller_figures(const ControllerRun& r) {
    const std::string f = data_file(r.name);
    std::string s = gnuplot_header(png_file(r.name), 1400, 1500);
    s += fmt::format("set multiplot layout 4,2 title {}\nset xlabel 't [s]'\n",
                     script_string(r.name + ": the paper's Fig. 5-7 panels"));
    s += "set title '(a) joint tracking errors [rad]'\n" + plot({{f, "e1", "e1"}, {f, "e2", "e2"}});
    s += "set title '(b) joint 1 [rad]'\n" + plot({{f, "theta1_ref", "reference"}, {f, "theta1", "theta1"}});
    s += "set title '(c) joint 2 [rad]'\n" + plot({{f, "theta2_ref", "reference"}, {f, "theta2", "theta2"}});
    s += "set title '(d) tip deflections [m]'\n" + plot({{f, "tip_defl1", "link 1"}, {f, "tip_defl2", "link 2"}});
    for (int link = 1; link <= 2; ++link) {
      std::vector<Series> modes;
      for (int j = 1; j <= 4; ++j) {
        const std::string c = fmt::format("delta{}_{}", link, j);
        if (has(r, c)) modes.push_back({f, c, c});
      }
      s += fmt::format("set title '({}) link-{} mode deflections'\n", link == 1 ? 'e' : 'f', link);
      s += modes.empty() ? "set label 1 'rigid link' at graph 0.5,0.5 center\nplot NaN notitle\nunset label 1\n"
                         : plot(modes);
    }
    s += "set title '(g) joint 1 torque [N m]'\n" + plot({{f, "tau1", "applied"}, {f, "tau1_cmd", "commanded"}});
    s += "set title '(h) joint 2 torque [N m]'\n" + plot({{f, "tau2", "applied"}, {f, "tau2_cmd", "commanded"}});
    s += "unset multiplot\n";
    add(r.name, s);
    if (has(r, "mass_hat")) {
      add(r.name + "_estimate", gnuplot_header(png_file(r.name + "_estimate"), 900, 450) +
                                     "set title 'adaptive payload-mass estimate'\nset xlabel 't [s]'\nset ylabel 'tip mass [kg]'\n"
                                     "set key outside right\n" +
                                     plot({{f, "payload", "true tip mass"}, {f, "mass_hat", "estimate"}}));
    }
    if (has(r, "rl_k_err")) {
      // The learned gain's distance to the optimum of the current payload; the payload steps marked.
      std::string marks;
      for (const auto& step : r.payload_steps) marks += fmt::format("set arrow from {0},graph 0 to {0},graph 1 nohead dt 2\n", step);
      const std::string title = r.name + ": scaled ||K - K*|| / ||K*|| (K* of the current payload; steps dashed)";
      add(r.name + "_convergence", gnuplot_header(png_file(r.name + "_convergence"), 900, 450) + "set title " +
                                        script_string(title) + "\nset xlabel 't [s]'\nset ylabel 'relative error [-]'\nset key outside right\n"
                                        "set logscale y\nset format y '%.0e'\n" + marks +
                                        plot({{f, "rl_k_err", "||K - K*|| / ||K*||"}, {f, "rl_cost_gap", "J(K)/J* - 1"}}) +
                                        "unset logscale y\nset format y\nunset arrow\n");
    }
    if (has(r, "rl_kp1")) {
      // Joint 2 dashed and thinner over joint 1: with equal gains (Table II's 4.5 / 5.5 on both joints)
      // the two lines coincide, and both stay visible.
      add(r.name + "_gains", gnuplot_header(png_file(r.name + "_gains"), 900, 450) +
                                  "set title 'RL policy gains u = -K x (joint 2 dashed: it lies on joint 1 where they are equal)'\n"
                                  "set xlabel 't [s]'\nset ylabel 'gain [1/s^2, 1/s]'\nset key outside right\n" +
                                  plot({{f, "rl_kp1", "K_p1", "lw 3"}, {f, "rl_kp2", "K_p2", "lw 1.5 dt 2"},
                                        {f, "rl_kd1", "K_d1", "lw 3"}, {f, "rl_kd2", "K_d2", "lw 1.5 dt 2"}}));
    }
  }

  /// The payload (Fig. 8) and one overlay of every controller per quantity.
  void overlays(const std::vector<ControllerRun>& runs) {
    if (runs.empty()) return;
    const std::string f0 = data_file(runs.front().name);
    add("payload", gnuplot_header(png_file("payload"), 900, 400) +
                       "set title 'tip payload (Fig. 8) [kg]'\nset xlabel 't [s]'\nset yrange [0:*]\n" +
                       plot({{f0, "payload", "tip mass"}}));
    const std::vector<std::pair<const char*, const char*>> quantities = {
        {"e1", "joint 1 error e1 [rad]"}, {"e2", "joint 2 error e2 [rad]"},   {"tip_defl1", "link 1 tip deflection [m]"},
        {"tip_defl2", "link 2 tip deflection [m]"}, {"tau1", "joint 1 torque [N m]"}, {"tau2", "joint 2 torque [N m]"}};
    for (const auto& [q, label] : quantities) {
      std::vector<Series> s;
      for (const auto& r : runs) s.push_back({data_file(r.name), q, r.name});
      add(std::string("overlay_") + q,
          gnuplot_header(png_file(std::string("overlay_") + q), 1100, 450) +
              fmt::format("set title {}\nset xlabel 't [s]'\nset ylabel {}\nset key outside right\n",
                          script_string(std::string(label) + ": all controllers"), script_string(label)) +
              plot(s));
    }
  }

  /// Two gnuplot processes (2 cores), the scripts shared by their estimated cost (longest first onto the
  /// less loaded: the 4 x 2 panel figures cost ~4x an overlay; measured, per figure ~0.1 s of surface and
  /// PNG encoding plus ~15 ms per drawn series); no shell (the paths come from problem names and --out),
  /// the run directory as the working directory, one log.
  std::string draw() const {
    std::vector<std::string> half[2] = {{"gnuplot"}, {"gnuplot"}};
    double load[2] = {0.0, 0.0};
    for (const size_t i : costliest_first(costs)) {
      const int k = load[0] <= load[1] ? 0 : 1;
      half[k].push_back(scripts[i]);
      load[k] += costs[i];
    }
    const fs::path log = dir.path() / "plots" / "gnuplot.log";
    const ChildProcess a = start_program(half[0], dir.path(), log), b = start_program(half[1], dir.path(), log);
    const int sa = wait_program(a), sb = wait_program(b);
    require_figures(pngs, log);
    if (sa != 0 || sb != 0) return "gnuplot failed (see plots/gnuplot.log)";
    return {};
  }
};

}  // namespace

std::string make_plots(const StagedDirectory& dir, const std::vector<ControllerRun>& runs) {
  if (!program_on_path("gnuplot")) return "gnuplot not found: no figures";
  FigureSet figures{dir, dir.path() / "plots", {}, {}, {}, {}};
  fs::create_directories(figures.pd);
  // Each figure reads a drawing table beside the scripts (plots/<controller>.dat: the drawn columns,
  // min–max decimated to kDrawRows rows) instead of the whole log: gnuplot parses a file once per
  // curve, and the 50 s logs have ~40 columns.
  // 400 buckets: 1.5 px each in a panel (~600 px wide), 2.2 px in an overlay (~900 px); the min–max
  // envelope of each bucket is exact, only detail inside a bucket's 1–2 px is not drawn. Measured: a
  // 4 x 2 panel figure 0.42 s with 700 buckets, 0.34 s with 350.
  constexpr size_t kDrawRows = 800;
  std::vector<std::string> drawn = {"e1",       "e2",       "theta1_ref", "theta1",      "theta2_ref", "theta2",
                                    "tip_defl1", "tip_defl2", "tau1",       "tau1_cmd",    "tau2",       "tau2_cmd",
                                    "payload",  "mass_hat", "rl_k_err",   "rl_cost_gap", "rl_kp1",     "rl_kp2",
                                    "rl_kd1",   "rl_kd2"};  // those a run lacks are left out of its table
  for (int link = 1; link <= 2; ++link)
    for (int j = 1; j <= 4; ++j) drawn.push_back(fmt::format("delta{}_{}", link, j));
  std::vector<Table> tables;
  for (const auto& r : runs) {
    tables.push_back(drawing_table(r.result.log, drawn, kDrawRows));
    figures.columns[data_file(r.name)] = tables.back().columns;
  }
  for (const auto& r : runs) figures.controller_figures(r);
  figures.overlays(runs);
  for (size_t i = 0; i < runs.size(); ++i) write_file_atomic(dir.path() / data_file(runs[i].name), to_csv(tables[i]));
  return figures.draw();
}

}  // namespace flexarm
