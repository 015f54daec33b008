#include "flexarm/control/sensors.hpp"

#include <cmath>
#include <complex>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

std::string state_name(const ArmModel& model, int i) {
  const int n = model.nq();
  const std::string d = i >= n ? "d" : "";
  const int k = i % n;
  if (k < 2) return fmt::format("{}theta{}", d, k + 1);
  const int link = k - 2 < model.n_modes(0) ? 0 : 1;
  return fmt::format("{}delta{}_{}", d, link + 1, k - model.delta_index(link, 0) + 1);
}

SensorModel make_sensor_model(const ArmModel& model, const SensorSpec& s) {
  const int n = model.nq();
  SensorModel m;
  std::vector<Vec> rows;
  std::vector<double> noise, resolution;
  auto add = [&](const std::string& name, Vec row, double std, double step, const char* key) {
    if (!(std >= 0 && std::isfinite(std)) || !(step >= 0 && std::isfinite(step)) || (std == 0 && step == 0))
      throw InputError(fmt::format("sensors.{}: the noise level must be positive and finite (or 0 with a resolution "
                                   "> 0), got noise {}, resolution {}",
                                   key, std, step));
    rows.push_back(std::move(row));
    noise.push_back(std);
    resolution.push_back(step);
    m.names.push_back(name);
  };
  for (int i = 0; i < 2; ++i) {
    if (!s.encoders) break;
    Vec r = Vec::Zero(2 * n);
    r(i) = 1.0;
    add(fmt::format("encoder{}", i + 1), r, s.encoder_noise, s.encoder_resolution, "encoders.noise");
  }
  for (int i = 0; i < 2 && s.strain; ++i) {
    if (model.n_modes(i) == 0) continue;  // a rigid link has no strain to measure
    Vec r = Vec::Zero(2 * n);
    for (int j = 0; j < model.n_modes(i); ++j) r(model.delta_index(i, j)) = model.modes(i).ddphi_root(j);
    add(fmt::format("strain{}", i + 1), r, s.strain_noise, s.strain_resolution, "strain.noise");
  }
  for (int i = 0; i < 2 && s.tip; ++i) {
    if (model.n_modes(i) == 0) continue;
    Vec r = Vec::Zero(2 * n);
    for (int j = 0; j < model.n_modes(i); ++j) r(model.delta_index(i, j)) = model.modes(i).phi_tip(j);
    add(fmt::format("tip{}", i + 1), r, s.tip_noise, s.tip_resolution, "tip.noise");
  }
  if (rows.empty()) throw InputError("sensors: no sensor selected (encoders, strain and tip are all off)");
  m.C.resize(static_cast<Eigen::Index>(rows.size()), 2 * n);
  for (size_t k = 0; k < rows.size(); ++k) m.C.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
  m.noise_std = Eigen::Map<const Vec>(noise.data(), static_cast<Eigen::Index>(noise.size()));
  m.resolution = Eigen::Map<const Vec>(resolution.data(), static_cast<Eigen::Index>(resolution.size()));
  return m;
}

Vec SensorModel::effective_std() const {
  if (!quantised()) return noise_std;
  return (noise_std.cwiseAbs2() + resolution.cwiseAbs2() / 12.0).cwiseSqrt();
}

std::vector<std::string> measurement_columns(const SensorModel& s) {
  std::vector<std::string> out;
  for (const auto& name : s.names) {
    const std::string base = name.substr(0, name.size() - 1), joint = name.substr(name.size() - 1);
    out.push_back("meas_" + (base == "encoder" ? std::string("theta") : base) + joint);
  }
  return out;
}

void append_measurements(Table& log, const SensorModel& s, int nq, std::uint64_t seed) {
  const auto names = measurement_columns(s);
  log.columns.insert(log.columns.end(), names.begin(), names.end());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Vec x(2 * nq);
  for (auto& row : log.rows) {
    for (int i = 0; i < 2 * nq; ++i) x(i) = row[static_cast<size_t>(i) + 1];
    const Vec y = measure(s, x, [&] { return normal(rng); });
    row.insert(row.end(), y.data(), y.data() + y.size());
  }
}

std::string unobservable_mode(const ArmModel& model, const Mat& Ad, const SensorModel& sensors, const Vec& x_scale,
                              double T, double tol) {
  using C = std::complex<double>;
  const auto nx = Ad.rows(), p = sensors.C.rows();
  const Mat Sx = x_scale.asDiagonal();
  const Mat A = x_scale.cwiseInverse().asDiagonal() * Ad * Sx;  // scaled states
  const Mat Cs = sensors.effective_std().cwiseInverse().asDiagonal() * sensors.C * Sx;  // outputs in noise units
  Eigen::EigenSolver<Mat> es(A);
  const Eigen::VectorXcd lambda = es.eigenvalues();
  const double norm = std::max(A.norm(), Cs.norm());
  for (Eigen::Index k = 0; k < nx; ++k) {
    Eigen::MatrixXcd M(nx + p, nx);
    M.topRows(nx) = lambda(k) * Eigen::MatrixXcd::Identity(nx, nx) - A.cast<C>();
    M.bottomRows(p) = Cs.cast<C>();
    const double smin = Eigen::JacobiSVD<Eigen::MatrixXcd>(M).singularValues().minCoeff();
    if (smin > tol * norm) continue;
    // Name the mode by its frequency and the state its eigenvector lives in most.
    const Eigen::VectorXcd v = es.eigenvectors().col(k);
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    const C s = std::log(lambda(k)) / T;
    const double hz = std::abs(s.imag()) / (2 * 3.14159265358979323846);
    const std::string what = hz < 1e-6 ? std::string("the rigid-body mode") : fmt::format("the {:.4g} Hz mode", hz);
    return fmt::format("{} (mostly {}) is not observable from the sensors [{}] (PBH smallest singular value {:.3g})",
                       what, state_name(model, static_cast<int>(imax)), fmt::join(sensors.names, ", "), smin / norm);
  }
  return {};
}

}  // namespace flexarm
