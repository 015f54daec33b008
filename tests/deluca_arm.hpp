#pragma once
// The De Luca–Siciliano example arm of the model and simulator tests.
#include "flexarm/model/arm_params.hpp"

namespace flexarm::testing {

/// The De Luca–Siciliano example arm (problems/deluca_siciliano.yaml): two 0.5 m links, EI = 1,
/// 0.2 kg/m, two modes each, hubs (0, 0.1) and (1, 0.1), a 0.1 kg payload.
inline ArmParams deluca() {
  ArmParams p;
  p.links[0] = {0.5, 0.2, 1.0, 2};
  p.links[1] = {0.5, 0.2, 1.0, 2};
  p.hubs[0] = {0.0, 0.1};
  p.hubs[1] = {1.0, 0.1};
  p.payload = {0.1, 0.0005};
  return p;
}

}  // namespace flexarm::testing
