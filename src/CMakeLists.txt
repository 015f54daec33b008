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
  SOURCES analysis/linear_system.cpp analysis/loop_margins.cpp analysis/frf.cpp analysis/feedback_loop.cpp
  PUBLIC flexarm_core)

flexarm_area(simulation  # the controller interface, references, the ZOH closed loop, metrics, the sampled loop
  SOURCES simulation/controller.cpp simulation/trajectory.cpp simulation/simulator.cpp simulation/metrics.cpp
          simulation/sampled_loop.cpp simulation/excitation.cpp
  PUBLIC flexarm_model
  PRIVATE flexarm_ode)

flexarm_area(riccati
  SOURCES riccati/riccati.cpp riccati/direct_solvers.cpp riccati/certification.cpp riccati/stabilizing_gain.cpp
          riccati/diagnostics.cpp riccati/matrix_equations.cpp riccati/residual.cpp solvers/ipopt_lqr.cpp
  PRIVATE_HEADERS riccati/riccati_internal.hpp
  PUBLIC flexarm_core
  PRIVATE flexarm_lapack PkgConfig::IPOPT)

flexarm_area(learning
  SOURCES learning/quadratic_critic.cpp learning/policy_iteration.cpp learning/regression.cpp
          learning/linear_plant.cpp learning/learners.cpp learning/transition_fit.cpp learning/q_critic.cpp learning/learn_job.cpp
  PUBLIC flexarm_riccati
  PRIVATE flexarm_ode)

flexarm_area(control
  SOURCES control/joint_pd.cpp control/computed_torque.cpp control/slotine_li.cpp
          control/actor_critic.cpp control/arm_lqr.cpp control/sensors.cpp control/state_estimator.cpp
          control/statespace_controller.cpp
          control/modal_lqr.cpp control/modal_rl.cpp control/payload_estimator.cpp control/error_dynamics.cpp
  PUBLIC flexarm_simulation flexarm_learning)

# ---- the numerical areas above: no file format, no YAML or JSON ----

flexarm_area(identification  # subspace, modal and grey-box fits (Ceres), their checks and validation
  SOURCES identification/subspace.cpp identification/modal_model.cpp identification/modal_job.cpp
          identification/greybox_model.cpp identification/greybox_job.cpp
          solvers/ceres_modal.cpp solvers/ceres_greybox.cpp solvers/scaled_jacobian.cpp
  PRIVATE_HEADERS solvers/scaled_jacobian.hpp solvers/ceres_solve.hpp
  PUBLIC flexarm_model
  PRIVATE Ceres::ceres)  # without ATLAS: cmake/flexarm_ceres_blas.cmake

flexarm_area(tuning  # bound-constrained black-box minimisation (NLopt)
  SOURCES solvers/nlopt_optimizer.cpp
  PUBLIC flexarm_core
  PRIVATE PkgConfig::NLOPT)

# ---- file plumbing: knows files and formats, no arm ----

flexarm_area(io  # atomic output, locks, input files, interrupts, processes, CSV, JSON, YAML, gnuplot, versions
  SOURCES io/yaml_reader.cpp io/csv.cpp io/atomic_output.cpp io/output_lock.cpp io/process.cpp io/input_file.cpp
          io/interrupt_cleanup.cpp io/gnuplot.cpp io/script_string.cpp solvers/versions.cpp
  PUBLIC flexarm_core yaml-cpp nlohmann_json::nlohmann_json
  # versions.cpp reads the version macros of every library (headers only)
  PRIVATE $<BUILD_INTERFACE:CLI11::CLI11> $<BUILD_INTERFACE:Ceres::ceres> $<BUILD_INTERFACE:PkgConfig::IPOPT>
          $<BUILD_INTERFACE:SUNDIALS::cvode_shared>)
target_compile_definitions(flexarm_io PRIVATE
  FLEXARM_VERSION="${PROJECT_VERSION}"
  FLEXARM_YAML_CPP_VERSION="${yaml-cpp_VERSION}"
  FLEXARM_NLOPT_VERSION="${NLOPT_VERSION}")

# ---- the job layer: the problem schema, then one job target per area (its readers, writers, job) ----

flexarm_area(schema  # the problem file: schema, keys, setup, the controller registry, a run's outputs
  SOURCES schema/problem.cpp schema/problem_keys.cpp schema/problem_setup.cpp schema/run_output.cpp
          schema/run_plots.cpp schema/controller_registry.cpp schema/controllers/pd.cpp schema/controllers/statespace.cpp schema/controllers/ct_pid.cpp
          schema/controllers/adaptive.cpp schema/controllers/rl.cpp schema/controllers/lqr.cpp
          schema/controllers/rl_modal.cpp
  PRIVATE_HEADERS schema/controller_support.hpp
  PUBLIC flexarm_io flexarm_control)

flexarm_area(riccati_job  # Riccati problems in JSON/YAML
  SOURCES riccati_job/riccati_input.cpp
  PUBLIC flexarm_io flexarm_riccati)

flexarm_area(learning_job  # learning problems (files, or an arm problem's plant) and the learn run's files
  SOURCES learning_job/learn_problem.cpp learning_job/learn_output.cpp learning_job/learn_run.cpp
  PUBLIC flexarm_schema)

flexarm_area(identification_job  # identify's files and the identified problem
  SOURCES identification_job/identify_output.cpp
  PUBLIC flexarm_schema flexarm_identification)

flexarm_area(tuning_job  # the tuning job file, its evaluations over scenarios, search, journal, result files
  SOURCES tuning_job/run_terms.cpp tuning_job/tune_job.cpp tuning_job/tune_evaluator.cpp tuning_job/tune_journal.cpp
          tuning_job/tune_search.cpp tuning_job/tune_output.cpp tuning_job/tune_run.cpp
  PUBLIC flexarm_schema flexarm_tuning)

flexarm_area(simulation_job  # simulate / run: the controllers of a problem (or a torque profile) simulated
  SOURCES simulation_job/simulate_job.cpp
  PUBLIC flexarm_schema)

flexarm_area(linearize_job  # the arm's linear model and its analysis (poles, zeros, PBH, Bode, loop margins)
  SOURCES linearize_job/linearize_job.cpp linearize_job/linearize_output.cpp linearize_job/frf_job.cpp
  PUBLIC flexarm_schema flexarm_analysis)

# The umbrella: everything a consumer of the installed package links with flexarm::flexarm.
add_library(flexarm_flexarm INTERFACE)
add_library(flexarm::flexarm ALIAS flexarm_flexarm)
set_target_properties(flexarm_flexarm PROPERTIES EXPORT_NAME flexarm)
target_link_libraries(flexarm_flexarm INTERFACE flexarm_identification_job flexarm_tuning_job flexarm_learning_job
                      flexarm_riccati_job flexarm_linearize_job flexarm_simulation_job)

add_executable(flexarm
  cli/main.cpp
  cli/cmd_model.cpp
  cli/cmd_simulate.cpp
  cli/cmd_riccati.cpp
  cli/cmd_learn.cpp
  cli/cmd_identify.cpp
  cli/cmd_frf.cpp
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
