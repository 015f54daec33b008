# One library per area, linked along docs/ARCHITECTURE.md's graph (cmake/flexarm_area.cmake enforces
# it at compile time). The solver adapters of src/solvers are private sources of the area whose interface
# they implement; the two shared by several areas (ODE integrators, LAPACK) are internal targets.
include(${PROJECT_SOURCE_DIR}/cmake/flexarm_area.cmake)

flexarm_area(core
  SOURCES core/error.cpp core/dd_matrix.cpp core/quadrature.cpp core/spd_factor.cpp core/zoh.cpp
  PUBLIC Eigen3::Eigen fmt::fmt Threads::Threads)
target_compile_features(flexarm_core PUBLIC cxx_std_20)

flexarm_area(lapack  # internal adapter: ordered Schur/QZ, dtrsyl (OpenBLAS)
  SOURCES solvers/lapack.cpp
  SHARED_HEADERS solvers/lapack.hpp
  PUBLIC flexarm_core PRIVATE ${FLEXARM_OPENBLAS})

flexarm_area(ode  # internal adapter: ARKODE ERK, CVODE and the per-hold RK loop behind solvers/ode_integrator.hpp
  SOURCES solvers/arkode_erk_integrator.cpp solvers/cvode_integrator.cpp solvers/hold_rk_integrator.cpp
  SHARED_HEADERS solvers/ode_integrator.hpp solvers/arkode_erk_integrator.hpp solvers/cvode_integrator.hpp
                 solvers/hold_rk_integrator.hpp
  PRIVATE_HEADERS solvers/sundials_callbacks.hpp
  PUBLIC flexarm_core
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)

flexarm_area(model
  SOURCES model/beam_modes.cpp model/arm_model.cpp model/arm_dynamics.cpp model/payload_schedule.cpp
  PUBLIC flexarm_core)

flexarm_area(analysis  # linear systems: poles, zeros, PBH, frequency response, loop margins
  SOURCES analysis/linear_system.cpp analysis/loop_margins.cpp
  PUBLIC flexarm_core)

flexarm_area(riccati
  SOURCES riccati/riccati.cpp riccati/direct_solvers.cpp riccati/certification.cpp riccati/stabilizing_gain.cpp
          riccati/diagnostics.cpp riccati/matrix_equations.cpp riccati/residual.cpp solvers/ipopt_lqr.cpp
  PRIVATE_HEADERS riccati/riccati_internal.hpp
  PUBLIC flexarm_core
  PRIVATE flexarm_lapack PkgConfig::IPOPT)

flexarm_area(learning
  SOURCES learning/quadratic_critic.cpp learning/policy_iteration.cpp learning/regression.cpp
          learning/linear_plant.cpp learning/learners.cpp learning/transition_fit.cpp learning/learn_job.cpp
  PUBLIC flexarm_riccati
  PRIVATE flexarm_ode)

flexarm_area(control
  SOURCES control/trajectory.cpp control/controller.cpp control/computed_torque.cpp control/slotine_li.cpp
          control/actor_critic.cpp control/arm_lqr.cpp control/sensors.cpp control/state_estimator.cpp
          control/modal_lqr.cpp control/modal_rl.cpp control/payload_estimator.cpp
  PUBLIC flexarm_model flexarm_learning)

flexarm_area(simulation
  SOURCES simulation/simulator.cpp simulation/metrics.cpp simulation/error_dynamics.cpp simulation/sampled_loop.cpp
  PUBLIC flexarm_control
  PRIVATE flexarm_ode)

flexarm_area(io
  SOURCES io/yaml_reader.cpp io/problem.cpp io/problem_keys.cpp io/problem_setup.cpp io/csv.cpp
          io/atomic_output.cpp io/output_lock.cpp io/process.cpp io/input_file.cpp io/interrupt_cleanup.cpp io/run_output.cpp
          io/plots.cpp io/script_string.cpp io/riccati_input.cpp io/learn_problem.cpp io/learn_output.cpp solvers/versions.cpp
          io/controller_registry.cpp io/controllers/pd.cpp io/controllers/ct_pid.cpp io/controllers/adaptive.cpp
          io/controllers/rl.cpp io/controllers/lqr.cpp io/controllers/rl_modal.cpp
  PRIVATE_HEADERS io/controller_support.hpp
  PUBLIC flexarm_simulation yaml-cpp nlohmann_json::nlohmann_json
  # versions.cpp reads the version macros of every library (headers only)
  PRIVATE $<BUILD_INTERFACE:CLI11::CLI11> $<BUILD_INTERFACE:Ceres::ceres> $<BUILD_INTERFACE:PkgConfig::IPOPT>
          $<BUILD_INTERFACE:SUNDIALS::cvode_shared>)
target_compile_definitions(flexarm_io PRIVATE
  FLEXARM_VERSION="${PROJECT_VERSION}"
  FLEXARM_YAML_CPP_VERSION="${yaml-cpp_VERSION}"
  FLEXARM_NLOPT_VERSION="${NLOPT_VERSION}")

flexarm_area(identification
  SOURCES identification/subspace.cpp identification/modal_model.cpp identification/modal_job.cpp
          identification/greybox_model.cpp identification/greybox_job.cpp identification/identify_output.cpp
          solvers/ceres_modal.cpp solvers/ceres_greybox.cpp solvers/scaled_jacobian.cpp
  PRIVATE_HEADERS solvers/scaled_jacobian.hpp solvers/ceres_solve.hpp
  PUBLIC flexarm_io
  PRIVATE Ceres::ceres)  # without ATLAS: cmake/flexarm_ceres_blas.cmake

flexarm_area(tuning
  SOURCES tuning/run_terms.cpp tuning/tune_job.cpp tuning/tune_evaluator.cpp tuning/tune_journal.cpp
          tuning/tune_search.cpp tuning/tune_output.cpp solvers/nlopt_optimizer.cpp
  PUBLIC flexarm_io
  PRIVATE PkgConfig::NLOPT)

# The umbrella: everything a consumer of the installed package links with flexarm::flexarm.
add_library(flexarm_flexarm INTERFACE)
add_library(flexarm::flexarm ALIAS flexarm_flexarm)
set_target_properties(flexarm_flexarm PROPERTIES EXPORT_NAME flexarm)
target_link_libraries(flexarm_flexarm INTERFACE flexarm_identification flexarm_tuning flexarm_analysis)

add_executable(flexarm
  cli/main.cpp
  cli/cmd_model.cpp
  cli/cmd_simulate.cpp
  cli/cmd_riccati.cpp
  cli/cmd_learn.cpp
  cli/cmd_identify.cpp
  cli/cmd_tune.cpp
  cli/cmd_linearize.cpp
  cli/problem_options.cpp
)
target_link_libraries(flexarm PRIVATE flexarm::flexarm CLI11::CLI11 flexarm_options)
_flexarm_link_header(${FLEXARM_INCLUDE_ROOTS}/private/cli src/cli/commands.hpp)
_flexarm_link_header(${FLEXARM_INCLUDE_ROOTS}/private/cli src/cli/problem_options.hpp)
target_include_directories(flexarm PRIVATE ${FLEXARM_INCLUDE_ROOTS}/private/cli/src)
set_target_properties(flexarm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_definitions(flexarm PRIVATE FLEXARM_VERSION="${PROJECT_VERSION}")
