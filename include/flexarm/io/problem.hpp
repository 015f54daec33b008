#pragma once
/// @file Problem files: a YAML job (plant, payload schedule, simulation, trajectory, controller).
/// The format is documented in problems/README.md; every key there is read here and nowhere else.
#include <cstdint>
#include <string>
#include <vector>

#include "flexarm/control/trajectory.hpp"
#include "flexarm/model/arm_params.hpp"
#include "flexarm/simulation/payload_schedule.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// Which controller a job runs; the foundation has the joint PD and "none" (zero torque).
struct ControllerSpec {
  std::string type{"pd"};                  ///< pd | none
  std::array<double, 2> kp{5.0, 1.0};      ///< PD stiffness [N m/rad]
  std::array<double, 2> kd{1.0, 0.2};      ///< PD damping [N m s/rad]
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
  std::vector<PayloadStep> payload_schedule;
  SimulationOptions simulation;
  SineTrajectory trajectory;
  ControllerSpec controller;
  std::vector<double> q0, qdot0;  ///< empty = zero

  PayloadSchedule schedule() const { return PayloadSchedule(plant.payload, payload_schedule); }
};

/// Reads and validates a problem file.
/// @throws InputError naming the file, line, key and value of the first problem found.
Problem load_problem(const std::string& path);

/// The fully resolved problem (every default filled in) as YAML that load_problem() reads back.
std::string to_yaml(const Problem& problem);

/// Default problem of `flexarm run` with no argument: problems/paper.yaml, found from the
/// working directory, the executable's location or FLEXARM_PROBLEMS.
std::string default_problem_path(const std::string& argv0);

}  // namespace flexarm
