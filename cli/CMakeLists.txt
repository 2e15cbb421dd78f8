file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The progress reporter (cli/progress.hpp) is a library of its own so that tests/cli can
# test its formatting and throttling directly.
list(FILTER cli_srcs EXCLUDE REGEX "/progress\\.cpp$")
add_library(ect_cli_progress STATIC progress.cpp)
target_include_directories(ect_cli_progress PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ect_cli_progress PUBLIC ect::ect CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(ect_cli_progress PRIVATE ${ECT_WARNINGS})
# `ect bench` is the method study (studies/): without it (no plot module) the
# subcommand is left out.
if(NOT TARGET ect_studies)
  list(FILTER cli_srcs EXCLUDE REGEX "/cmd_bench\\.cpp$")
endif()
# `ect compare` writes its charts with the plot module (comparison module).
if(NOT TARGET ect_comparison)
  list(FILTER cli_srcs EXCLUDE REGEX "/cmd_compare\\.cpp$")
endif()
add_executable(ect ${cli_srcs})
target_link_libraries(ect PRIVATE ect::ect CLI11::CLI11 ect_cli_progress)
if(TARGET ect_sim)
  target_link_libraries(ect PRIVATE ect_sim)
endif()
if(TARGET ect_studies)
  target_link_libraries(ect PRIVATE ect_studies)
endif()
target_compile_options(ect PRIVATE ${ECT_WARNINGS})
# `ect bench` finds the bundled sensors beside the installed program or in this source tree.
target_compile_definitions(ect PRIVATE ECT_SOURCE_SENSOR_DIR="${ECT_SOURCE_DIR}/sensors")
include(GNUInstallDirs)
install(TARGETS ect RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${ECT_SOURCE_DIR}/sensors/ DESTINATION ${CMAKE_INSTALL_DATADIR}/libect/sensors)
