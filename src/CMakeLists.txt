# flexarm_core: model, simulation, control, io. Solver adapters (src/solvers) are private sources.
add_library(flexarm_core
  core/error.cpp
  core/quadrature.cpp
  model/beam_modes.cpp
  model/arm_model.cpp
  model/arm_dynamics.cpp
  control/trajectory.cpp
  control/controller.cpp
  control/computed_torque.cpp
  control/slotine_li.cpp
  control/actor_critic.cpp
  control/arm_lqr.cpp
  control/sensors.cpp
  control/state_estimator.cpp
  control/modal_lqr.cpp
  control/modal_rl.cpp
  core/stein.cpp
  learning/quadratic_critic.cpp
  learning/policy_iteration.cpp
  learning/regression.cpp
  learning/linear_plant.cpp
  learning/learners.cpp
  learning/transition_fit.cpp
  learning/learn_job.cpp
  simulation/metrics.cpp
  io/plots.cpp
  io/riccati_input.cpp
  io/learn_problem.cpp
  io/learn_output.cpp
  io/identify_output.cpp
  simulation/payload_schedule.cpp
  simulation/simulator.cpp
  simulation/error_dynamics.cpp
  solvers/cvode_integrator.cpp
  solvers/arkode_erk_integrator.cpp
  solvers/lapack.cpp
  riccati/riccati.cpp
  solvers/ipopt_lqr.cpp
  identification/subspace.cpp
  identification/modal_model.cpp
  identification/modal_job.cpp
  solvers/ceres_modal.cpp
  solvers/scaled_jacobian.cpp
  identification/greybox_model.cpp
  solvers/ceres_greybox.cpp
  identification/greybox_job.cpp
  solvers/nlopt_optimizer.cpp
  tuning/run_terms.cpp
  tuning/tune_job.cpp
  tuning/tune_evaluator.cpp
  tuning/tune_journal.cpp
  tuning/tune_search.cpp
  tuning/tune_output.cpp
  solvers/versions.cpp
  io/yaml_reader.cpp
  io/problem.cpp
  io/problem_keys.cpp
  io/problem_setup.cpp
  io/csv.cpp
  io/atomic_output.cpp
  io/process.cpp
  io/input_file.cpp
  io/interrupt_cleanup.cpp
  io/run_output.cpp
)
add_library(flexarm::core ALIAS flexarm_core)
target_include_directories(flexarm_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(flexarm_core
  PUBLIC Eigen3::Eigen fmt::fmt flexarm_options
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared
          PkgConfig::IPOPT NLopt::nlopt_cxx Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json
          ${FLEXARM_OPENBLAS})
target_compile_definitions(flexarm_core PRIVATE
  FLEXARM_VERSION="${PROJECT_VERSION}"
  FLEXARM_YAML_CPP_VERSION="${yaml-cpp_VERSION}"
  FLEXARM_NLOPT_VERSION="${NLopt_VERSION}")

add_executable(flexarm
  cli/main.cpp
  cli/cmd_model.cpp
  cli/cmd_simulate.cpp
  cli/cmd_riccati.cpp
  cli/cmd_learn.cpp
  cli/cmd_identify.cpp
  cli/cmd_tune.cpp
)
target_link_libraries(flexarm PRIVATE flexarm_core CLI11::CLI11 nlohmann_json::nlohmann_json flexarm_options Threads::Threads)
target_include_directories(flexarm PRIVATE ${PROJECT_SOURCE_DIR}/src)
set_target_properties(flexarm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_definitions(flexarm PRIVATE FLEXARM_VERSION="${PROJECT_VERSION}")
