# One GoogleTest executable per module directory: tests/<module>/*.cpp -> test_<module>.
# Test names carry their kind as the suite prefix: Unit*, Verification*, Invariant*,
# KnownAnswer*, BadInput*, so `ctest -R Verification` runs one kind.
include(GoogleTest)
file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
  if(IS_DIRECTORY ${dir})
    get_filename_component(mod ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(srcs AND NOT mod STREQUAL "data")
      add_executable(test_${mod} ${srcs})
      target_link_libraries(test_${mod} PRIVATE ect::ect GTest::gtest_main)
      if(TARGET ect_sim)
        target_link_libraries(test_${mod} PRIVATE ect_sim)
      endif()
      target_compile_definitions(test_${mod} PRIVATE
        ECT_SOURCE_DIR="${ECT_SOURCE_DIR}" ECT_BINARY_DIR="${CMAKE_BINARY_DIR}")
      if(mod STREQUAL "cli")
        add_dependencies(test_${mod} ect)
      endif()
      gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
    endif()
  endif()
endforeach()
