#pragma once
/// @file Problem files: a YAML job (plant, payload schedule, simulation, trajectory, controller).
/// The format is documented in problems/README.md; every key there is read here and nowhere else.
#include <cstdint>
#include <set>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/control/actor_critic.hpp"
#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/sensors.hpp"
#include "flexarm/simulation/trajectory.hpp"
#include "flexarm/simulation/excitation.hpp"
#include "flexarm/model/arm_params.hpp"
#include "flexarm/model/payload_schedule.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// Joint PD (torque-level gains).
struct PdSpec {
  std::array<double, 2> kp{5.0, 1.0};  ///< [N m/rad]
  std::array<double, 2> kd{1.0, 0.2};  ///< [N m s/rad]
};
/// Computed-torque PID (acceleration-level gains, Table II: Kp = Kd = 100).
struct CtPidSpec {
  std::string inversion{"joint_rows"};     ///< joint_rows | rigid (model/arm_dynamics.hpp)
  std::array<double, 2> kp{100.0, 100.0};  ///< [1/s^2]
  std::array<double, 2> ki{0.0, 0.0};      ///< [1/s^3]
  std::array<double, 2> kd{100.0, 100.0};  ///< [1/s]
};
/// Slotine–Li adaptive (Table II: "50": lambda = 1, kd = 50).
struct AdaptiveSpec {
  std::array<double, 2> lambda{1.0, 1.0};  ///< [1/s]
  std::array<double, 2> kd{50.0, 50.0};    ///< [1/s], K_D = kd M(q0)
  std::array<double, 2> gamma{50.0, 0.0};  ///< adaptation gains for (payload mass, payload inertia)
};
/// Actor–critic RL (see control/actor_critic.hpp).
struct RlSpec {
  std::string inversion{"joint_rows"};  ///< the inner loop: joint_rows | rigid
  double period{0.01};  ///< RL sampling period [s]
  double converge_tol{1e-3};
  std::array<double, 4> Q{1, 1, 1, 1};
  std::array<double, 2> R{1, 1};
  double discount_rate{0.0};
  std::string evaluation{"least_squares"};
  long window{200};
  double gradient_gain{100.0};
  std::array<double, 2> K0_kp{4.5, 4.5};  ///< Table II's 4.5 ...
  std::array<double, 2> K0_kd{5.5, 5.5};  ///< ... and 5.5, as the initial stabilising gain
  double probing_std{0.05};
  long max_iterations{0};
};
/// The modal LQR (control/arm_lqr.hpp, control/modal_lqr.hpp); its cost is also the one rl_modal learns.
struct LqrSpec {
  std::string weights{"vibration"};  ///< vibration | paper | matrices
  LqrScales scales;
  Mat Q, R;  ///< weights: matrices
};
/// The online learner on the modal state (control/modal_rl.hpp).
struct RlModalSpec {
  std::string learner{"identify_dare"};  ///< identify_dare | q_learning | actor_critic | payload
  double window{3.0};                    ///< [s]
  double update_period{0.5};             ///< [s]
  double probing{0.02};                  ///< probing std / torque limit
  bool adapt_filter{false};               ///< replace the filter's model by accepted fits (measured harmful: docs/LEARNING.md)
  std::string instruments{"model"};      ///< model | regressors (least squares)
  std::string state{"estimate"};         ///< estimate (the `sensors` estimator) | true (the true state)
  std::string K0{"pd"};                  ///< pd (controllers.pd's gains as a 2 x 2nq joint PD) | paper (LQR of the paper weights)
  long q_iterations{10};
  double actor_step{1.0};
  std::string critic{"quadratic"};        ///< actor_critic: quadratic | affine (linear and constant terms)
  long critic_horizon{1};                 ///< actor_critic: steps per TD equation
  std::string critic_targets{"model"};    ///< actor_critic: model (the window fit's prediction) | measured
  double max_condition{1e7};
  std::array<double, 2> payload_range{0.0, 2.0};  ///< payload: the tip masses searched [kg]
  double max_gain_sigma{0.05};                    ///< payload: largest 1-sigma gain uncertainty switched in
  double probing_cutoff_hz{0.0};                  ///< 0: white probing, else a first-order low-pass corner
  std::array<double, 2> probing_weights{1.0, 1.0};  ///< per joint, multiplying probing
  double probing_frequency_hz{0.0};               ///< > 0: a sinusoidal probe at this frequency
};
/// A user's discrete compensator on sensor readings (control/statespace_controller.hpp).
struct StateSpaceSpec {
  std::vector<std::string> measurements;  ///< of the `sensors` (encoder1, strain2, ...); empty: all of them
  Mat A, B, C, D;                          ///< on the error e = y_ref − y; A, B, C may be empty (a static law)
  struct Notch {
    double frequency_hz{0.0}, damping{0.1};
  };
  std::vector<Notch> notches;              ///< on each torque, in order
};
/// The controllers a job defines; `run` lists which `flexarm run` compares (in that order).
struct ControllersSpec {
  std::set<std::string> given;  ///< the kinds defined under `controllers:` (schema/controller_registry.hpp)
  PdSpec pd;
  CtPidSpec ct_pid;
  AdaptiveSpec adaptive;
  RlSpec rl;
  LqrSpec lqr;
  RlModalSpec rl_modal;
  StateSpaceSpec statespace;
  std::vector<std::string> run;  ///< names among pd, ct_pid, adaptive, rl, lqr, rl_modal, none
  /// Whether `name` is defined (none always is).
  bool defines(const std::string& name) const;
  /// The defined names, in the canonical order.
  std::vector<std::string> defined() const;
};

/// The reference: joint sines, a tip trajectory through inverse kinematics, or a point-to-point move
/// (joint or tip; quintic or step) with step-response metrics.
struct TrajectorySpec {
  std::string type{"sine"};  ///< sine | tip_sine | joint_move | tip_move
  SineTrajectory sine;
  TipSineTrajectory tip;     ///< l1, l2 are set from the plant
  JointMoveTrajectory joint_move;
  TipMoveTrajectory tip_move;  ///< l1, l2 are set from the plant
};

/// A link given by material and section instead of EI and mass per length (kept to report them).
struct LinkSectionSpec {
  bool given{false};
  double E{0.0}, density{0.0}, width{0.0}, thickness{0.0};
};

struct Problem {
  std::string source;  ///< file it was read from
  std::string name;    ///< defaults to the file's stem
  std::uint64_t seed{1};
  ArmParams plant;
  std::array<LinkSectionSpec, 2> sections;
  /// controller_model: the arm the controllers are designed on (a partial plant merged over `plant`,
  /// same modes per link), when it is not the plant they run on — robustness to model error.
  std::optional<ArmParams> controller_model;
  std::vector<PayloadStep> payload_schedule;
  SimulationOptions simulation;
  TrajectorySpec trajectory;
  ControllersSpec controllers;
  SensorSpec sensors;  ///< what lqr and rl_modal measure (the paper's controllers see the true state)
  ExcitationSpec excitation;  ///< an experiment's signal on the torque or the reference (seed: the problem's)
  double settling_band_rad{1e-3};  ///< metrics.settling_band_rad: |e| band for settling after a step
  std::vector<double> q0, qdot0;  ///< empty = zero
  /// lqr: the weights of an LQR on the linearised arm (`flexarm riccati --plant`), state x = [q; qdot]
  /// (2 nq), input the two joint torques. Empty = not given.
  Mat lqr_Q, lqr_R;

  PayloadSchedule schedule() const { return PayloadSchedule(plant.payload, payload_schedule); }
  /// What the controllers know: controller_model if given, else the plant.
  const ArmParams& design_plant() const { return controller_model ? *controller_model : plant; }
  std::shared_ptr<const ReferenceTrajectory> reference() const;
};

/// The RL controller's options from its spec (diagonal K0 from kp/kd per joint); seed is the job's.
ActorCriticOptions rl_options(const RlSpec& spec, std::uint64_t seed);

/// Reads and validates a problem file.
/// @throws InputError naming the file, line, key and value of the first problem found.
Problem load_problem(const std::string& path);
/// The same from YAML text; `source` names it in errors (and becomes Problem::source).
Problem load_problem_text(const std::string& text, const std::string& source);

/// The initial configuration q0 (if given) within the joint limits, |theta_i| <= joint_limits_deg[i]:
/// the limits bound the reference too, and an arm started outside them is a typo (radians for degrees).
/// @throws InputError naming the joint, its value and the limit.
void check_initial_configuration(const Problem& problem);

/// A configuration given as an option (`option`: its name in OptionError): nq finite values, or with
/// `joints_alone` also the two joint angles alone (zero deflections); empty: q = 0. With `problem`, the
/// joint angles within its joint limits (check_initial_configuration).
/// @throws OptionError naming the option, the count or the value.
Vec configuration_option(const std::string& option, const std::vector<double>& q, int nq, bool joints_alone = false,
                         const Problem* problem = nullptr);

/// The fully resolved problem (every default filled in) as YAML that load_problem() reads back.
std::string to_yaml(const Problem& problem);

/// Default problem of `flexarm run` with no argument: problems/paper.yaml, found from the
/// working directory, the executable's location or FLEXARM_PROBLEMS.
std::string default_problem_path(const std::string& argv0);

}  // namespace flexarm
