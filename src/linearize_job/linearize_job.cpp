#include "flexarm/linearize_job/linearize_job.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include <Eigen/SVD>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/control/sensors.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/schema/problem_setup.hpp"

namespace flexarm {
namespace {

/// The output rows y = C x of the named outputs (angles, rates, tip deflections, root curvatures).
Mat output_matrix(const ArmModel& model, const std::vector<std::string>& names) {
  const int n = model.nq();
  SensorSpec all;
  all.tip = true;
  const SensorModel sensors = make_sensor_model(model, all);
  Mat C = Mat::Zero(static_cast<Eigen::Index>(names.size()), 2 * n);
  std::set<std::string> seen;
  for (size_t r = 0; r < names.size(); ++r) {
    const std::string& o = names[r];
    const auto row = static_cast<Eigen::Index>(r);
    if (!seen.insert(o).second) throw OptionError("outputs", fmt::format(": '{}' is given twice", printable(o)));
    if (o == "theta1" || o == "theta2") {
      C(row, o.back() - '1') = 1.0;
    } else if (o == "dtheta1" || o == "dtheta2") {
      C(row, n + (o.back() - '1')) = 1.0;
    } else if (o == "tip_defl1" || o == "tip_defl2" || o == "strain1" || o == "strain2") {
      const std::string sensor = o[0] == 't' ? fmt::format("tip{}", o.back()) : o;
      const auto it = std::find(sensors.names.begin(), sensors.names.end(), sensor);
      if (it == sensors.names.end())
        throw OptionError("outputs", fmt::format(": '{}': link {} is rigid (modes: 0), it has no deflection", o, o.back()));
      C.row(row) = sensors.C.row(it - sensors.names.begin());
    } else {
      throw OptionError("outputs", fmt::format(": '{}' is not an output (one of {})", printable(o),
                                               fmt::join(linearize_output_names(), ", ")));
    }
  }
  return C;
}

/// "tau1:theta1" pairs (default: every input with every output) as (input, output) indices.
std::vector<std::pair<int, int>> bode_pairs(const std::vector<std::string>& spec, const StateSpace& sys) {
  std::vector<std::pair<int, int>> pairs;
  if (spec.empty()) {
    for (int j = 0; j < sys.nu(); ++j)
      for (int i = 0; i < sys.ny(); ++i) pairs.emplace_back(j, i);
    return pairs;
  }
  for (const auto& s : spec) {
    const auto colon = s.find(':');
    const std::string in = s.substr(0, colon), out = colon == std::string::npos ? "" : s.substr(colon + 1);
    const auto ji = std::find(sys.inputs.begin(), sys.inputs.end(), in);
    const auto oi = std::find(sys.outputs.begin(), sys.outputs.end(), out);
    if (colon == std::string::npos || ji == sys.inputs.end() || oi == sys.outputs.end())
      throw OptionError("bode", fmt::format(" '{}': expected INPUT:OUTPUT with INPUT one of {} and OUTPUT one of the "
                                            "outputs ({})",
                                            printable(s), fmt::join(sys.inputs, ", "), fmt::join(sys.outputs, ", ")));
    pairs.emplace_back(static_cast<int>(ji - sys.inputs.begin()), static_cast<int>(oi - sys.outputs.begin()));
  }
  return pairs;
}

/// The configuration of the options (q = 0 when not given; the two joint angles alone mean zero
/// deflections), checked against the joint limits as simulate's initial configuration is.
Vec configuration(const Problem& p, const std::vector<double>& q, int nq) {
  const Vec v = configuration_option("q", q, nq, /*joints_alone=*/true, &p);
  if (v.tail(nq - 2).norm() > 0)
    throw OptionError("q", ": deflections must be zero (the arm is only in equilibrium undeflected)");
  return v;
}

/// The controller's sampled loop, with its closed-loop poles and each input's broken loop.
void analyse_loop(const Problem& p, const ArmModel& model, const SimulationSetup& setup, const LinearizeOptions& o,
                  LinearizeReport& r) {
  const ControllerKind* kind = find_controller_kind(o.controller);
  if (!kind || !p.controllers.defines(o.controller))
    throw OptionError("controller", fmt::format(" '{}': not defined in {} (defined: {})", printable(o.controller),
                                                printable(p.source), controller_kind_names(", ")));
  if (!o.q.empty())
    throw OptionError(std::vector<std::string>{"q", "controller"}, ": the loop is linearised at the reference's start; give one");
  std::optional<ArmModel> design_storage;
  const ArmModel& design = design_model(p, model, design_storage);
  const std::unique_ptr<Controller> controller = make_controller(o.controller, p, design);
  r.controller = o.controller;
  r.loop = sampled_loop(model, setup, *controller);
  r.q = r.loop->x0.head(model.nq());
}

/// The plant and the compensator of the loop: through the compensator's readings, or (a static map) the
/// state itself as the plant's output and Kc as a compensator without states.
std::pair<StateSpace, StateSpace> loop_systems(const SampledLoop& loop) {
  StateSpace P, K;
  P.T = K.T = loop.T;
  P.A = loop.Ad;
  P.B = loop.Bd;
  if (loop.compensator) {
    const auto& c = *loop.compensator;
    P.C = c.measurement;
    K.A = c.A;
    K.B = c.B;
    K.C = c.C;
    K.D = c.D;
  } else {
    const auto nx = loop.Ad.rows();
    P.C = Mat::Identity(nx, nx);
    K.A = Mat::Zero(0, 0);
    K.B = Mat::Zero(0, nx);
    K.C = Mat::Zero(2, 0);
    K.D = loop.Kc;
  }
  P.D = Mat::Zero(P.C.rows(), 2);
  return {P, K};
}

void broken_loops(LinearizeReport& r) {
  const SampledLoop& loop = *r.loop;
  const double T = r.T;
  const auto [P, K] = loop_systems(loop);
  r.compensator_states = static_cast<int>(K.A.rows());
  const bool readings = loop.compensator.has_value();
  const FeedbackAnalysis a = analyse_feedback(P, K, readings);
  const Eigen::VectorXcd ev = a.closed.eigenvalues();
  r.closed_loop_poles = roots_of({ev.data(), ev.data() + ev.size()}, T);
  r.spectral_radius = a.spectral_radius;
  if (!a.stable()) {
    r.status = LinearizeStatus::kClosedLoopUnstable;
    r.message = "the sampled closed loop has a pole outside the unit circle: no margins (disk margin 0)";
  }
  auto broken = [&](const StateSpace& L, const LoopMargins& m, const std::string& name) {
    BrokenLoop b;
    b.break_at = name;
    b.margins = m;
    for (const double x : r.omega) b.response.push_back(x <= M_PI / T ? frequency_response(L, x)(0, 0) : Complex(NAN, NAN));
    return b;
  };
  for (size_t i = 0; i < a.input_loops.size(); ++i)
    r.loops.push_back(broken(a.input_loops[i], a.input_margins[i], r.continuous.inputs[i]));
  for (size_t j = 0; j < a.output_loops.size(); ++j)
    r.output_loops.push_back(broken(a.output_loops[j], a.output_margins[j], loop.compensator->names[j]));
  r.mimo_inputs = a.inputs;
  r.mimo_outputs = a.outputs;
}

/// σ of the plant on omega; with a loop the sensitivity peaks' curves.
void singular_value_curves(LinearizeReport& r) {
  for (const double x : r.omega) {
    const Eigen::VectorXd sv = Eigen::JacobiSVD<CMat>(frequency_response(r.continuous, x)).singularValues();
    r.plant_sigma.emplace_back(sv.data(), sv.data() + sv.size());
  }
  if (!r.loop) return;
  const auto [P, K] = loop_systems(*r.loop);
  auto smax = [](const CMat& M) { return Eigen::JacobiSVD<CMat>(M).singularValues()(0); };
  for (const double x : r.omega) {
    const bool below = x <= M_PI / r.T;
    const CMat Si = below ? input_sensitivity(P, K, x) : CMat();
    r.sigma_S_in.push_back(below ? smax(Si) : NAN);
    r.sigma_T_in.push_back(below ? smax(CMat::Identity(Si.rows(), Si.cols()) - Si) : NAN);
    if (!r.loop->compensator) continue;
    const CMat So = below ? output_sensitivity(P, K, x) : CMat();
    r.sigma_S_out.push_back(below ? smax(So) : NAN);
    r.sigma_T_out.push_back(below ? smax(CMat::Identity(So.rows(), So.cols()) - So) : NAN);
  }
}

/// Step and impulse responses of the sampled system (closed with the controller when there is one).
void time_responses(LinearizeReport& r) {
  const StateSpace& sys = r.sampled;
  Mat A = sys.A, B = sys.B, C = sys.C;
  if (r.loop) {
    A = r.loop->closed();
    const auto nx = sys.A.rows();
    B = Mat::Zero(A.rows(), 2);
    B.topRows(nx) = r.loop->Bd;
    C = Mat::Zero(sys.C.rows(), A.rows());
    C.leftCols(nx) = sys.C;
  }
  // Five times the closed loop's slowest time constant −T / ln ρ (within 0.5 .. 30 s); 2 s open loop.
  r.response_time = 2.0;
  if (r.loop && r.spectral_radius < 1.0)
    r.response_time = std::clamp(-5.0 * r.T / std::log(r.spectral_radius), 0.5, 30.0);
  const long n = static_cast<long>(std::llround(r.response_time / r.T));
  for (Table* t : {&r.step, &r.impulse}) {
    t->columns = {"t"};
    for (const auto& [j, i] : r.pairs)
      t->columns.push_back(sys.inputs[static_cast<size_t>(j)] + "_" + sys.outputs[static_cast<size_t>(i)]);
    t->rows.assign(static_cast<size_t>(n + 1), std::vector<double>(t->columns.size(), 0.0));
  }
  for (int j = 0; j < 2; ++j) {
    Vec xs = Vec::Zero(A.rows()), xi = B.col(j) / r.T;  // the impulse's state after its one hold
    for (long k = 0; k <= n; ++k) {
      const Vec ys = C * xs, yi = C * xi;
      for (size_t c = 0; c < r.pairs.size(); ++c) {
        if (r.pairs[c].first != j) continue;
        r.step.rows[static_cast<size_t>(k)][c + 1] = ys(r.pairs[c].second);
        r.impulse.rows[static_cast<size_t>(k) + 0][c + 1] = k == 0 ? 0.0 : yi(r.pairs[c].second);
      }
      r.step.rows[static_cast<size_t>(k)][0] = r.impulse.rows[static_cast<size_t>(k)][0] = static_cast<double>(k) * r.T;
      xs = A * xs + B.col(j);
      if (k > 0) xi = A * xi;
    }
  }
}

void pbh_warnings(LinearizeReport& r) {
  for (const auto& t : r.pbh) {
    if (t.controllability <= kPbhTolerance)
      r.warnings.push_back(fmt::format("pole {:.6g}{:+.6g}i is not controllable from the torques (PBH {:.2e})",
                                       t.pole.real(), t.pole.imag(), t.controllability));
    if (t.observability <= kPbhTolerance)
      r.warnings.push_back(fmt::format("pole {:.6g}{:+.6g}i is not observable from {} (PBH {:.2e})", t.pole.real(),
                                       t.pole.imag(), fmt::join(r.continuous.outputs, ", "), t.observability));
  }
}

}  // namespace

const std::vector<std::string>& linearize_output_names() {
  static const std::vector<std::string> names = {"theta1",    "theta2",    "dtheta1", "dtheta2",
                                                 "tip_defl1", "tip_defl2", "strain1", "strain2"};
  return names;
}

std::string to_string(LinearizeStatus s) {
  switch (s) {
    case LinearizeStatus::kOk: return "ok";
    case LinearizeStatus::kClosedLoopUnstable: return "closed_loop_unstable";
  }
  return "unknown";
}

LinearizeReport linearize_problem(const Problem& p, const LinearizeOptions& o) {
  if (o.points < 10 || o.points > 100000)
    throw OptionError("points", fmt::format(" {}: must be in [10, 100000]", o.points));
  const ArmModel model(p.plant);
  const int n = model.nq();
  LinearizeReport r;
  r.q = configuration(p, o.q, n);
  const SimulationSetup setup = simulation_setup(p, model);
  r.T = p.simulation.control_period;
  // The plant: continuous at q (or, with a controller, at the reference's start), and ZOH-sampled.
  if (!o.controller.empty()) analyse_loop(p, model, setup, o, r);
  r.payload = setup.payload.at(0.0);
  const InertiaTerms terms = model.inertia_terms(r.payload);
  const Linearization lin = linearize(model, terms, r.q, Vec::Zero(n), r.loop ? r.loop->tau0 : Vec2::Zero());
  StateSpace& sys = r.continuous;
  sys.A = lin.A;
  sys.B = lin.Bu;
  sys.C = output_matrix(model, o.outputs);
  sys.D = Mat::Zero(sys.C.rows(), 2);
  for (int i = 0; i < 2 * n; ++i) sys.states.push_back(state_name(model, i));
  sys.inputs = {"tau1", "tau2"};
  sys.outputs = o.outputs;
  r.sampled = sys;
  zoh_discretize(sys.A, sys.B, r.T, r.sampled.A, r.sampled.B);
  r.sampled.T = r.T;

  r.pairs = bode_pairs(o.bode, sys);
  r.poles = poles(sys);
  r.poles_sampled = poles(r.sampled);
  r.pbh = pbh_tests(sys);
  if (sys.ny() == sys.nu()) r.transmission_zeros = transmission_zeros(sys);
  for (const auto& [j, i] : r.pairs) {
    r.pair_zeros.push_back(transmission_zeros(sys.subsystem({j}, {i})));
    r.pair_names.push_back(sys.inputs[static_cast<size_t>(j)] + "_" + sys.outputs[static_cast<size_t>(i)]);
  }

  // Frequency responses over a range that shows every pole and zero (and the loops' crossovers). One
  // solve per frequency for every pair: G(jω) and G(e^{jωT}) whole, then the pairs' entries (the
  // sampled response is defined up to the Nyquist frequency).
  std::vector<Complex> all_zeros;
  for (const auto& z : r.pair_zeros) all_zeros.insert(all_zeros.end(), z.begin(), z.end());
  auto [lo, hi] = frequency_range(sys, all_zeros);
  hi = std::max(hi, M_PI / r.T);
  r.omega = log_frequencies(lo, hi, o.points);
  r.response.assign(r.pairs.size(), {});
  r.response_sampled.assign(r.pairs.size(), {});
  for (const double x : r.omega) {
    const CMat Gc = frequency_response(sys, x);
    const CMat Gd = x <= M_PI / r.T ? frequency_response(r.sampled, x) : CMat::Constant(sys.ny(), sys.nu(), Complex(NAN, NAN));
    for (size_t k = 0; k < r.pairs.size(); ++k) {
      const auto [j, i] = r.pairs[k];
      r.response[k].push_back(Gc(i, j));
      r.response_sampled[k].push_back(Gd(i, j));
    }
  }
  if (r.loop) broken_loops(r);
  singular_value_curves(r);
  time_responses(r);
  pbh_warnings(r);
  return r;
}

}  // namespace flexarm
