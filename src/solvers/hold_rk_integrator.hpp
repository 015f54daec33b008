#pragma once
// Private: an explicit embedded Runge–Kutta pair made for the zero-order-hold loop, with ARKODE's
// Butcher tables (the coefficients come from ARKodeButcherTable_LoadERK, never retyped).
//
// Within one hold the input is constant and the right-hand side smooth, so the integrator tries one
// step over the whole hold and takes substeps only when the embedded error estimate asks. Where
// ARKODE's ERKStep spends ≈ 1.5 µs per hold on a 12-state arm (N_Vector operations, a reset per held
// torque) this loop works on the state in place, and at a new held input it does not evaluate the
// first stage anew: for a system whose input enters affinely (the arm: qdd = B⁻¹(τ − …)), the first
// stage is the last stage of the previous step (first-same-as-last) updated for the input's change
// (OdeSystem::rhs_after_input_change). Errors and step control as ARKODE's defaults: a weighted RMS
// norm with weights 1/(rtol |y_n| + atol), the elementary controller with safety 0.9, growth ≤ 10
// (1 after a rejection), shrink ≥ 0.2. Dense output: the cubic Hermite interpolant of the step.
#include <string>

#include "solvers/arkode_erk_integrator.hpp"
#include "solvers/ode_integrator.hpp"

namespace flexarm::solvers {

class HoldRkIntegrator final : public OdeIntegrator {
 public:
  HoldRkIntegrator(OdeSystem& system, int n, const ErkOptions& options);

  /// Restarts at (t0, y0): the first stage is evaluated anew; the step-size proposal is kept.
  OdeStatus reinit(double t0, const Vec& y0) override;
  /// The input changed at the current point: the first stage by the system's update when it has one.
  OdeStatus input_changed(double t, const Vec& y) override;
  OdeStatus advance(double tout, double tstop, double& t, Vec& y) override;
  OdeStats stats() const override { return stats_; }

 private:
  /// One attempted step of size h from (t1_, y1_): fills K_, ytmp_ (the solution) and the error norm.
  /// @return the system's rhs flag (0 ok, > 0 recoverable, < 0 fatal).
  int attempt(double h, double& err_norm);
  void interpolate(double tout, Vec& y) const;
  double wrms(const Vec& v, const Vec& ref) const;

  OdeSystem& sys_;
  int n_;
  ButcherTable tab_;
  bool fsal_;
  double rtol_, atol_;
  long max_steps_;
  double t0_{0.0}, t1_{0.0};  // the last accepted step is [t0_, t1_]; the current point is t1_
  Vec y0_, y1_, f0_, f1_;     // f1_ = f(t1_, y1_) at the current input
  bool f1_valid_{false}, have_step_{false}, started_{false};
  Mat K_;                     // stages, n x s
  Vec ytmp_, yerr_;
  double h_{0.0};             // step-size proposal
  OdeStats stats_;
};

}  // namespace flexarm::solvers
