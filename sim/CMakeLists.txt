# Simulation core: phantoms and synthetic recordings now; DPM, TFM and synthetic
# tomograms later. May use the ECT library, never the other way round. Links exactly
# the modules its sources include (studies of the toolkit live in studies/).
file(GLOB sim_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB sim_dpm_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/dpm/*.cpp)
file(GLOB sim_tfm_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tfm/*.cpp)
file(GLOB sim_analytics_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/analytics/*.cpp)
file(GLOB sim_import_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/import/*.cpp)
add_library(ect_sim STATIC ${sim_srcs} ${sim_dpm_srcs} ${sim_tfm_srcs} ${sim_analytics_srcs} ${sim_import_srcs})
target_include_directories(ect_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(ect_sim PRIVATE ${ECT_WARNINGS})
target_link_libraries(ect_sim PUBLIC ect_core ect_geometry ect_forward ect_data ect_calibration ect_concentration
  ect_metrics ect_analysis ect_io ect_sensitivity tomlplusplus::tomlplusplus)
