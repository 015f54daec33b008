#pragma once
// Private: what the simulator asks of an ODE integrator (CVODE's linear multistep methods in
// cvode_integrator, ARKODE's explicit Runge–Kutta pairs in arkode_erk_integrator, the per-hold
// Runge–Kutta loop on ARKODE's tables in hold_rk_integrator). Only the SUNDIALS adapters include
// SUNDIALS headers.
#include <string>

#include "flexarm/core/ode_counters.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm::solvers {

/// The ODE y' = f(t, y) seen by the integrator.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// @return 0 on success, > 0 for a recoverable failure (the integrator retries with a smaller step), < 0 fatal.
  virtual int rhs(double t, const double* y, double* ydot) = 0;
  /// Dense Jacobian df/dy, column-major n x n. Only called when has_jacobian() (implicit methods).
  virtual int jacobian(double t, const double* y, double* J) = 0;
  virtual bool has_jacobian() const = 0;
  /// After the system's input changed (a new held torque), the right-hand side at the point of the last
  /// rhs() call from that call's result `ydot`, updated in place without a new evaluation (for an input
  /// that enters affinely). @return false when the system cannot (the integrator then calls rhs()).
  virtual bool rhs_after_input_change(double* ydot) {
    (void)ydot;
    return false;
  }
};

using OdeStats = OdeCounters;

/// Outcome of a call.
struct OdeStatus {
  int flag{0};          ///< the SUNDIALS package's return value (>= 0 is success)
  std::string name;     ///< its flag name, e.g. CV_TOO_MUCH_WORK or ARK_TOO_MUCH_WORK
  std::string message;  ///< the package's own error message, if any
  bool ok() const { return flag >= 0; }
};

class OdeIntegrator {
 public:
  virtual ~OdeIntegrator() = default;
  /// (Re)starts the integration at (t0, y0): the right-hand side may have changed discontinuously.
  virtual OdeStatus reinit(double t0, const Vec& y0) = 0;
  /// The system's input changed at (t, y), the point the integrator reached; by default a restart.
  virtual OdeStatus input_changed(double t, const Vec& y) { return reinit(t, y); }
  /// Integrates towards tout without passing tstop (a discontinuity); on return t and y hold the
  /// reached time and state (interpolated when tout < tstop).
  virtual OdeStatus advance(double tout, double tstop, double& t, Vec& y) = 0;
  virtual OdeStats stats() const = 0;
};

}  // namespace flexarm::solvers
