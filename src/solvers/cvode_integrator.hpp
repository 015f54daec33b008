#pragma once
// Private adapter: CVODE (BDF or Adams, with Newton and a dense direct linear solver or with
// fixed-point iteration); every SUNDIALS return code is checked and reported by its CVODE flag name.
#include <memory>
#include <string>

#include "solvers/ode_integrator.hpp"

namespace flexarm::solvers {

struct CvodeOptions {
  bool bdf{true};           ///< BDF (stiff) or Adams–Moulton (non-stiff)
  bool fixed_point{false};  ///< fixed-point iteration instead of Newton with the dense solver (no Jacobian)
  bool warm_restart{true};  ///< after reinit(), start from the last step size instead of CVODE's estimate
  double rtol{1e-8};
  double atol{1e-10};
  long max_steps{1000000};  ///< per call to advance()
  double max_step{0.0};     ///< 0 = unlimited [s]
};

class CvodeIntegrator final : public OdeIntegrator {
 public:
  CvodeIntegrator(OdeSystem& system, int n, const CvodeOptions& options);
  ~CvodeIntegrator() override;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// (Re)starts the integration at (t0, y0): history and step size are reset.
  OdeStatus reinit(double t0, const Vec& y0) override;
  OdeStatus advance(double tout, double tstop, double& t, Vec& y) override;
  OdeStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::solvers
