#pragma once
/// @file What an ODE integration did, counted the same way by every integrator (SUNDIALS' CVODE and
/// ARKODE, flexarm's per-hold Runge–Kutta loop) and reported in a simulation's result.

namespace flexarm {

struct OdeCounters {
  long steps{0}, rhs_evals{0}, rhs_evals_jacobian{0}, jac_evals{0}, lin_setups{0}, nonlin_iters{0},
      nonlin_conv_fails{0}, err_test_fails{0}, reinits{0}, input_updates{0};
};

}  // namespace flexarm
