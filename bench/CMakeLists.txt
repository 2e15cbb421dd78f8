# Benchmarks (Google Benchmark) and the resolution study behind docs/forward-solver.md.
# Timing lives here, never in the pass/fail tests.
add_executable(bench_sensitivity bench_sensitivity.cpp)
target_link_libraries(bench_sensitivity PRIVATE ect::ect benchmark::benchmark)
file(GLOB other_bench CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_reconstruct.cpp)
if(other_bench)
  add_executable(bench_reconstruct bench_reconstruct.cpp)
  target_link_libraries(bench_reconstruct PRIVATE ect::ect benchmark::benchmark)
endif()
add_executable(forward_convergence_study forward_convergence_study.cpp)
target_link_libraries(forward_convergence_study PRIVATE ect::ect)
target_compile_definitions(forward_convergence_study PRIVATE ECT_SOURCE_DIR="${ECT_SOURCE_DIR}")
target_compile_definitions(bench_sensitivity PRIVATE ECT_SOURCE_DIR="${ECT_SOURCE_DIR}")
