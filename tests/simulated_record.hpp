#pragma once
// A simulated record for the grey-box identification's tests and benchmark: the arm of `truth` open
// loop under seeded random torque steps, logged as flexarm simulate logs it, with measurement noise.
#include <cmath>
#include <random>
#include <stdexcept>

#include "flexarm/identification/greybox_fit.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm::testing {

/// The arm of `truth` open loop under `profile` for t_end seconds, logged every dt as flexarm simulate
/// logs it (CVODE at rtol 1e-10: an integrator independent of the fit's RK4), with Gaussian noise of
/// `noise` times each output's standard deviation (seeded).
inline GreyBoxData simulated_record(const Problem& truth, TorqueProfile profile, double t_end, double dt,
                                    double noise, std::mt19937_64& rng);

/// The torque profile of a CSV file (t, tau1, tau2).
inline TorqueProfile torque_file(const std::string& path) {
  TorqueRows rows = read_torque_profile(path);
  return TorqueProfile(std::move(rows.times), std::move(rows.torques));
}

/// `steps` torque steps of `period` seconds, uniform in ±0.5 N m (joint 1) and ±0.05 N m (joint 2).
inline TorqueProfile random_torque_steps(std::mt19937_64& rng, int steps, double period) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> times;
  std::vector<Vec2> torques;
  for (int k = 0; k < steps; ++k) {
    times.push_back(period * k);
    torques.emplace_back(0.5 * U(rng), 0.05 * U(rng));
  }
  return TorqueProfile(times, torques);
}

/// A 4 s open-loop record of the arm under random torque steps every 20 ms, logged at 5 ms, with
/// Gaussian noise of `noise` times each output's standard deviation.
inline GreyBoxData simulated_record(const Problem& truth, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  TorqueProfile profile = random_torque_steps(rng, 200, 0.02);
  return simulated_record(truth, std::move(profile), 4.0, 0.005, noise, rng);
}

inline GreyBoxData simulated_record(const Problem& truth, TorqueProfile profile, double t_end, double dt,
                                    double noise, std::mt19937_64& rng) {
  const ArmModel model(truth.plant);
  SimulationSetup setup;
  setup.options = truth.simulation;
  setup.options.t_end = t_end;
  setup.options.output_period = dt;
  setup.options.rtol = 1e-10;
  setup.options.atol = 1e-12;
  setup.options.saturate = false;
  setup.payload = truth.schedule();
  const SimulationResult run = simulate(model, setup, profile);
  if (!run.ok()) throw std::runtime_error("simulated_record: " + run.message);
  GreyBoxData d;
  d.dt = dt;
  d.outputs = {"theta1", "theta2", "tip_defl1", "tip_defl2"};
  const auto N = static_cast<Eigen::Index>(run.log.rows.size()) - 1;  // the last row has no interval after it
  d.u.resize(N, 2);
  d.y.resize(N, 4);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto& row = run.log.rows[static_cast<size_t>(k)];
    d.u(k, 0) = row[static_cast<size_t>(run.log.column("tau1"))];
    d.u(k, 1) = row[static_cast<size_t>(run.log.column("tau2"))];
    for (int o = 0; o < 4; ++o) d.y(k, o) = row[static_cast<size_t>(run.log.column(d.outputs[static_cast<size_t>(o)]))];
  }
  std::normal_distribution<double> G(0.0, 1.0);
  for (Eigen::Index o = 0; o < 4; ++o) {
    const double sd = std::sqrt((d.y.col(o).array() - d.y.col(o).mean()).square().mean());
    for (Eigen::Index k = 0; k < N; ++k) d.y(k, o) += noise * sd * G(rng);
  }
  return d;
}

}  // namespace flexarm::testing
