#include "solvers/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "solvers/sundials_callbacks.hpp"

namespace flexarm::solvers {
namespace {

std::string flag_name(int flag) {
  char* s = CVodeGetReturnFlagName(flag);
  std::string out = s ? s : fmt::format("CVODE flag {}", flag);
  free(s);  // CVodeGetReturnFlagName mallocs its result
  return out;
}

int jac_trampoline(realtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  try {
    return static_cast<OdeSystem*>(user)->jacobian(t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J));
  } catch (...) {
    return -1;
  }
}

}  // namespace

struct CvodeIntegrator::Impl {
  SUNContext ctx{nullptr};
  N_Vector y{nullptr};
  SUNMatrix A{nullptr};
  SUNLinearSolver LS{nullptr};
  SUNNonlinearSolver NLS{nullptr};  // fixed point (else CVODE's default Newton)
  void* mem{nullptr};
  int n{0};
  bool initialised{false};
  long reinits{0};
  OdeStats done;  // counters of the segments before the last CVodeReInit (which resets them)
  std::string last_error;
  OdeSystem* system{nullptr};
  CvodeOptions opt;

  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (NLS) SUNNonlinSolFree(NLS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
  // Setup failures are bugs or resource exhaustion, not user input: report loudly.
  void check(int flag, const char* call) const {
    if (flag < 0) throw InternalError(fmt::format("{} failed: {} {}", call, flag_name(flag), last_error));
  }
};

CvodeIntegrator::CvodeIntegrator(OdeSystem& system, int n, const CvodeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  I.n = n;
  I.system = &system;
  I.opt = options;
  if (SUNContext_Create(nullptr, &I.ctx) != 0) throw InternalError("SUNContext_Create failed");
  I.y = N_VNew_Serial(n, I.ctx);
  I.A = SUNDenseMatrix(n, n, I.ctx);
  I.LS = SUNLinSol_Dense(I.y, I.A, I.ctx);
  I.mem = CVodeCreate(options.bdf ? CV_BDF : CV_ADAMS, I.ctx);
  if (!I.y || !I.A || !I.LS || !I.mem) throw InternalError("SUNDIALS allocation failed");
  N_VConst(0.0, I.y);
  I.check(CVodeSetErrHandlerFn(I.mem, keep_error_message, &I.last_error), "CVodeSetErrHandlerFn");
  I.check(CVodeInit(I.mem, rhs_trampoline, 0.0, I.y), "CVodeInit");
  I.check(CVodeSetUserData(I.mem, &system), "CVodeSetUserData");
  I.check(CVodeSStolerances(I.mem, options.rtol, options.atol), "CVodeSStolerances");
  if (options.fixed_point) {
    // Functional iteration: no Jacobian, no linear solve (CVODE cuts the step where it does not converge).
    I.NLS = SUNNonlinSol_FixedPoint(I.y, 0, I.ctx);
    if (!I.NLS) throw InternalError("SUNNonlinSol_FixedPoint failed");
    I.check(CVodeSetNonlinearSolver(I.mem, I.NLS), "CVodeSetNonlinearSolver");
  } else {
    I.check(CVodeSetLinearSolver(I.mem, I.LS, I.A), "CVodeSetLinearSolver");
    if (system.has_jacobian()) I.check(CVodeSetJacFn(I.mem, jac_trampoline), "CVodeSetJacFn");
  }
  I.check(CVodeSetMaxNumSteps(I.mem, options.max_steps), "CVodeSetMaxNumSteps");
  if (options.max_step > 0) I.check(CVodeSetMaxStep(I.mem, options.max_step), "CVodeSetMaxStep");
}

CvodeIntegrator::~CvodeIntegrator() = default;

OdeStatus CvodeIntegrator::reinit(double t0, const Vec& y0) {
  auto& I = *impl_;
  FLEXARM_CHECK(y0.size() == I.n, "state size mismatch");
  std::copy(y0.data(), y0.data() + I.n, N_VGetArrayPointer(I.y));
  I.last_error.clear();
  double h_last = 0.0;
  if (I.initialised) {
    I.done = stats();
    ++I.reinits;
    CVodeGetLastStep(I.mem, &h_last);
  }
  int flag = CVodeReInit(I.mem, t0, I.y);
  // A restart at a sample is a restart at order 1: half the last step is a safe first try and saves
  // CVODE's initial-step estimation (its error test still guards the choice).
  if (flag >= 0 && I.opt.warm_restart) flag = CVodeSetInitStep(I.mem, 0.5 * h_last);
  I.initialised = true;
  return {flag, flag_name(flag), I.last_error};
}

OdeStatus CvodeIntegrator::advance(double tout, double tstop, double& t, Vec& y) {
  auto& I = *impl_;
  I.last_error.clear();
  int flag = CVodeSetStopTime(I.mem, tstop);
  if (flag >= 0) flag = CVode(I.mem, tout, I.y, &t, CV_NORMAL);
  const double* p = N_VGetArrayPointer(I.y);
  y = Eigen::Map<const Vec>(p, I.n);
  return {flag, flag_name(flag), I.last_error};
}

OdeStats CvodeIntegrator::stats() const {
  auto& I = *impl_;
  OdeStats s;
  if (!I.initialised) return s;
  CVodeGetNumSteps(I.mem, &s.steps);
  CVodeGetNumRhsEvals(I.mem, &s.rhs_evals);
  CVodeGetNumLinRhsEvals(I.mem, &s.rhs_evals_jacobian);
  CVodeGetNumJacEvals(I.mem, &s.jac_evals);
  CVodeGetNumLinSolvSetups(I.mem, &s.lin_setups);
  CVodeGetNumNonlinSolvIters(I.mem, &s.nonlin_iters);
  CVodeGetNumNonlinSolvConvFails(I.mem, &s.nonlin_conv_fails);
  CVodeGetNumErrTestFails(I.mem, &s.err_test_fails);
  s.steps += I.done.steps;
  s.rhs_evals += I.done.rhs_evals;
  s.rhs_evals_jacobian += I.done.rhs_evals_jacobian;
  s.jac_evals += I.done.jac_evals;
  s.lin_setups += I.done.lin_setups;
  s.nonlin_iters += I.done.nonlin_iters;
  s.nonlin_conv_fails += I.done.nonlin_conv_fails;
  s.err_test_fails += I.done.err_test_fails;
  s.reinits = I.reinits;
  return s;
}

}  // namespace flexarm::solvers
