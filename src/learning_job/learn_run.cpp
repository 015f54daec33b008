#include "flexarm/learning_job/learn_run.hpp"

#include <fmt/format.h>

#include "flexarm/control/error_dynamics.hpp"
#include "flexarm/control/modal_rl.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"

namespace flexarm {
namespace {

/// Records the TLFM's joint error dynamics (problem file, payload mismatch) and learns from them.
LearnJob run_on_tlfm(const LearnProblem& lp, const std::atomic<bool>* stop) {
  const TlfmSource& src = *lp.tlfm;
  const Problem p = load_problem(src.problem);
  const ArmModel model(p.plant);
  SimulationSetup setup;
  setup.stop = stop;
  setup.options = p.simulation;
  setup.options.t_end = src.duration;
  PayloadParams carried = p.plant.payload;
  carried.mass = src.payload_mass;
  setup.payload = PayloadSchedule(p.plant.payload, {PayloadStep{0.0, carried}});
  if (src.reference == "problem") {
    setup.trajectory = p.reference();
  } else {
    auto hold = std::make_shared<SineTrajectory>();
    hold->amplitude_deg = {0.0, 0.0};
    setup.trajectory = hold;
  }
  ActorCriticOptions o = rl_options(p.controllers.rl, lp.seed);
  o.period = src.period;
  o.probing_std = src.probing_std;
  if (const auto why = invalid_reason(o, setup.options.control_period); !why.empty())
    throw InputError(fmt::format("{}: tlfm: {}", lp.name, why));
  const ErrorDynamicsRecord rec = record_error_dynamics(model, setup, o);
  RecordedData d;
  d.source = fmt::format("{}: {} s of the arm of {} carrying {} kg (inner loop assumes {} kg), reference {}", lp.name,
                         src.duration, src.problem, src.payload_mass, p.plant.payload.mass, src.reference);
  d.X = rec.X;
  d.U = rec.U;
  d.Xn = rec.Xn;
  LearnJob job = run_learning_on_data(lp, d);
  job.notes.push_back(d.source);
  if (!rec.simulation.ok())
    job.notes.push_back(fmt::format("the simulation stopped early ({}): learned from {} samples",
                                    rec.simulation.message, rec.X.cols()));
  return job;
}

/// Records the TLFM's modal state (true or estimated) at rest under the joint PD plus probing, carrying
/// the source's payload, and learns from it in the LQR's scaled coordinates.
LearnJob run_on_tlfm_modal(const LearnProblem& lp, const std::atomic<bool>* stop) {
  const TlfmModalSource& src = *lp.tlfm_modal;
  Problem p = load_problem(src.problem);
  const ArmModel model(p.plant);
  SimulationSetup setup = simulation_setup(p, model);
  setup.stop = stop;
  setup.options.t_end = src.duration;
  PayloadParams carried = p.plant.payload;
  carried.mass = src.payload_mass;
  setup.payload = PayloadSchedule(p.plant.payload, {PayloadStep{0.0, carried}});
  auto hold = std::make_shared<SineTrajectory>();  // regulation at the linearisation point
  hold->amplitude_deg = {0.0, 0.0};
  hold->offset_deg = {p.reference()->at(0.0).pos(0) * 180.0 / M_PI, p.reference()->at(0.0).pos(1) * 180.0 / M_PI};
  setup.trajectory = hold;
  // rl_modal with learning off is exactly "K0 + probing, recorded".
  p.controllers.given.insert("rl_modal");
  p.controllers.rl_modal.probing = src.probing;
  // White and alike on both joints, whatever probe the problem's own rl_modal uses.
  p.controllers.rl_modal.probing_cutoff_hz = 0.0;
  p.controllers.rl_modal.probing_frequency_hz = 0.0;
  p.controllers.rl_modal.probing_weights = {1.0, 1.0};
  p.controllers.rl_modal.state = src.state;
  p.controllers.rl_modal.K0 = "pd";  // as the learn problem's K0 (learning_job/learn_problem)
  p.seed = lp.seed;
  std::optional<ArmModel> design_storage;
  auto c = make_controller("rl_modal", p, design_model(p, model, design_storage));
  auto& rl = dynamic_cast<ModalRL&>(*c);
  rl.set_recording(true);
  const SimulationResult sim = simulate(model, setup, rl);
  const Mat X = rl.recorded_states(), U = rl.recorded_inputs();
  if (X.cols() < 3) throw InputError(fmt::format("{}: the simulation recorded {} samples ({})", lp.name, X.cols(), sim.message));
  const LqrWeights w = lqr_weights(p, model);
  const Mat Sxi = w.x_scale.cwiseInverse().asDiagonal(), Sui = w.u_scale.cwiseInverse().asDiagonal();
  RecordedData d;
  d.source = fmt::format("{}: {} s of the arm of {} carrying {} kg at rest, joint PD + {} % probing, {} state",
                         lp.name, src.duration, src.problem, src.payload_mass, 100 * src.probing,
                         src.state == "true" ? "true" : "Kalman-filter");
  const auto N = X.cols() - 1;
  d.X = Sxi * X.leftCols(N);
  d.U = Sui * U.leftCols(N);
  d.Xn = Sxi * X.rightCols(N);
  LearnJob job = run_learning_on_data(lp, d);
  job.notes.push_back(d.source);
  job.notes.push_back("nominal model = the physics' sampled linearisation at the carried payload (scaled coordinates)");
  if (!sim.ok()) job.notes.push_back(fmt::format("the simulation stopped early ({})", sim.message));
  return job;
}

/// Learns from a CSV log: consecutive rows are the transitions.
LearnJob run_on_csv(const LearnProblem& lp) {
  std::vector<std::string> names = lp.csv->states;
  names.insert(names.end(), lp.csv->inputs.begin(), lp.csv->inputs.end());
  const Mat M = read_csv_columns(lp.csv->file, names);
  const auto n = static_cast<Eigen::Index>(lp.csv->states.size()), m = static_cast<Eigen::Index>(lp.csv->inputs.size());
  if (M.rows() < 2) throw InputError(fmt::format("{}: {} rows, need at least 2", lp.csv->file, M.rows()));
  RecordedData d;
  d.source = fmt::format("{}: {} transitions", lp.csv->file, M.rows() - 1);
  d.X = M.topLeftCorner(M.rows() - 1, n).transpose();
  d.U = M.topRightCorner(M.rows() - 1, m).transpose();
  d.Xn = M.bottomLeftCorner(M.rows() - 1, n).transpose();
  LearnJob job = run_learning_on_data(lp, d);
  job.notes.push_back(d.source);
  return job;
}

}  // namespace

LearnJob run_learn_problem(LearnProblem lp, const std::string& algorithm, std::optional<std::uint64_t> seed,
                           const std::atomic<bool>* stop) {
  if (!algorithm.empty()) {
    if (algorithm == "all") {
      lp.algorithms = all_learn_algorithms();
      // Only the learners of the plant's time domain, plus the discrete ones on the sampled plant.
      if (lp.plant.domain == TimeDomain::kDiscrete)
        std::erase_if(lp.algorithms, [](LearnAlgorithm x) { return learns_continuous_time(x); });
    } else {
      const auto alg = parse_learn_algorithm(algorithm);
      if (!alg) {
        std::string list;
        for (auto x : all_learn_algorithms()) list += std::string(list.empty() ? "" : ", ") + to_string(x);
        throw OptionError("algorithm", fmt::format(" must be one of {}, all; got '{}'", list, printable(algorithm)));
      }
      lp.algorithms = {*alg};
    }
  }
  if (seed) lp.seed = *seed;
  if ((lp.tlfm || lp.tlfm_modal || lp.csv) && (lp.algorithms.size() != 1 || lp.algorithms[0] != LearnAlgorithm::kQLearning))
    throw InputError("on recorded data (tlfm:, csv:) only q-learning runs (the others need to query the plant)");
  return lp.tlfm         ? run_on_tlfm(lp, stop)
                       : lp.tlfm_modal ? run_on_tlfm_modal(lp, stop)
                       : lp.csv        ? run_on_csv(lp)
                                       : run_learning(lp);
}

}  // namespace flexarm
