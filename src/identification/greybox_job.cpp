#include "flexarm/identification/greybox_job.hpp"

#include <chrono>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/identification/subspace.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {
namespace {

GreyBoxData slice(const GreyBoxJob& job, Eigen::Index a, Eigen::Index b) {
  GreyBoxData d;
  d.dt = job.dt;
  d.outputs = job.outputs;
  d.u = job.u.middleRows(a, b - a);
  d.y = job.y.middleRows(a, b - a);
  return d;
}

/// Start s >= 1: each parameter drawn log-uniformly in [nominal / 3, 3 nominal] within its bounds, or
/// uniformly in [0, 3 scale] when the nominal value is 0.
Vec random_start(const GreyBoxModel& m, std::uint64_t seed, int s) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), static_cast<std::uint32_t>(s)};
  std::mt19937_64 gen(seq);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Vec v(m.np());
  for (int i = 0; i < m.np(); ++i) {
    const auto& g = m.parameters()[static_cast<size_t>(i)];
    double x = g.nominal > 0 ? g.nominal * std::pow(9.0, U(gen) - 0.5) : 3 * g.scale * U(gen);
    v(i) = std::clamp(x, g.lower, g.upper);
  }
  return v;
}

}  // namespace

GreyBoxReport run_greybox_identification(const GreyBoxJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(job.dt > 0)) throw InputError("grey-box identification needs the sample time in seconds (a time column t, or the option dt)");
  if (!(job.split > 0 && job.split < 1)) throw InputError(fmt::format("option split must be in (0, 1), got {}", job.split));
  if (job.u.cols() != 2) throw InputError(fmt::format("option inputs: the grey-box model has the two joint torques as inputs, got {} column(s)", job.u.cols()));
  if (job.starts < 1) throw InputError(fmt::format("option starts must be >= 1, got {}", job.starts));
  const GreyBoxModel model(job.problem, job.keys);
  (void)model.output_matrix(job.outputs);  // unknown outputs are refused here
  const auto N = job.y.rows();
  const auto ne = static_cast<Eigen::Index>(std::floor(job.split * static_cast<double>(N)));
  if (ne < 2 * job.segment_samples || N - ne < job.segment_samples)
    throw InputError(fmt::format("the record has {} samples: with split {} the estimation part ({}) needs at least two "
                                 "segments of {} and the validation part ({}) one",
                                 N, job.split, ne, job.segment_samples, N - ne));
  GreyBoxReport rep;
  rep.n_estimation = static_cast<int>(ne);
  rep.n_validation = static_cast<int>(N - ne);
  const GreyBoxData est = slice(job, 0, ne), val = slice(job, ne, N);
  GreyBoxFitOptions opt;
  opt.segment_samples = job.segment_samples;
  opt.threads = job.threads;

  // Multi-start: start 0 at the problem's values.
  // The best start: the lowest cost among the converged ones (any if none converged).
  auto rank = [](const GreyBoxFit& f) { return std::make_pair(!f.converged, f.cost); };
  for (int s = 0; s < job.starts; ++s) {
    const Vec start = s == 0 ? model.nominal_values() : random_start(model, job.seed, s);
    GreyBoxFit f = fit_greybox(model, est, start, opt);
    rep.starts.push_back({start, f.values, f.cost, f.converged, f.iterations});
    if (s == 0 || rank(f) < rank(rep.fit)) rep.fit = std::move(f);
  }
  rep.protocol = fmt::format(
      "estimation on samples 1-{} ({} s), validation on {}-{}; multiple shooting over segments of {} samples with "
      "their initial states estimated; RK4 with {} substeps per {} s sample (torques held); outputs scaled by their "
      "standard deviation; {} start(s) (0: the problem's values); validation: free run from an initial state fitted "
      "by least squares on the validation part",
      ne, static_cast<double>(ne) * job.dt, ne + 1, N, job.segment_samples, rep.fit.substeps, job.dt, job.starts);

  // Split-record check: each half of the estimation part alone, from the best estimate.
  const Eigen::Index h = ne / 2;
  if (h >= 2 * job.segment_samples) {
    for (int k = 0; k < 2; ++k) {
      rep.halves.push_back(fit_greybox(model, slice(job, k * h, k == 0 ? h : ne), rep.fit.values, opt));
    }
  } else {
    rep.notes.push_back("estimation part too short for the split-record check (each half needs two segments)");
  }

  // Validation: free run over the held-out part.
  rep.x0_validation = fit_greybox_initial_state(model, rep.fit.values, val, rep.fit.substeps);
  const Mat C = model.output_matrix(job.outputs);
  const auto sim = simulate_greybox(model, rep.fit.values, rep.x0_validation, val.u, job.dt, rep.fit.substeps, C);
  rep.y_validation = val.y;
  if (sim) {
    rep.yhat_validation = *sim;
    rep.fit_validation = fit_percent(val.y, *sim);
    rep.vaf_validation = vaf_percent(val.y, *sim);
  } else {
    rep.notes.push_back("the validation free run left the model's range (inertia not positive definite)");
  }

  // The identified model.
  rep.identified = model.problem_with(rep.fit.values);
  const ArmModel idm(rep.identified.plant);
  rep.clamped_hz.resize(2);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < idm.n_modes(i); ++j)
      rep.clamped_hz[static_cast<size_t>(i)].push_back(idm.modes(i).omega[static_cast<size_t>(j)] / (2 * M_PI));
  rep.locked_hz = locked_joint_frequencies_hz(idm, idm.nominal_inertia(), Vec::Zero(idm.nq()));

  rep.status = !rep.fit.converged          ? IdentifyStatus::kNotConverged
               : !sim                      ? IdentifyStatus::kValidationFailed
               : !rep.fit.sigma.allFinite() ? IdentifyStatus::kNoCovariance
                                            : IdentifyStatus::kOk;
  rep.message = rep.status == IdentifyStatus::kNotConverged   ? rep.fit.message
                : rep.status == IdentifyStatus::kNoCovariance ? rep.fit.covariance_note
                                                              : std::string();
  rep.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace flexarm
