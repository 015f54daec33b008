# The libFuzzer harnesses of flexarm's readers (tests/fuzz/README.md): a project of its own, built with
# clang against the installed package (tests/fuzz/run_fuzz.sh installs the build tree into a scratch
# prefix). The readers' own sources are compiled again here with coverage instrumentation, ASan and
# UBSan; everything below them (the model, the solvers) comes uninstrumented from the package's static
# libraries, whose members for these sources are then never pulled in.
cmake_minimum_required(VERSION 3.25)
project(flexarm_fuzz LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (libFuzzer): configure with CXX=clang++")
endif()
find_package(flexarm 0.1 REQUIRED)
set(FLEXARM_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "flexarm's source tree")

# -O0: half the compile time of -O1 (the CI budget); the cost of a run is in yaml-cpp's parser, which
# is the optimised system library anyway.
set(flags -O0 -gline-tables-only -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_library(flexarm_fuzz_readers STATIC
  ${FLEXARM_SOURCE_DIR}/src/io/yaml_reader.cpp ${FLEXARM_SOURCE_DIR}/src/io/input_file.cpp
  ${FLEXARM_SOURCE_DIR}/src/schema/problem.cpp ${FLEXARM_SOURCE_DIR}/src/schema/problem_keys.cpp
  ${FLEXARM_SOURCE_DIR}/src/io/csv.cpp ${FLEXARM_SOURCE_DIR}/src/riccati_job/riccati_input.cpp
  ${FLEXARM_SOURCE_DIR}/src/learning_job/learn_problem.cpp ${FLEXARM_SOURCE_DIR}/src/tuning_job/tune_job.cpp
  ${FLEXARM_SOURCE_DIR}/src/io/script_string.cpp)
target_compile_features(flexarm_fuzz_readers PUBLIC cxx_std_20)
target_compile_options(flexarm_fuzz_readers PUBLIC ${flags} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(flexarm_fuzz_readers PUBLIC -fsanitize=address,undefined)
# The readers' private header (schema/controller_support.hpp) is in the source tree, not the package.
target_include_directories(flexarm_fuzz_readers PRIVATE ${FLEXARM_SOURCE_DIR}/src)
target_link_libraries(flexarm_fuzz_readers PUBLIC flexarm::tuning_job flexarm::learning_job flexarm::riccati_job)

foreach(h problem setting tune_job riccati_input learn_problem csv script_string)
  add_executable(fuzz_${h} fuzz_${h}.cpp)
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${h} PRIVATE FLEXARM_SOURCE_DIR="${FLEXARM_SOURCE_DIR}")
  # the reader objects first: the linker takes their symbols before looking into the package's libraries
  target_link_libraries(fuzz_${h} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,flexarm_fuzz_readers>")
endforeach()

# The suite's sanitizer subset: the reader tests (problem files, the other readers' malformed inputs)
# under ASan and UBSan, on the same instrumented reader objects (the full debug-asan preset does not fit
# CI's budget; tests/fuzz/README.md).
find_package(GTest REQUIRED)
add_executable(asan_reader_tests ${FLEXARM_SOURCE_DIR}/tests/unit/problem_test.cpp
                                 ${FLEXARM_SOURCE_DIR}/tests/unit/bad_input_test.cpp)
target_include_directories(asan_reader_tests PRIVATE ${FLEXARM_SOURCE_DIR}/tests)
target_compile_definitions(asan_reader_tests PRIVATE FLEXARM_SOURCE_DIR="${FLEXARM_SOURCE_DIR}" FLEXARM_BINARY=""
                                                     FLEXARM_SHARED_DATA_DEFAULT="${FLEXARM_SOURCE_DIR}/../shared/data")
target_link_libraries(asan_reader_tests PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,flexarm_fuzz_readers>"
                                                GTest::gtest GTest::gtest_main)
