// The payload learner's estimator (control/payload_estimator.hpp) on the sampled linear arm driven by
// exactly the noise its Kalman filter assumes: there it is the maximum-likelihood estimate, so over
// independent records its scatter must equal the Cramér–Rao bound it reports (efficiency, and a check
// of the bound itself), without bias. And the payload learner on the nonlinear arm through the sensors,
// on a schedule other than the shipped one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/modal_rl.hpp"
#include "flexarm/control/payload_estimator.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {
namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

/// One closed-loop record of the sampled model at payload m_true (nominal LQR, the running filter at
/// the nominal model, a 0.3 Hz probe on joint 2), noise drawn from the filter's own model:
/// x+ = Ad x + Bd u + Bd_nom n_tau + diag(f x_scale) n_x,  y = C x + v.
PayloadEstimate estimate_from_record(const Problem& p, const ArmModel& model, double m_true, std::uint64_t seed,
                                     long samples, long window = 0) {
  const LqrWeights w = lqr_weights(p, model);
  const Vec q_lin = linearization_point(p, model);
  const double T = p.simulation.control_period;
  const ArmLqr nominal = design_arm_lqr(model, model.nominal_inertia(), q_lin, w, T, false);
  EXPECT_TRUE(nominal.ok());
  const Vec2 limits(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1));
  StateEstimator filter(model, p.sensors, nominal.sampled.Ad, nominal.sampled.Bd, nominal.x_lin, w.x_scale, limits, T,
                        seed);
  PayloadEstimatorOptions o;
  o.window = window > 0 ? window : samples;
  PayloadEstimator est(model, nominal, filter, o);
  PayloadParams pl = est.payload(m_true);
  const ArmLqr truth = sample_arm(model, model.inertia_terms(pl), q_lin, w, T, false);
  std::mt19937_64 rng(seed * 7919 + 1);
  std::normal_distribution<double> n01;
  const int nx = static_cast<int>(nominal.x_lin.size());
  Vec x = Vec::Zero(nx);
  const double amp = std::sqrt(2.0) * 0.05 * limits(1);
  for (long k = 0; k < samples; ++k) {
    const Vec& xhat = filter.update(nominal.x_lin + x);
    Vec2 u = -nominal.K * (xhat - nominal.x_lin);
    u(1) += amp * std::sin(2.0 * M_PI * 0.3 * static_cast<double>(k) * T + 1.0);
    est.add(filter.measurement(), filter.prior(), u);
    filter.predict(u);
    Vec noise(nx);
    for (int i = 0; i < nx; ++i) noise(i) = p.sensors.state_noise_fraction * w.x_scale(i) * n01(rng);
    const Vec2 tau_noise(p.sensors.torque_noise[0] * n01(rng), p.sensors.torque_noise[1] * n01(rng));
    x = truth.sampled.Ad * x + truth.sampled.Bd * u + nominal.sampled.Bd * tau_noise + noise;
  }
  return est.estimate(model.nominal_inertia().payload.mass);
}

TEST(PayloadEstimator, ScatterOverIndependentRecordsIsItsCramerRaoBound) {
  const Problem p = load_problem(kSource + "/problems/paper_sensors.yaml");
  const ArmModel model(p.plant);
  const double m_true = 0.257;  // 0.1 kg above the nominal payload the search starts from
  const int runs = 100;
  double sum = 0, sum2 = 0, var_bound = 0, var_data = 0;
  for (int r = 0; r < runs; ++r) {
    const PayloadEstimate e = estimate_from_record(p, model, m_true, 100 + r, 2000);
    ASSERT_TRUE(e.ok()) << to_string(e.status) << ": " << e.message;
    EXPECT_NEAR(e.chi2, 1.0, 0.1) << "the innovations' mean e^T S^-1 e / p, run " << r;
    sum += e.mass - m_true;
    sum2 += (e.mass - m_true) * (e.mass - m_true);
    var_bound += e.sigma * e.sigma / runs;
    var_data += e.sigma_data * e.sigma_data / runs;
  }
  const double mean = sum / runs, var = (sum2 - runs * mean * mean) / (runs - 1);
  RecordProperty("variance_over_bound", std::to_string(var / var_bound));
  RecordProperty("bound_kg", std::to_string(std::sqrt(var_bound)));
  RecordProperty("sandwich_over_bound", std::to_string(var_data / var_bound));
  // With the noise model right, the data's own standard error (Newey-West sandwich) estimates the bound
  // too, low by the lag window's share of the record: at the estimate the scores sum to zero, so their
  // summed autocovariances shrink with the lags (measured 0.75 in variance with 300 lags of 1900 samples).
  EXPECT_GT(var_data / var_bound, 0.6);
  EXPECT_LT(var_data / var_bound, 1.1);
  // The sample variance of 100 Gaussian draws has a relative standard deviation sqrt(2/99) = 0.14:
  // [0.6, 1.45] holds the ratio within ~3 of them when the estimator is efficient and its bound right
  // (measured: 0.90 over 200 records). A bound off by a factor 1.3 in sigma would leave it.
  EXPECT_GT(var / var_bound, 0.6) << "sd " << std::sqrt(var) << " kg, bound " << std::sqrt(var_bound) << " kg";
  EXPECT_LT(var / var_bound, 1.45) << "sd " << std::sqrt(var) << " kg, bound " << std::sqrt(var_bound) << " kg";
  EXPECT_LT(std::abs(mean), 3.0 * std::sqrt(var_bound / runs)) << "bias " << mean << " kg";
}

TEST(PayloadEstimator, AnEmptyOrUninformativeWindowIsAStatusNotAnEstimate) {
  const Problem p = load_problem(kSource + "/problems/paper_sensors.yaml");
  const ArmModel model(p.plant);
  // A record too short for its burn-in.
  EXPECT_EQ(estimate_from_record(p, model, 0.2, 1, 100, 2000).status, PayloadEstimateStatus::kTooFewSamples);
  // A true payload beyond the range searched: at the bound, named.
  const LqrWeights w = lqr_weights(p, model);
  const Vec q_lin = linearization_point(p, model);
  const ArmLqr nominal = design_arm_lqr(model, model.nominal_inertia(), q_lin, w, p.simulation.control_period, false);
  const Vec2 limits(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1));
  StateEstimator filter(model, p.sensors, nominal.sampled.Ad, nominal.sampled.Bd, nominal.x_lin, w.x_scale, limits,
                        p.simulation.control_period, 3);
  PayloadEstimatorOptions o;
  o.window = 1000;
  o.mass_max = 0.2;
  PayloadEstimator est(model, nominal, filter, o);
  const ArmLqr heavy = sample_arm(model, model.inertia_terms(est.payload(0.6)), q_lin, w, p.simulation.control_period,
                                  false);
  Vec x = Vec::Zero(nominal.x_lin.size());
  for (long k = 0; k < 1000; ++k) {
    const Vec& xhat = filter.update(nominal.x_lin + x);
    Vec2 u = -nominal.K * (xhat - nominal.x_lin);
    u(1) += 0.05 * std::sin(2.0 * M_PI * 0.3 * static_cast<double>(k) * p.simulation.control_period);
    est.add(filter.measurement(), filter.prior(), u);
    filter.predict(u);
    x = heavy.sampled.Ad * x + heavy.sampled.Bd * u;
  }
  const PayloadEstimate e = est.estimate(0.157);
  EXPECT_EQ(e.status, PayloadEstimateStatus::kAtBound) << e.message;
  EXPECT_NE(e.message.find("bound"), std::string::npos) << e.message;
  // A measurement that is not a number: a status with NaN values, never an estimate.
  Vec y = filter.measurement();
  y(0) = NAN;
  est.add(y, filter.prior(), Vec2::Zero());
  const PayloadEstimate bad = est.estimate(0.157);
  EXPECT_EQ(bad.status, PayloadEstimateStatus::kModelFailed) << bad.message;
  EXPECT_NE(bad.message.find("non-finite"), std::string::npos) << bad.message;
  EXPECT_TRUE(std::isnan(bad.mass));
}

}  // namespace
}  // namespace flexarm

namespace flexarm {
namespace {

/// problems/paper_sensors.yaml with another payload schedule: a 0.3 kg pick-up at 12 s, released at 31 s.
Problem other_schedule() {
  Problem p = load_problem(kSource + "/problems/paper_sensors.yaml");
  p.payload_schedule = {PayloadStep{12.0, PayloadParams{0.457, 0.0}}, PayloadStep{31.0, PayloadParams{0.157, 0.0}}};
  p.simulation.t_end = 40.0;
  return p;
}

double at(const std::vector<double>& t, const std::vector<double>& v, double when) {
  size_t k = 0;
  while (k + 1 < t.size() && t[k + 1] <= when) ++k;
  return v[k];
}

TEST(PayloadLearner, FollowsAnotherScheduleThroughTheSensorsWithinTheTipBudget) {
  const Problem p = other_schedule();
  ASSERT_EQ(p.controllers.rl_modal.learner, "payload");
  const ArmModel model(p.plant);
  auto learner = make_controller("rl_modal", p, model);
  auto fixed = make_controller("lqr", p, model);
  const SimulationResult r = simulate(model, simulation_setup(p, model), *learner);
  const SimulationResult f = simulate(model, simulation_setup(p, model), *fixed);
  ASSERT_TRUE(r.ok() && f.ok()) << r.message << f.message;
  const auto t = r.log.values("t"), err = r.log.values("rl_k_err");
  for (double step : {12.0, 31.0}) {
    // The gain in force right after the step is the old payload's; 3 s later it is at least 3x closer
    // to the new payload's K* (a learner that does not adapt stays where it was: 16-21 % here).
    const double before = at(t, err, step + 0.01), after = at(t, err, step + 3.0);
    EXPECT_GT(before, 0.1) << "the step at " << step << " s must move K*";
    EXPECT_LT(after, before / 3.0) << "3 s after the step at " << step << " s";
  }
  for (double end : {11.99, 30.99, 39.99}) EXPECT_LT(at(t, err, end), 0.02) << "at the end of the segment, t = " << end;
  // Never a gain that destabilises the physics' LQG loop; the tip RMS within 1.5x the fixed LQR's.
  const Table& u = dynamic_cast<const ModalRL&>(*learner).updates();
  const int acc = u.column("accepted"), rho = u.column("rho_physics");
  int accepted = 0;
  for (const auto& row : u.rows)
    if (row[static_cast<size_t>(acc)] > 0.5) {
      ++accepted;
      EXPECT_LT(row[static_cast<size_t>(rho)], 1.0) << "accepted a destabilising gain at t = " << row[0];
    }
  EXPECT_GE(accepted, 3);
  for (const char* tip : {"tip_defl1", "tip_defl2"}) {
    auto rms = [&](const SimulationResult& s) {
      double sum = 0;
      const auto v = s.log.values(tip);
      for (double x : v) sum += x * x;
      return std::sqrt(sum / static_cast<double>(v.size()));
    };
    EXPECT_LT(rms(r), 1.5 * rms(f)) << tip;
  }
  // The probing's cost, from the probe's response alone, is a part of the run's tip RMS.
  const ProbingCost c = dynamic_cast<const ModalRL&>(*learner).probing_cost();
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(c.tip_rms(i), 0.0);
    EXPECT_LT(c.tip_rms(i), c.tip_total_rms(i));
  }
}

}  // namespace
}  // namespace flexarm
