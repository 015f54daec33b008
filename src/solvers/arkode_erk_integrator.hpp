#pragma once
// Private adapter: ARKODE's ERKStep (explicit embedded Runge–Kutta pairs with adaptive steps, Hermite
// dense output). Made for the zero-order-hold loop: one-step methods keep no history, so a torque
// jump at a sample costs a reset (the first stage at the new torque), not an order-1 restart.
#include <memory>

#include "solvers/ode_integrator.hpp"

namespace flexarm::solvers {

/// ARKODE's Verner 8_5_6 is left out: on the arm it behaved as an order-4 method (steps ∝ rtol^-0.23)
/// with errors above its tolerance (docs/MODEL.md, "Simulation cost").
enum class ErkTable { kDormandPrince45, kFehlberg78 };

struct ErkOptions {
  ErkTable table{ErkTable::kDormandPrince45};
  double rtol{1e-8};
  double atol{1e-10};
  long max_steps{1000000};  ///< per call to advance()
};

/// A Butcher table: stages s, embedding order p, A (s x s, strictly lower), b, c and the error weights
/// e = b − d (d: the embedding's weights).
struct ButcherTable {
  int stages{0}, embedding_order{0};
  Mat A;
  Vec b, c, e;
  /// The last stage is evaluated at the step's solution (a_s = b, c_s = 1): first-same-as-last.
  bool fsal() const;
};

/// ARKODE's table of that pair.
ButcherTable erk_butcher_table(ErkTable table);

class ArkodeErkIntegrator final : public OdeIntegrator {
 public:
  ArkodeErkIntegrator(OdeSystem& system, int n, const ErkOptions& options);
  ~ArkodeErkIntegrator() override;
  ArkodeErkIntegrator(const ArkodeErkIntegrator&) = delete;
  ArkodeErkIntegrator& operator=(const ArkodeErkIntegrator&) = delete;

  /// Resets ARKODE at (t0, y0), keeping its step size (ERKStepReset).
  OdeStatus reinit(double t0, const Vec& y0) override;
  OdeStatus advance(double tout, double tstop, double& t, Vec& y) override;
  OdeStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::solvers
