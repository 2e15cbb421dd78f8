# libect.core: the pybind11 module of python/bindings/core.cpp (docs/python.md), written to
# <build>/python/libect/ so that PYTHONPATH=python:<build>/python imports it as libect.core
# beside the pure-Python package (libect/__init__.py extends its __path__ over both).
# Built when pybind11 (Debian pybind11-dev) and the headers of the interpreter ECT_PYTHON
# (python3-dev) are found; otherwise skipped with a message, and its tests skip.
option(ECT_BUILD_PYTHON "Build the pybind11 module libect.core (needs pybind11-dev, python3-dev)" ON)
set(ECT_HAVE_PYTHON_MODULE OFF PARENT_SCOPE)
if(NOT ECT_BUILD_PYTHON)
  return()
endif()
# pybind11's FindPythonLibsNew builds for this interpreter: the one the tests run.
if(ECT_PYTHON)
  set(PYTHON_EXECUTABLE ${ECT_PYTHON})
endif()
find_package(pybind11 2.6 CONFIG QUIET)
find_package(OpenSSL REQUIRED)  # libect's core module hashes with it
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: libect.core is not built and its tests skip "
                 "(bash scripts/install-deps.sh installs pybind11-dev python3-dev)")
  return()
endif()

# The module is a shared object, so the library code in it must be position-independent.
# It gets its own PIC build of the modules it uses, so that the static libraries of `ect`
# and the tests keep their code (and ccache entries) unchanged.
set(ECT_PYTHON_MODULES core geometry data forward sensitivity concentration calibration reconstruct pipeline
                       metrics analysis)
set(pic_srcs "")
foreach(mod IN LISTS ECT_PYTHON_MODULES)
  file(GLOB srcs CONFIGURE_DEPENDS ${ECT_SOURCE_DIR}/libect/src/${mod}/*.cpp)
  list(APPEND pic_srcs ${srcs})
endforeach()
add_library(ect_pic STATIC EXCLUDE_FROM_ALL ${pic_srcs})
set_target_properties(ect_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(ect_pic PUBLIC ${ECT_SOURCE_DIR}/libect/include ${CMAKE_BINARY_DIR}/generated)
target_compile_options(ect_pic PRIVATE ${ECT_WARNINGS})
target_link_libraries(ect_pic PUBLIC ect_cpu_flags Eigen3::Eigen OpenMP::OpenMP_CXX OpenSSL::Crypto
                      tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json PkgConfig::FFTW3 PkgConfig::OPENBLAS)

pybind11_add_module(ect_python_core MODULE ${CMAKE_CURRENT_SOURCE_DIR}/bindings/core.cpp)
set_target_properties(ect_python_core PROPERTIES OUTPUT_NAME core
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/libect)
target_compile_options(ect_python_core PRIVATE ${ECT_WARNINGS})
target_link_libraries(ect_python_core PRIVATE ect_pic)
set(ECT_HAVE_PYTHON_MODULE ON PARENT_SCOPE)
message(STATUS "libect.core (pybind11 ${pybind11_VERSION}) for ${PYTHON_EXECUTABLE}")
