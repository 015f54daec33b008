#include "flexarm/control/error_dynamics.hpp"

namespace flexarm {

ErrorDynamicsRecord record_error_dynamics(const ArmModel& model, const SimulationSetup& setup,
                                          ActorCriticOptions options) {
  options.learn = false;
  options.record = true;
  ActorCriticRL rl(model, options, setup.options.control_period);
  ErrorDynamicsRecord rec;
  rec.simulation = simulate(model, setup, rl);
  const auto& rows = rl.samples().rows;
  const Eigen::Index N = rows.size() > 1 ? static_cast<Eigen::Index>(rows.size()) - 1 : 0;
  rec.X.resize(4, N);
  rec.U.resize(2, N);
  rec.Xn.resize(4, N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto& r = rows[static_cast<size_t>(k)];
    const auto& rn = rows[static_cast<size_t>(k) + 1];
    for (int i = 0; i < 4; ++i) {
      rec.X(i, k) = r[1 + static_cast<size_t>(i)];
      rec.Xn(i, k) = rn[1 + static_cast<size_t>(i)];
    }
    rec.U(0, k) = r[5];
    rec.U(1, k) = r[6];
  }
  return rec;
}

}  // namespace flexarm
