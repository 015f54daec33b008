#include "flexarm/identification/modal_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

const char* to_string(IdentifyStatus s) {
  static constexpr const char* kNames[] = {"ok",       "not_converged",      "validation_failed", "no_covariance",
                                           "at_bound", "split_inconsistent", "starts_disagree",   "poor_validation"};
  return kNames[static_cast<int>(s)];
}
namespace {

/// Frequency and damping of mode k with their delta-method sigmas from the covariance of (rho, phi).
ModeEstimate mode_estimate(const ModalLayout& L, const Vec& th, const Mat& cov, int k, double dt) {
  const int o = k * L.per_mode();
  const double sr = modal_logistic(th(o)), sp = modal_logistic(th(o + 1));
  const double r = modal_radius(th(o)), a = modal_angle(th(o + 1)), l = std::log(r);
  const double h = std::pow(l * l + a * a, 1.5);
  // f = a / (2 pi dt); zeta = -l / sqrt(l^2 + a^2); dl/drho = 1 - sr, da/dphi = pi sp (1 - sp).
  const double scale = dt > 0 ? 1.0 / dt : 1.0;
  const double df_dphi = 0.5 * sp * (1 - sp) * scale;
  const double dz_dl = -a * a / h, dz_da = l * a / h;
  const double dz_drho = dz_dl * (1 - sr), dz_dphi = dz_da * M_PI * sp * (1 - sp);
  ModeEstimate m;
  m.frequency = modal_frequency(th, L, k) * scale;
  m.damping = modal_damping(th, L, k);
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

namespace {

struct Piece {
  Eigen::Index begin, end;  // rows [begin, end) of the record
};

Mat stack(const std::vector<Mat>& parts, Eigen::Index cols) {
  Eigen::Index rows = 0;
  for (const auto& p : parts) rows += p.rows();
  Mat M(rows, cols);
  Eigen::Index r = 0;
  for (const auto& p : parts) {
    M.middleRows(r, p.rows()) = p;
    r += p.rows();
  }
  return M;
}

/// The kept pieces of the record (the job's segments, or all of it), split in order: the first `split`
/// of the kept samples estimate, the rest validate.
struct PieceSplit {
  std::vector<Piece> est, val;
  Eigen::Index ne{0}, total{0};
};
PieceSplit split_pieces(const ModalJob& job, Eigen::Index N) {
  std::vector<Piece> pieces;
  if (job.segments.empty()) pieces.push_back({0, N});
  for (const auto& [b, e] : job.segments) {
    if (!(b >= 0 && e <= N && b < e))
      throw InputError(fmt::format("identify: segment {}-{} is empty or not within the record's rows 1-{}", b + 1, e, N));
    if (!pieces.empty() && b < pieces.back().end)
      throw InputError(fmt::format("identify: segment {}-{} overlaps or precedes the one before", b + 1, e));
    pieces.push_back({b, e});
  }
  PieceSplit sp;
  for (const auto& pc : pieces) sp.total += pc.end - pc.begin;
  sp.ne = static_cast<Eigen::Index>(std::floor(job.split * static_cast<double>(sp.total)));
  Eigen::Index seen = 0;
  for (const auto& pc : pieces) {
    const Eigen::Index len = pc.end - pc.begin, cut = std::clamp<Eigen::Index>(sp.ne - seen, 0, len);
    if (cut > 0) sp.est.push_back({pc.begin, pc.begin + cut});
    if (cut < len) sp.val.push_back({pc.begin + cut, pc.end});
    seen += len;
  }
  if (sp.est.empty() || sp.val.empty()) throw InputError("identify: the split leaves no estimation or no validation samples");
  return sp;
}

std::string piece_ranges(const std::vector<Piece>& v) {
  std::string out;
  for (const auto& pc : v) out += fmt::format("{}{}-{}", out.empty() ? "" : ", ", pc.begin + 1, pc.end);
  return out;
}

/// Split-record consistency: each estimation piece alone, or the two halves of a single one, refitted
/// from the estimate with its own least-squares initial state.
void split_record_check(const ModalJob& job, const std::vector<Experiment>& ex, Eigen::Index ne, ModalReport& rep) {
  const ModalLayout& L = rep.layout;
  const int n = 2 * job.modes;
  std::vector<Experiment> checks;
  if (ex.size() >= 2) {
    checks = ex;
  } else {
    const auto h = ne / 2;
    checks.push_back({ex[0].u.topRows(h), ex[0].y.topRows(h)});
    checks.push_back({ex[0].u.bottomRows(ne - h), ex[0].y.bottomRows(ne - h)});
  }
  for (const auto& c : checks) {
    if (L.size() >= c.y.size()) {
      rep.notes.push_back("a piece is too short for the split-record check");
      rep.halves.clear();
      return;
    }
    Vec th = rep.fit.theta;
    th.segment(L.x0_offset(), n) = fit_initial_state(rep.model, c.u, c.y);
    ModalFitOptions o;
    o.covariance = false;
    rep.halves.push_back(sorted_modes(L, fit_modal_output_error(L, c.u, c.y, th, o).theta, Mat(), job.sample_time));
  }
}

/// Why the result is not ok: not converged, no finite held-out FIT, a mode without uncertainty, or a
/// validation worse than the outputs' mean or than the subspace model the output-error fit started from.
void modal_reasons(const ModalJob& job, ModalReport& rep) {
  if (!rep.fit.converged) rep.reasons.push_back({IdentifyStatus::kNotConverged, rep.fit.message});
  if (!rep.fit_validation.allFinite()) rep.reasons.push_back({IdentifyStatus::kValidationFailed, "the held-out FIT is not finite"});
  for (const auto& mode : rep.modes)
    if (!std::isfinite(mode.frequency_sigma) || !std::isfinite(mode.damping_sigma)) {
      rep.reasons.push_back({IdentifyStatus::kNoCovariance,
                             rep.fit.covariance_note.empty() ? "a mode's frequency or damping has no uncertainty" : rep.fit.covariance_note});
      break;
    }
  if (!(rep.fit_validation.allFinite() && rep.fit_validation.size() > 0)) return;
  for (Eigen::Index i = 0; i < rep.fit_validation.size(); ++i)
    if (rep.fit_validation(i) < 0.0)
      rep.reasons.push_back({IdentifyStatus::kPoorValidation,
                             fmt::format("output {} ({}): held-out FIT {:.3g} % is negative (worse than its mean)", i + 1,
                                         i < static_cast<Eigen::Index>(job.outputs.size()) ? job.outputs[static_cast<size_t>(i)] : "?",
                                         rep.fit_validation(i))});
  if (rep.subspace_fit_validation.size() == rep.fit_validation.size() && rep.subspace_fit_validation.allFinite() &&
      rep.fit_validation.mean() < rep.subspace_fit_validation.mean() - 1e-9)
    rep.reasons.push_back({IdentifyStatus::kPoorValidation,
                           fmt::format("the fit's mean held-out FIT {:.4g} % is below its own subspace start's {:.4g} %",
                                       rep.fit_validation.mean(), rep.subspace_fit_validation.mean())});
}

}  // namespace

ModalReport run_modal_identification(const ModalJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto N = job.u.rows(), m = job.u.cols(), p = job.y.cols();
  if (job.y.rows() != N) throw InputError(fmt::format("identify: {} input rows but {} output rows", N, job.y.rows()));
  if (m < 1 || p < 1) throw InputError("identify: needs at least one input and one output column");
  if (job.modes < 1) throw InputError(fmt::format("identify: option modes must be >= 1, got {}", job.modes));
  if (!(job.split > 0 && job.split < 1)) throw InputError(fmt::format("identify: option split must be in (0, 1), got {}", job.split));
  ModalReport rep;
  rep.layout = ModalLayout{job.modes, static_cast<int>(m), static_cast<int>(p)};
  const ModalLayout& L = rep.layout;
  const int n = 2 * job.modes;
  const PieceSplit sp = split_pieces(job, N);
  const Eigen::Index ne = sp.ne;
  rep.n_estimation = static_cast<int>(ne);
  rep.n_validation = static_cast<int>(sp.total - ne);
  rep.estimation_pieces = static_cast<int>(sp.est.size());
  rep.validation_pieces = static_cast<int>(sp.val.size());
  Mat u = job.u, y = job.y;
  rep.u_mean = Vec::Zero(m);
  rep.y_mean = Vec::Zero(p);
  if (job.detrend) {
    for (const auto& pc : sp.est) {
      rep.u_mean += u.middleRows(pc.begin, pc.end - pc.begin).colwise().sum().transpose();
      rep.y_mean += y.middleRows(pc.begin, pc.end - pc.begin).colwise().sum().transpose();
    }
    rep.u_mean /= static_cast<double>(ne);
    rep.y_mean /= static_cast<double>(ne);
    u.rowwise() -= rep.u_mean.transpose();
    y.rowwise() -= rep.y_mean.transpose();
  }
  auto experiment = [&](const Piece& pc) {
    return Experiment{u.middleRows(pc.begin, pc.end - pc.begin), y.middleRows(pc.begin, pc.end - pc.begin)};
  };
  std::vector<Experiment> ex;
  for (const auto& pc : sp.est) ex.push_back(experiment(pc));
  if (L.size() >= ne * p)
    throw InputError(fmt::format("identify: {} estimation samples cannot determine {} parameters ({} modes)", ne,
                                 L.size(), job.modes));
  // PO-MOESP on the longest estimation piece; block rows enough for the order, as many as it allows.
  size_t longest = 0;
  for (size_t i = 0; i < ex.size(); ++i)
    if (ex[i].u.rows() > ex[longest].u.rows()) longest = i;
  const Experiment& sx = ex[longest];
  const auto ns = sx.u.rows();
  int s = job.block_rows > 0 ? job.block_rows : std::max(20, n + 2);
  const int min_s = n / static_cast<int>(p) + 1;
  while (s > min_s && static_cast<int>(ns) - 2 * s + 1 < 2 * s * static_cast<int>(m + p)) --s;
  rep.block_rows = s;
  const SubspaceResult sub = po_moesp(sx.u, sx.y, n, s);
  rep.singular_values = sub.singular_values;
  Vec th0 = state_space_to_modal(L, sub.model, rep.notes);
  const StateSpaceModel m0 = modal_to_state_space(L, th0);
  std::vector<Vec> x0s;
  for (const auto& e : ex) x0s.push_back(fit_initial_state(m0, e.u, e.y));
  th0.segment(L.x0_offset(), n) = x0s.front();
  rep.fit = fit_modal_output_error(L, ex, th0, std::vector<Vec>(x0s.begin() + 1, x0s.end()));
  rep.model = modal_to_state_space(L, rep.fit.theta);
  rep.modes = sorted_modes(L, rep.fit.theta, rep.fit.covariance, job.sample_time);
  if (!rep.fit.covariance_note.empty()) rep.notes.push_back(rep.fit.covariance_note);
  split_record_check(job, ex, ne, rep);
  // Estimation fit, and validation: each validation piece a free run from its least-squares x0.
  std::vector<Mat> ye_parts, yhe_parts, yv_parts, yhv_parts, ysv_parts;
  for (size_t i = 0; i < ex.size(); ++i) {
    StateSpaceModel me = rep.model;
    if (i > 0) me.x0 = rep.fit.extra_x0[i - 1];
    ye_parts.push_back(ex[i].y);
    yhe_parts.push_back(simulate(me, ex[i].u));
  }
  for (const auto& pc : sp.val) {
    const Experiment e = experiment(pc);
    StateSpaceModel mv = rep.model, sv = sub.model;
    mv.x0 = fit_initial_state(mv, e.u, e.y);
    sv.x0 = fit_initial_state(sv, e.u, e.y);
    yv_parts.push_back(e.y);
    yhv_parts.push_back(simulate(mv, e.u));
    ysv_parts.push_back(simulate(sv, e.u));
    for (Eigen::Index r = pc.begin; r < pc.end; ++r) rep.validation_rows.push_back(r);
  }
  rep.fit_estimation = fit_percent(stack(ye_parts, p), stack(yhe_parts, p));
  rep.y_validation = stack(yv_parts, p);
  rep.yhat_validation = stack(yhv_parts, p);
  rep.fit_validation = fit_percent(rep.y_validation, rep.yhat_validation);
  rep.vaf_validation = vaf_percent(rep.y_validation, rep.yhat_validation);
  rep.subspace_fit_validation = fit_percent(rep.y_validation, stack(ysv_parts, p));
  rep.protocol = fmt::format(
      "estimation samples {} ({} of {} kept; x0 of each piece estimated with the parameters), validation samples {} "
      "by free-run simulation with each piece's initial state fitted by least squares{}; PO-MOESP with {} block rows "
      "on samples {} initialises the output-error fit",
      piece_ranges(sp.est), job.split, sp.total, piece_ranges(sp.val), job.detrend ? "; estimation means removed from u and y" : "", s,
      piece_ranges({sp.est[longest]}));
  modal_reasons(job, rep);
  rep.status = rep.reasons.empty() ? IdentifyStatus::kOk : rep.reasons.front().status;
  rep.message = rep.reasons.empty() ? std::string() : rep.reasons.front().message;
  rep.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace flexarm
