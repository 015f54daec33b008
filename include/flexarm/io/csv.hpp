#pragma once
/// @file CSV logs: the simulator's log out, torque profiles in.
#include <string>

#include "flexarm/control/controller.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// The log as CSV text (header row, then one row per output time, %.10g).
std::string to_csv(const SimulationLog& log);

/// Reads a torque profile: header with columns t, tau1, tau2 (any order, extra columns ignored),
/// strictly increasing t, finite values.
/// @throws InputError naming the file, row and column of a bad cell.
TorqueProfile read_torque_profile(const std::string& path);

}  // namespace flexarm
