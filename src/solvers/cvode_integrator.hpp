#pragma once
// Private adapter: the only place that includes SUNDIALS headers. BDF or Adams, with Newton and a
// dense direct linear solver or with fixed-point iteration; every SUNDIALS return code is checked and reported by its CVODE flag name.
#include <memory>
#include <string>

#include "flexarm/core/types.hpp"

namespace flexarm::solvers {

/// The ODE y' = f(t, y) seen by the integrator.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// @return 0 on success, > 0 for a recoverable failure (CVODE retries with a smaller step), < 0 fatal.
  virtual int rhs(double t, const double* y, double* ydot) = 0;
  /// Dense Jacobian df/dy, column-major n x n. Only called when has_jacobian().
  virtual int jacobian(double t, const double* y, double* J) = 0;
  virtual bool has_jacobian() const = 0;
};

struct CvodeOptions {
  bool bdf{true};           ///< BDF (stiff) or Adams–Moulton (non-stiff)
  bool fixed_point{false};  ///< fixed-point iteration instead of Newton with the dense solver (no Jacobian)
  bool warm_restart{true};  ///< after reinit(), start from the last step size instead of CVODE's estimate
  double rtol{1e-8};
  double atol{1e-10};
  long max_steps{1000000};  ///< per call to advance()
  double max_step{0.0};     ///< 0 = unlimited [s]
};

struct CvodeStats {
  long steps{0}, rhs_evals{0}, rhs_evals_jacobian{0}, jac_evals{0}, lin_setups{0}, nonlin_iters{0},
      nonlin_conv_fails{0}, err_test_fails{0}, reinits{0};
};

/// Outcome of a call.
struct CvodeStatus {
  int flag{0};          ///< CVODE's return value (>= 0 is success)
  std::string name;     ///< CVODE's flag name, e.g. CV_TOO_MUCH_WORK
  std::string message;  ///< CVODE's own error message, if any
  bool ok() const { return flag >= 0; }
};

class CvodeIntegrator {
 public:
  CvodeIntegrator(OdeSystem& system, int n, const CvodeOptions& options);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// (Re)starts the integration at (t0, y0): history and step size are reset.
  CvodeStatus reinit(double t0, const Vec& y0);
  /// Integrates towards tout without passing tstop (a discontinuity); on return t and y hold the
  /// reached time and state (interpolated when tout < tstop).
  CvodeStatus advance(double tout, double tstop, double& t, Vec& y);
  CvodeStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::solvers
