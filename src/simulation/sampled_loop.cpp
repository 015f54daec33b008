#include "flexarm/simulation/sampled_loop.hpp"

#include <cmath>

#include "flexarm/core/zoh.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {

SampledLoop sampled_loop(const ArmModel& model, const SimulationSetup& setup, Controller& controller) {
  const int n = model.nq();
  SampledLoop s;
  JointReference ref;
  ref.pos = setup.trajectory->at(0.0).pos;
  s.x0 = Vec::Zero(2 * n);
  s.x0.head<2>() = ref.pos;
  s.T = setup.options.control_period;
  controller.reset();
  s.compensator = controller.linear_compensator();
  s.Kc.resize(2, 2 * n);
  // With a compensator the instantaneous map is its feedthrough from the readings; else by differences.
  if (s.compensator) s.Kc = s.compensator->D * s.compensator->measurement;
  for (int j = 0; j < 2 * n && !s.compensator; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(s.x0(j)));
    Vec xp = s.x0, xm = s.x0;
    xp(j) += h;
    xm(j) -= h;
    controller.reset();
    const Vec2 tp = controller.torque(0.0, xp, ref, s.T);
    controller.reset();
    const Vec2 tm = controller.torque(0.0, xm, ref, s.T);
    s.Kc.col(j) = (tp - tm) / (2 * h);
  }
  controller.reset();
  s.tau0 = controller.torque(0.0, s.x0, ref, s.T);
  controller.reset();
  const InertiaTerms terms = model.inertia_terms(setup.payload.at(0.0));
  const Linearization lin = linearize(model, terms, s.x0.head(n), s.x0.tail(n), s.tau0);
  s.A = lin.A;
  s.B = lin.Bu;
  zoh_discretize(s.A, s.B, s.T, s.Ad, s.Bd);
  return s;
}

Mat SampledLoop::closed() const {
  if (!compensator) return Ad + Bd * Kc;
  const auto& k = *compensator;
  const auto nx = Ad.rows(), nc = k.A.rows();
  Mat M(nx + nc, nx + nc);
  M << Ad + Bd * k.D * k.measurement, Bd * k.C, k.B * k.measurement, k.A;
  return M;
}

}  // namespace flexarm
