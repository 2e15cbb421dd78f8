# Studies: programs and reports that measure the toolkit (the reconstruction method
# study behind `ect bench` and docs/benchmarks/reconstruction.md, the FD resolution
# study behind docs/forward-solver.md). They use the ECT library and the simulation
# core; neither depends on them. Charts need the plot module.
if(NOT TARGET ect_plot OR NOT TARGET ect_sim)
  message(STATUS "studies: skipped (needs the plot module, ECT_BUILD_PLOT=ON, and sim/)")
  return()
endif()

file(GLOB studies_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ect_studies STATIC ${studies_srcs})
target_include_directories(ect_studies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(ect_studies PRIVATE ${ECT_WARNINGS})
target_link_libraries(ect_studies PUBLIC ect_sim ect_metrics ect_forward ect_sensitivity ect_reconstruct
  ect_concentration ect_pipeline ect_plot)

# Resolution study of the FD solver (docs/forward-solver.md).
add_executable(forward_convergence_study forward_convergence_study.cpp)
target_link_libraries(forward_convergence_study PRIVATE ect_sensitivity ect_plot)
target_compile_definitions(forward_convergence_study PRIVATE ECT_SOURCE_DIR="${ECT_SOURCE_DIR}")
