include(GoogleTest)

# flexarm_test(<name> LABEL <unit|cli> LINKS <flexarm targets> SOURCES ... [SLOW gtest-patterns...])
# A unit test links only the areas it tests (LINKS), so that it compiles against the tree it tests; the
# CLI tests link the umbrella.
# Every discovered test carries one label, <LABEL>-slow for those matching SLOW (above ~2.5 s on the
# 2-core machine), <LABEL>-fast for the others (gtest_discover_tests of CMake 3.25 cannot give a
# discovered test two labels). ctest's -L is a regular expression: `-L unit`, `-L cli`, `-L fast`,
# `-LE slow`; `ctest --preset fast` runs the fast ones (under a minute).
function(flexarm_test name)
  cmake_parse_arguments(PARSE_ARGV 1 T "" "LABEL" "LINKS;SOURCES;SLOW")
  if(NOT T_LINKS)
    message(FATAL_ERROR "flexarm_test(${name}): name the targets it links (LINKS)")
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LINKS} GTest::gtest GTest::gtest_main flexarm_options)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FLEXARM_BINARY="$<TARGET_FILE:flexarm>"
    FLEXARM_SHARED_DATA_DEFAULT="${FLEXARM_SHARED_DATA}")
  if(T_SLOW)
    list(JOIN T_SLOW ":" slow)
    gtest_discover_tests(${name} TEST_FILTER "${slow}" DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 600 LABELS ${T_LABEL}-slow)
    gtest_discover_tests(${name} TEST_FILTER "-${slow}" DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 600 LABELS ${T_LABEL}-fast)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${T_LABEL}-fast)
  endif()
endfunction()

flexarm_test(beam_modes_test LABEL unit LINKS flexarm::model SOURCES unit/beam_modes_test.cpp)
flexarm_test(arm_model_test LABEL unit LINKS flexarm::model SOURCES unit/arm_model_test.cpp)
flexarm_test(simulator_test LABEL unit LINKS flexarm::control SOURCES unit/simulator_test.cpp)
target_link_libraries(simulator_test PRIVATE flexarm_ode)  # the per-hold integrator on known answers
flexarm_test(problem_test LABEL unit LINKS flexarm::schema SOURCES unit/problem_test.cpp)
flexarm_test(bad_input_test LABEL unit LINKS flexarm::learning_job flexarm::riccati_job SOURCES unit/bad_input_test.cpp)
flexarm_test(analysis_test LABEL unit LINKS flexarm::analysis flexarm::schema SOURCES unit/analysis_test.cpp)
flexarm_test(linearize_job_test LABEL unit LINKS flexarm::linearize_job SOURCES unit/linearize_job_test.cpp)
flexarm_test(experiment_test LABEL unit LINKS flexarm::analysis flexarm::simulation SOURCES unit/experiment_test.cpp)
flexarm_test(statespace_test LABEL unit LINKS flexarm::linearize_job SOURCES unit/statespace_test.cpp)
flexarm_test(script_string_test LABEL unit LINKS flexarm::io SOURCES unit/script_string_test.cpp)
flexarm_test(output_test LABEL unit LINKS flexarm::io SOURCES unit/output_test.cpp)
flexarm_test(learning_test LABEL unit LINKS flexarm::learning SOURCES unit/learning_test.cpp)
flexarm_test(learners_test LABEL unit LINKS flexarm::learning_job SOURCES unit/learners_test.cpp)
flexarm_test(control_test LABEL unit LINKS flexarm::schema SOURCES unit/control_test.cpp)
flexarm_test(riccati_test LABEL unit LINKS flexarm::riccati_job flexarm::learning SOURCES unit/riccati_test.cpp unit/dd_matrix_test.cpp
             SLOW RiccatiIpopt.GainFormAgreesWithTheDirectSolutionOrSaysWhy
                  Riccati.ALargeCareTheMethodsCannotSolveIsANumericalFailureNotANonExistence)
flexarm_test(identification_test LABEL unit LINKS flexarm::identification flexarm::schema SOURCES unit/identification_test.cpp)
flexarm_test(optimizer_test LABEL unit LINKS flexarm::tuning SOURCES unit/optimizer_test.cpp)
flexarm_test(tuning_test LABEL unit LINKS flexarm::tuning_job SOURCES unit/tuning_test.cpp
             SLOW TuneSearch.GlobalSearchFindsTheRiccatiGain TuneSearch.LocalSearchFindsTheRiccatiGain
                  TuneSearch.ReplayingPartOfTheJournalRetracesTheSameSearch)
flexarm_test(greybox_test LABEL unit LINKS flexarm::identification flexarm::schema SOURCES unit/greybox_test.cpp
             SLOW GreyBoxFit.RecoversStiffnessDampingAndPayloadFromANoisyRecord GreyBoxFit.SchurSolversReachTheDenseOptimum
                  Issue15/GreyBoxAccuracy.*)
flexarm_test(modal_control_test LABEL unit LINKS flexarm::schema SOURCES unit/modal_control_test.cpp)
flexarm_test(payload_estimator_test LABEL unit LINKS flexarm::schema SOURCES unit/payload_estimator_test.cpp)
flexarm_test(cli_test LABEL cli LINKS flexarm::flexarm SOURCES regression/cli_test.cpp
             SLOW Cli.TuneResumedAfterKillNineEndsWhereTheUninterruptedRunEnds Cli.IdentifyGreyBoxRecoversTheArmThatMadeTheLog
                  Cli.IdentifyGreyBoxSaysWhyAFitIsNotToBeTrusted
                  Cli.TheEngineersLoopIdentifiesRetunesAndVerifiesOnTheTrueArm
                  Cli.TuneShardsRunWithXargsAndMergedEqualTheSingleRun Cli.AnInterruptedRunLeavesNothingAndStopsItsGnuplots
                  Cli.TuneJsonHasTheDocumentedKeysAndTheRunDirectoryIsComplete
                  Cli.AFullDiskIsAnErrorThatLeavesNothingOrAResumableJournal)
add_dependencies(cli_test flexarm)
flexarm_test(hostile_input_test LABEL cli LINKS flexarm::flexarm SOURCES regression/hostile_input_test.cpp)
flexarm_test(experiment_cli_test LABEL cli LINKS flexarm::io SOURCES regression/experiment_cli_test.cpp)
add_dependencies(hostile_input_test flexarm)


# The Python module (docs/PYTHON.md) with Debian's python3 and pytest: every function, against the CLI.
if(FLEXARM_BUILD_PYTHON)
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS cli-slow TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FLEXARM_BINARY=$<TARGET_FILE:flexarm>;FLEXARM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_test(NAME python_example COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/engineer_loop.py)
  set_tests_properties(python_example PROPERTIES LABELS cli-fast TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
endif()

# The Slurm recipe of docs/TUNING.md on a single-node Slurm started by the test itself (needs root,
# slurm-wlm and munge; skipped otherwise). `ctest -L slurm` runs it alone, `-LE slurm` leaves it out.
add_test(NAME slurm_array_merge
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_array_test.sh $<TARGET_FILE:flexarm> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_array_merge PROPERTIES LABELS "cli-slow;slurm" SKIP_RETURN_CODE 77 TIMEOUT 900)

# The installed package used by a project of its own (find_package(flexarm), flexarm::flexarm).
add_test(NAME install_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS cli-slow TIMEOUT 600)

# libFuzzer on the readers (tests/fuzz/README.md): the harnesses built with clang, ASan and UBSan against
# the installed package, the regression corpus replayed, then FLEXARM_FUZZ_SECONDS per harness from the
# committed seeds (skipped, 77, without clang's libFuzzer). `ctest -L fuzz` runs it alone.
set(FLEXARM_FUZZ_SECONDS 5 CACHE STRING "Seconds of fuzzing per harness in the test suite (tests/fuzz)")
add_test(NAME fuzz_readers
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${FLEXARM_FUZZ_SECONDS})
# COST: started first, so that its build overlaps the other tests (ctest runs the costliest first).
set_tests_properties(fuzz_readers PROPERTIES LABELS "cli-slow;fuzz" SKIP_RETURN_CODE 77 TIMEOUT 1200 COST 10000)

# The dependency tree of docs/ARCHITECTURE.md, enforced three ways. (1) With the include directories
# an area's target really has (its own root and those of what it links, transitively), a header of an
# area it must not depend on is not found: one test per forbidden edge. (2) Every public header compiles
# on its own with its area's include directories. (3) The installed package's link closure
# (tests/architecture/link_closure.cmake).
set(_forbidden_edges
  "core|flexarm/model/arm_model.hpp"
  "model|flexarm/tuning/optimizer.hpp" "model|flexarm/simulation/simulator.hpp"
  "analysis|flexarm/model/arm_model.hpp"
  "riccati|flexarm/learning/learners.hpp" "riccati|flexarm/io/json.hpp"
  "learning|flexarm/control/modal_lqr.hpp" "learning|flexarm/simulation/simulator.hpp" "learning|flexarm/io/csv.hpp"
  "simulation|flexarm/control/modal_lqr.hpp" "simulation|flexarm/learning/learners.hpp"
  "simulation|flexarm/riccati/riccati.hpp" "simulation|flexarm/io/csv.hpp" "simulation|flexarm/schema/problem.hpp"
  "control|flexarm/io/csv.hpp" "control|flexarm/schema/problem.hpp"
  "identification|flexarm/io/csv.hpp" "identification|flexarm/schema/problem.hpp"
  "identification|flexarm/simulation/simulator.hpp"
  "tuning|flexarm/io/csv.hpp" "tuning|flexarm/model/arm_model.hpp" "tuning|flexarm/schema/problem.hpp"
  "io|flexarm/model/arm_model.hpp" "io|flexarm/schema/problem.hpp"
  "schema|flexarm/tuning_job/tune_job.hpp" "schema|flexarm/identification/greybox_fit.hpp")
foreach(edge IN LISTS _forbidden_edges)
  string(REPLACE "|" ";" edge "${edge}")
  list(GET edge 0 area)
  list(GET edge 1 header)
  string(MAKE_C_IDENTIFIER "${area}_includes_${header}" id)
  add_test(NAME architecture_${id}
           COMMAND ${CMAKE_COMMAND} -DCOMMANDS=${PROJECT_BINARY_DIR}/compile_commands.json
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DAREA=${area} -DHEADER=${header}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/architecture/${id}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/architecture/area_compile.cmake)
  set_tests_properties(architecture_${id} PROPERTIES LABELS unit-fast
                       PASS_REGULAR_EXPRESSION "${header}: No such file or directory")
endforeach()
get_property(_areas GLOBAL PROPERTY FLEXARM_AREAS)
foreach(t IN LISTS _areas)
  string(REGEX REPLACE "^flexarm_" "" area ${t})
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/include/flexarm/${area})
    continue()
  endif()
  add_test(NAME architecture_headers_${area}
           COMMAND ${CMAKE_COMMAND} -DCOMMANDS=${PROJECT_BINARY_DIR}/compile_commands.json
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DAREA=${area}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/architecture/headers_${area}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/architecture/area_compile.cmake)
  set_tests_properties(architecture_headers_${area} PROPERTIES LABELS unit-slow TIMEOUT 600)
endforeach()
add_test(NAME architecture_link_closure
         COMMAND bash -c "rm -rf \"$1\" && cmake --install \"$2\" --prefix \"$1\" > /dev/null && cmake -DTARGETS=\"$1/${CMAKE_INSTALL_LIBDIR}/cmake/flexarm/flexarmTargets.cmake\" -P \"$3\""
                 _ ${CMAKE_CURRENT_BINARY_DIR}/architecture/package ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR}/architecture/link_closure.cmake)
set_tests_properties(architecture_link_closure PROPERTIES LABELS unit-fast)
