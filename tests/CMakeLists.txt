# One GoogleTest executable per module directory: tests/<module>/*.cpp -> test_<module>.
# Test names carry their kind as the suite prefix: Unit*, Verification*, Invariant*,
# KnownAnswer*, BadInput*, Cli*. Every discovered test gets two CTest labels, its kind
# (unit, verification, invariant, known-answer, bad-input, cli) and its module, so
# `ctest -L unit` runs one kind and `ctest -L io` one module. A test whose suite has no
# kind prefix is labelled `no-kind`, and the meta test below fails while any exists.
include(GoogleTest)

# Written once per module; CTest runs it after the module's discovered-test file, where
# gtest_discover_tests leaves the list of discovered names in test_<module>_TESTS.
function(ect_label_tests mod)
  set(script ${CMAKE_CURRENT_BINARY_DIR}/test_${mod}_labels.cmake)
  file(WRITE ${script} "
foreach(t IN LISTS test_${mod}_TESTS)
  if(t MATCHES \"^Unit\")
    set(kind unit)
  elseif(t MATCHES \"^Verification\")
    set(kind verification)
  elseif(t MATCHES \"^Invariant\")
    set(kind invariant)
  elseif(t MATCHES \"^KnownAnswer\")
    set(kind known-answer)
  elseif(t MATCHES \"^BadInput\")
    set(kind bad-input)
  elseif(t MATCHES \"^Cli\")
    set(kind cli)
  else()
    set(kind no-kind)
  endif()
  set(labels \${kind} ${mod})
  if(\"${mod}\" STREQUAL \"cli\")
    list(APPEND labels cli)
    list(REMOVE_DUPLICATES labels)
  endif()
  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"\${labels}\")
endforeach()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# Helpers every test executable shares (tests/support/).
add_library(ect_test_support STATIC support/support.cpp)
target_include_directories(ect_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ect_test_support PUBLIC ect::ect ect_sim)
target_compile_definitions(ect_test_support PRIVATE
  ECT_SOURCE_DIR="${ECT_SOURCE_DIR}" ECT_BINARY_DIR="${CMAKE_BINARY_DIR}")

file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
  if(IS_DIRECTORY ${dir})
    get_filename_component(mod ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(srcs AND NOT mod STREQUAL "data" AND NOT mod STREQUAL "support")
      add_executable(test_${mod} ${srcs})
      target_link_libraries(test_${mod} PRIVATE ect::ect ect_test_support GTest::gtest_main)
      if(TARGET ect_sim)
        target_link_libraries(test_${mod} PRIVATE ect_sim)
      endif()
      if((mod STREQUAL "study" OR mod STREQUAL "cli") AND TARGET ect_studies)
        target_link_libraries(test_${mod} PRIVATE ect_studies)
      endif()
      target_compile_definitions(test_${mod} PRIVATE
        ECT_SOURCE_DIR="${ECT_SOURCE_DIR}" ECT_BINARY_DIR="${CMAKE_BINARY_DIR}")
      if(mod STREQUAL "cli")
        add_dependencies(test_${mod} ect)
        target_link_libraries(test_${mod} PRIVATE ect_cli_progress)  # cli/progress.hpp
      endif()
      if(mod STREQUAL "io")
        # The io tests reach below the public API (the private RAII layer over HDF5).
        target_include_directories(test_${mod} PRIVATE ${ECT_SOURCE_DIR}/libect/src)
      endif()
      gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                           TEST_LIST test_${mod}_TESTS)
      ect_label_tests(${mod})
    endif()
  endif()
endforeach()

# Fails while any test lacks a kind prefix (it would be missed by `ctest -L <kind>`).
add_test(NAME MetaEveryTestHasAKind COMMAND ${CMAKE_CTEST_COMMAND} -N -L no-kind)
set_tests_properties(MetaEveryTestHasAKind PROPERTIES
  PASS_REGULAR_EXPRESSION "Total Tests: 0" LABELS "unit;meta")

# Reads one possibly damaged file in a process of its own, so that the damaged-file
# corpus test (tests/io/test_damaged_files.cpp) survives a crash or hang of the reader.
add_executable(ect_damage_probe io/probe/damage_probe.cpp)
target_link_libraries(ect_damage_probe PRIVATE ect::ect)
add_dependencies(test_io ect_damage_probe)

# The Python package (python/): pytest runs python/tests against files that its fixtures
# make with the built `ect` (tests/python is not a GoogleTest module), with the interpreter
# ECT_PYTHON found in the top-level CMakeLists.txt. PYTHONPATH also names the build's
# python/ folder, where libect.core is built; when CMake builds it, ECT_CORE_EXPECTED=1
# makes its tests fail instead of skipping if it does not import.
if(ECT_HAVE_PYTHON_MODULE)
  set(ect_core_expected 1)
else()
  set(ect_core_expected 0)
endif()
if(ECT_PYTHON)
  add_test(NAME CliPythonPackage
           COMMAND ${ECT_PYTHON} -m pytest -q -p no:cacheprovider ${ECT_SOURCE_DIR}/python/tests)
  set_tests_properties(CliPythonPackage PROPERTIES LABELS "cli;python" TIMEOUT 300
    ENVIRONMENT "ECT_PROGRAM=$<TARGET_FILE:ect>;ECT_SOURCE_DIR=${ECT_SOURCE_DIR};PYTHONPATH=${ECT_SOURCE_DIR}/python:${CMAKE_BINARY_DIR}/python;ECT_CORE_EXPECTED=${ect_core_expected};PYTHONDONTWRITEBYTECODE=1")
else()
  message(WARNING "No Python 3 with h5py, numpy and pytest: CliPythonPackage will fail "
                  "(bash scripts/install-deps.sh installs python3-h5py python3-numpy python3-pytest)")
  add_test(NAME CliPythonPackage COMMAND ${CMAKE_COMMAND} -E echo
           "CliPythonPackage: no Python 3 with h5py, numpy and pytest; run scripts/install-deps.sh")
  set_tests_properties(CliPythonPackage PROPERTIES LABELS "cli;python" WILL_FAIL FALSE
    PASS_REGULAR_EXPRESSION "^never$")
endif()
