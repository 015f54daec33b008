function(flexarm_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE flexarm_core benchmark::benchmark benchmark::benchmark_main flexarm_options)
  target_compile_definitions(${name} PRIVATE FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

flexarm_bench(bench_dynamics bench_dynamics.cpp)
flexarm_bench(bench_simulation bench_simulation.cpp)
