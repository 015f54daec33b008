// A user's compensator on sensor readings (controllers.statespace): the Tustin notch against its closed
// form, the LQG loop's own compensator run as a state-space law against the lqr it came from (the same
// run, the same margins), and its keys' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "flexarm/control/modal_lqr.hpp"
#include "flexarm/control/statespace_controller.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/linearize_job/linearize_job.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Complex response(const DiscreteSystem& d, double f, double T) {
  const Complex z = std::exp(Complex(0, 2 * M_PI * f * T));
  const CMat I = CMat::Identity(d.A.rows(), d.A.cols());
  return (d.C.cast<Complex>() * (z * I - d.A.cast<Complex>()).inverse() * d.B.cast<Complex>() + d.D.cast<Complex>())(0, 0);
}

TEST(StateSpace, TheTustinNotchIsExactlyAtItsFrequency) {
  const double T = 0.001;
  for (const double f0 : {3.3, 36.0, 300.0}) {
    const DiscreteSystem n = tustin_notch(f0, 0.1, T);
    EXPECT_LT(std::abs(response(n, f0, T)), 1e-9) << f0;  // the prewarped zero lands on f0
    EXPECT_NEAR(std::abs(response(n, 1e-6, T)), 1.0, 1e-9);
    // Far below and the half-power width of a second-order notch: |N| = 1/sqrt(2) about f0 (1 +- zeta).
    EXPECT_NEAR(std::abs(response(n, f0 / 20, T)), 1.0, 0.01);
    EXPECT_LT(std::abs(response(n, 0.95 * f0, T)), std::abs(response(n, 0.8 * f0, T)));
    EXPECT_NEAR(std::abs(n.A.eigenvalues()(0)), std::abs(n.A.eigenvalues()(1)), 1e-12);  // a stable pair
    EXPECT_LT(n.A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  }
  EXPECT_THROW(tustin_notch(600.0, 0.1, T), InputError);
}

/// paper_sensors.yaml regulating at rest from a small offset, its lqr's LQG compensator given as a
/// statespace law on e = y_ref - y (the sign of the law: u = -(K) y).
Problem lqg_as_statespace() {
  std::string text = read(kSource + "/problems/paper_sensors.yaml");
  const std::string traj = "trajectory: {type: sine, amplitude_deg: [10, 10], omega: [0.05, 0.05]}";
  text.replace(text.find(traj), traj.size(), "trajectory: {type: sine, amplitude_deg: [0, 0], omega: [0.05, 0.05]}");
  text += "initial_state: {q: [0.02, -0.03, 0, 0, 0, 0]}\n";
  Problem p = load_problem_text(text, kSource + "/problems/paper_sensors.yaml");
  p.simulation.t_end = 3.0;
  const ArmModel model(p.plant);
  const auto lqr = make_controller("lqr", p, model);
  const auto c = lqr->linear_compensator();
  EXPECT_TRUE(c.has_value());
  auto& s = p.controllers.statespace;
  s.measurements = c->names;
  s.A = c->A;
  s.B = -c->B;
  s.C = c->C;
  s.D = -c->D;
  p.controllers.given.insert("statespace");
  // Through the file format: the writer's text read back.
  return load_problem_text(to_yaml(p), p.source);
}

TEST(StateSpace, TheLqgCompensatorAsAStateSpaceLawRunsAsTheLqrItCameFrom) {
  const Problem p = lqg_as_statespace();
  ASSERT_EQ(p.controllers.statespace.A.rows(), 12);
  const ArmModel model(p.plant);
  const SimulationSetup setup = simulation_setup(p, model);
  const auto lqr = make_controller("lqr", p, model);
  const auto ss = make_controller("statespace", p, model);
  const SimulationResult a = simulate(model, setup, *lqr), b = simulate(model, setup, *ss);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.log.rows.size(), b.log.rows.size());
  // The same readings (the filter's seed and draw order), the same law: the same run to rounding.
  for (const char* col : {"theta1", "theta2", "tip_defl1", "tau1", "meas_strain1"}) {
    const auto x = a.log.values(col), y = b.log.values(col);
    ASSERT_FALSE(x.empty()) << col;
    double scale = 0, diff = 0;
    for (size_t k = 1; k < x.size(); ++k) {
      scale = std::max(scale, std::abs(x[k]));
      diff = std::max(diff, std::abs(x[k] - y[k]));
    }
    EXPECT_LT(diff, 1e-8 * scale) << col << ": " << diff << " of " << scale;
  }
  // And linearize sees the same loop: its margins at every input and reading.
  LinearizeOptions o;
  o.points = 30;
  o.controller = "lqr";
  const LinearizeReport rl = linearize_problem(p, o);
  o.controller = "statespace";
  const LinearizeReport rs = linearize_problem(p, o);
  EXPECT_NEAR(rl.spectral_radius, rs.spectral_radius, 1e-12);
  ASSERT_EQ(rl.output_loops.size(), rs.output_loops.size());
  for (size_t i = 0; i < rl.loops.size(); ++i)
    EXPECT_NEAR(rl.loops[i].margins.disk_alpha, rs.loops[i].margins.disk_alpha, 1e-7) << i;
  for (size_t i = 0; i < rl.output_loops.size(); ++i)
    EXPECT_NEAR(rl.output_loops[i].margins.disk_alpha, rs.output_loops[i].margins.disk_alpha, 1e-7) << i;
  EXPECT_NEAR(rl.mimo_inputs.alpha, rs.mimo_inputs.alpha, 1e-6);
}

TEST(StateSpace, ANotchOnTheLawAddsItsStatesAndItsZeroToTheLoop) {
  Problem p = lqg_as_statespace();
  p.controllers.statespace.notches = {{36.6, 0.2}};
  const ArmModel model(p.plant);
  const auto ss = make_controller("statespace", p, model);
  const auto& law = dynamic_cast<const StateSpaceController&>(*ss).law();
  EXPECT_EQ(law.A.rows(), 12 + 4);
  // The law's response from a reading to a torque vanishes at the notch.
  DiscreteSystem one{law.A, law.B.col(2), law.C.row(0), law.D.block(0, 2, 1, 1)};
  EXPECT_LT(std::abs(response(one, 36.6, p.simulation.control_period)), 1e-8);
}

TEST(StateSpace, ItsKeysAreCheckedByName) {
  const std::string base = read(kSource + "/problems/paper_sensors.yaml");  // encoders and strain gauges
  auto error = [&](const std::string& spec) -> std::string {
    std::string text = base;
    text.replace(text.find("controllers:\n"), 13, "controllers:\n  statespace: " + spec + "\n");
    try {
      const Problem p = load_problem_text(text, "ss.yaml");
      const ArmModel model(p.plant);
      (void)make_controller("statespace", p, model);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("{A: [[1]], B: [[1, 0]], C: [[1], [0]]}").find("needs D"), std::string::npos);
  EXPECT_NE(error("{D: [[1, 0], [0, 1]], measurements: [encoder1, gyro]}").find("'gyro' is not a reading of the sensors"),
            std::string::npos);
  EXPECT_NE(error("{D: [[1, 0, 0], [0, 1, 0]], measurements: [encoder1, encoder2]}").find("D has 3 columns for 2"),
            std::string::npos);
  EXPECT_NE(error("{A: [[1, 0]], B: [[1]], C: [[1], [1]], D: [[1], [1]]}").find("do not fit"), std::string::npos);
  EXPECT_NE(error("{D: [[1, 0], [0, 1]], measurements: [encoder1, encoder2], notch: {frequency_hz: 700}}")
                .find("not below the Nyquist frequency 500 Hz"),
            std::string::npos);
  EXPECT_EQ(error("{D: [[-5, 0], [0, -0.5]], measurements: [encoder1, encoder2], notch: [{frequency_hz: 3.3}]}"), "");
}

}  // namespace
}  // namespace flexarm
