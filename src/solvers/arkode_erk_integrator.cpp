#include "solvers/arkode_erk_integrator.hpp"

#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cstdlib>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "solvers/sundials_callbacks.hpp"

namespace flexarm::solvers {
namespace {

std::string flag_name(int flag) {
  char* s = ERKStepGetReturnFlagName(flag);
  std::string out = s ? s : fmt::format("ARKODE flag {}", flag);
  free(s);  // ERKStepGetReturnFlagName mallocs its result
  return out;
}

ARKODE_ERKTableID table_id(ErkTable t) {
  switch (t) {
    case ErkTable::kDormandPrince45: return ARKODE_DORMAND_PRINCE_7_4_5;
    case ErkTable::kFehlberg78: return ARKODE_FEHLBERG_13_7_8;
  }
  return ARKODE_DORMAND_PRINCE_7_4_5;
}

}  // namespace

bool ButcherTable::fsal() const {
  const int s = stages;
  return s > 0 && c(s - 1) == 1.0 && A.row(s - 1).head(s - 1).transpose() == b.head(s - 1) && b(s - 1) == 0.0;
}

ButcherTable erk_butcher_table(ErkTable t) {
  ARKodeButcherTable B = ARKodeButcherTable_LoadERK(table_id(t));
  if (!B || !B->d) throw InternalError("ARKodeButcherTable_LoadERK gave no embedded table");
  ButcherTable out;
  const int s = B->stages;
  out.stages = s;
  out.embedding_order = B->p;
  out.A.resize(s, s);
  out.b.resize(s);
  out.c.resize(s);
  out.e.resize(s);
  for (int i = 0; i < s; ++i) {
    for (int j = 0; j < s; ++j) out.A(i, j) = B->A[i][j];
    out.b(i) = B->b[i];
    out.c(i) = B->c[i];
    out.e(i) = B->b[i] - B->d[i];
  }
  ARKodeButcherTable_Free(B);
  if (!out.A.triangularView<Eigen::Upper>().toDenseMatrix().isZero(0.0))
    throw InternalError("an explicit Butcher table must be strictly lower triangular");
  return out;
}

struct ArkodeErkIntegrator::Impl {
  SUNContext ctx{nullptr};
  N_Vector y{nullptr};
  void* mem{nullptr};
  int n{0};
  long reinits{0};
  bool initialised{false};
  std::string last_error;
  ~Impl() {
    if (mem) ERKStepFree(&mem);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
  void check(int flag, const char* call) const {
    if (flag < 0) throw InternalError(fmt::format("{} failed: {} {}", call, flag_name(flag), last_error));
  }
};

ArkodeErkIntegrator::ArkodeErkIntegrator(OdeSystem& system, int n, const ErkOptions& options)
    : impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  I.n = n;
  if (SUNContext_Create(nullptr, &I.ctx) != 0) throw InternalError("SUNContext_Create failed");
  I.y = N_VNew_Serial(n, I.ctx);
  if (!I.y) throw InternalError("SUNDIALS allocation failed");
  N_VConst(0.0, I.y);
  I.mem = ERKStepCreate(rhs_trampoline, 0.0, I.y, I.ctx);
  if (!I.mem) throw InternalError("ERKStepCreate failed");
  I.check(ERKStepSetErrHandlerFn(I.mem, keep_error_message, &I.last_error), "ERKStepSetErrHandlerFn");
  I.check(ERKStepSetUserData(I.mem, &system), "ERKStepSetUserData");
  I.check(ERKStepSetTableNum(I.mem, table_id(options.table)), "ERKStepSetTableNum");
  I.check(ERKStepSStolerances(I.mem, options.rtol, options.atol), "ERKStepSStolerances");
  I.check(ERKStepSetMaxNumSteps(I.mem, options.max_steps), "ERKStepSetMaxNumSteps");
  I.check(ERKStepSetInterpolantDegree(I.mem, 3), "ERKStepSetInterpolantDegree");
}

ArkodeErkIntegrator::~ArkodeErkIntegrator() = default;

OdeStatus ArkodeErkIntegrator::reinit(double t0, const Vec& y0) {
  auto& I = *impl_;
  FLEXARM_CHECK(y0.size() == I.n, "state size mismatch");
  std::copy(y0.data(), y0.data() + I.n, N_VGetArrayPointer(I.y));
  I.last_error.clear();
  if (I.initialised) ++I.reinits;
  I.initialised = true;
  // A reset keeps the step size and the counters; the first stage is evaluated anew (no FSAL reuse of
  // the old right-hand side across the jump).
  const int flag = ERKStepReset(I.mem, t0, I.y);
  return {flag, flag_name(flag), I.last_error};
}

OdeStatus ArkodeErkIntegrator::advance(double tout, double tstop, double& t, Vec& y) {
  auto& I = *impl_;
  I.last_error.clear();
  int flag = ERKStepSetStopTime(I.mem, tstop);
  if (flag >= 0) flag = ERKStepEvolve(I.mem, tout, I.y, &t, ARK_NORMAL);
  y = Eigen::Map<const Vec>(N_VGetArrayPointer(I.y), I.n);
  return {flag, flag_name(flag), I.last_error};
}

OdeStats ArkodeErkIntegrator::stats() const {
  auto& I = *impl_;
  OdeStats s;
  ERKStepGetNumSteps(I.mem, &s.steps);
  ERKStepGetNumRhsEvals(I.mem, &s.rhs_evals);
  ERKStepGetNumErrTestFails(I.mem, &s.err_test_fails);
  s.reinits = I.reinits;
  return s;
}

}  // namespace flexarm::solvers
