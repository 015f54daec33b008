#pragma once
// Private: the callbacks both SUNDIALS adapters (cvode_integrator, arkode_erk_integrator) give their
// package: the right-hand side through OdeSystem (no exception crosses SUNDIALS' C frames) and an error
// handler that keeps the package's last message instead of printing it.
#include <nvector/nvector_serial.h>
#include <sundials/sundials_types.h>

#include <string>

#include <fmt/format.h>

#include "solvers/ode_integrator.hpp"

namespace flexarm::solvers {

inline int rhs_trampoline(realtype t, N_Vector y, N_Vector ydot, void* user) {
  try {
    return static_cast<OdeSystem*>(user)->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  } catch (...) {
    return -1;
  }
}

/// `data` is the std::string that receives "module:function: message".
inline void keep_error_message(int /*code*/, const char* module, const char* function, char* msg, void* data) {
  *static_cast<std::string*>(data) = fmt::format("{}:{}: {}", module ? module : "", function ? function : "",
                                                 msg ? msg : "");
}

}  // namespace flexarm::solvers
