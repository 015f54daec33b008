include(GoogleTest)

function(flexarm_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE flexarm_core GTest::gtest GTest::gtest_main flexarm_options nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FLEXARM_BINARY="$<TARGET_FILE:flexarm>"
    FLEXARM_SHARED_DATA_DEFAULT="${FLEXARM_SHARED_DATA}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

flexarm_test(beam_modes_test unit/beam_modes_test.cpp)
flexarm_test(arm_model_test unit/arm_model_test.cpp)
flexarm_test(simulator_test unit/simulator_test.cpp)
flexarm_test(problem_test unit/problem_test.cpp)
flexarm_test(learning_test unit/learning_test.cpp)
flexarm_test(learners_test unit/learners_test.cpp)
flexarm_test(control_test unit/control_test.cpp)
flexarm_test(riccati_test unit/riccati_test.cpp)
flexarm_test(identification_test unit/identification_test.cpp)
flexarm_test(optimizer_test unit/optimizer_test.cpp)
flexarm_test(tuning_test unit/tuning_test.cpp)
flexarm_test(greybox_test unit/greybox_test.cpp)
flexarm_test(modal_control_test unit/modal_control_test.cpp)
flexarm_test(cli_test regression/cli_test.cpp)
add_dependencies(cli_test flexarm)


# The Slurm recipe of docs/TUNING.md on a single-node Slurm started by the test itself (needs root,
# slurm-wlm and munge; skipped otherwise). `ctest -L slurm` runs it alone, `-LE slurm` leaves it out.
add_test(NAME slurm_array_merge
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_array_test.sh $<TARGET_FILE:flexarm> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_array_merge PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900)
