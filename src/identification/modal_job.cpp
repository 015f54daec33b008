#include "flexarm/identification/modal_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

double logistic(double x) { return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x)); }

/// Frequency and damping of mode k with their delta-method sigmas from the covariance of (rho, phi).
ModeEstimate mode_estimate(const ModalLayout& L, const Vec& th, const Mat& cov, int k, double dt) {
  const int o = k * L.per_mode();
  const double sr = logistic(th(o)), sp = logistic(th(o + 1));
  const double r = kModalRadiusMax * sr, a = M_PI * sp, l = std::log(r);
  const double h = std::pow(l * l + a * a, 1.5);
  // f = a / (2 pi dt); zeta = -l / sqrt(l^2 + a^2); dl/drho = 1 - sr, da/dphi = pi sp (1 - sp).
  const double scale = dt > 0 ? 1.0 / dt : 1.0;
  const double df_dphi = 0.5 * sp * (1 - sp) * scale;
  const double dz_dl = -a * a / h, dz_da = l * a / h;
  const double dz_drho = dz_dl * (1 - sr), dz_dphi = dz_da * M_PI * sp * (1 - sp);
  ModeEstimate m;
  m.frequency = a / (2 * M_PI) * scale;
  m.damping = -l / std::sqrt(l * l + a * a);
  if (cov.size()) {
    const Mat2 C = cov.block(o, o, 2, 2);
    const Vec2 gz(dz_drho, dz_dphi);
    m.frequency_sigma = std::sqrt(std::max(0.0, df_dphi * df_dphi * C(1, 1)));
    m.damping_sigma = std::sqrt(std::max(0.0, gz.dot(C * gz)));
  } else {
    m.frequency_sigma = m.damping_sigma = NAN;
  }
  return m;
}

std::vector<ModeEstimate> sorted_modes(const ModalLayout& L, const Vec& th, const Mat& cov, double dt) {
  std::vector<ModeEstimate> v;
  for (int k = 0; k < L.modes; ++k) v.push_back(mode_estimate(L, th, cov, k, dt));
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.frequency < b.frequency; });
  return v;
}

}  // namespace

ModalReport run_modal_identification(const ModalJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto N = job.u.rows(), m = job.u.cols(), p = job.y.cols();
  if (job.y.rows() != N) throw InputError(fmt::format("identify: {} input rows but {} output rows", N, job.y.rows()));
  if (m < 1 || p < 1) throw InputError("identify: needs at least one input and one output column");
  if (job.modes < 1) throw InputError(fmt::format("identify: --modal must be >= 1, got {}", job.modes));
  if (!(job.split > 0 && job.split < 1)) throw InputError(fmt::format("identify: --split must be in (0, 1), got {}", job.split));
  ModalReport rep;
  rep.layout = ModalLayout{job.modes, static_cast<int>(m), static_cast<int>(p)};
  const ModalLayout& L = rep.layout;
  const auto ne = static_cast<Eigen::Index>(std::floor(job.split * static_cast<double>(N)));
  rep.n_estimation = static_cast<int>(ne);
  rep.n_validation = static_cast<int>(N - ne);
  Mat u = job.u, y = job.y;
  rep.u_mean = Vec::Zero(m);
  rep.y_mean = Vec::Zero(p);
  if (job.detrend) {
    rep.u_mean = u.topRows(ne).colwise().mean().transpose();
    rep.y_mean = y.topRows(ne).colwise().mean().transpose();
    u.rowwise() -= rep.u_mean.transpose();
    y.rowwise() -= rep.y_mean.transpose();
  }
  const Mat ue = u.topRows(ne), ye = y.topRows(ne), uv = u.bottomRows(N - ne), yv = y.bottomRows(N - ne);
  const int n = 2 * job.modes;
  if (L.size() >= ne * p)
    throw InputError(fmt::format("identify: {} estimation samples cannot determine {} parameters ({} modes)", ne,
                                 L.size(), job.modes));
  // Block rows: enough for the order, as many as the estimation part allows up to the default.
  int s = job.block_rows > 0 ? job.block_rows : std::max(20, n + 2);
  const int min_s = n / static_cast<int>(p) + 1;
  while (s > min_s && static_cast<int>(ne) - 2 * s + 1 < 2 * s * static_cast<int>(m + p)) --s;
  rep.block_rows = s;
  const SubspaceResult sub = po_moesp(ue, ye, n, s);
  rep.singular_values = sub.singular_values;
  const Vec th0 = state_space_to_modal(L, sub.model, rep.notes);
  rep.fit = fit_modal_output_error(L, ue, ye, th0);
  rep.model = modal_to_state_space(L, rep.fit.theta);
  rep.modes = sorted_modes(L, rep.fit.theta, rep.fit.covariance, job.sample_time);
  if (!rep.fit.covariance_note.empty()) rep.notes.push_back(rep.fit.covariance_note);
  // Split-record consistency: each half of the estimation part, from the full fit.
  const auto h = ne / 2;
  if (L.size() < h * p) {
    for (int half = 0; half < 2; ++half) {
      const Mat uh = half ? Mat(ue.bottomRows(ne - h)) : Mat(ue.topRows(h));
      const Mat yh = half ? Mat(ye.bottomRows(ne - h)) : Mat(ye.topRows(h));
      Vec th = rep.fit.theta;
      StateSpaceModel mh = rep.model;
      th.segment(L.x0_offset(), n) = fit_initial_state(mh, uh, yh);
      ModalFitOptions o;
      o.covariance = false;
      const ModalFit fh = fit_modal_output_error(L, uh, yh, th, o);
      rep.halves.push_back(sorted_modes(L, fh.theta, Mat(), job.sample_time));
    }
  } else {
    rep.notes.push_back("estimation part too short for the split-record check");
  }
  // Validation: free run from the least-squares initial state.
  rep.fit_estimation = fit_percent(ye, simulate(rep.model, ue));
  StateSpaceModel val = rep.model;
  rep.validation_x0 = val.x0 = fit_initial_state(val, uv, yv);
  rep.y_validation = yv;
  rep.yhat_validation = simulate(val, uv);
  rep.fit_validation = fit_percent(yv, rep.yhat_validation);
  rep.vaf_validation = vaf_percent(yv, rep.yhat_validation);
  StateSpaceModel sv = sub.model;
  sv.x0 = fit_initial_state(sv, uv, yv);
  rep.subspace_fit_validation = fit_percent(yv, simulate(sv, uv));
  rep.protocol = fmt::format(
      "estimation samples 1-{} ({} of {}; x0 estimated with the parameters), validation samples {}-{} by free-run "
      "simulation with the validation initial state fitted by least squares{}; PO-MOESP with {} block rows "
      "initialises the output-error fit",
      ne, job.split, N, ne + 1, N, job.detrend ? "; estimation-part means removed from u and y" : "", s);
  rep.ok = rep.fit.converged && rep.fit_validation.allFinite();
  rep.status = rep.ok ? "ok" : "not_converged: " + rep.fit.message;
  rep.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace flexarm
