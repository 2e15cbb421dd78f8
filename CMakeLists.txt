cmake_minimum_required(VERSION 3.20)
project(libect VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ECT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ECT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(ECT_BUILD_PLOT "Build the cairo-based plot module" ON)
# The dense products behind every reconstruction run 2.2-2.5x faster with the
# build machine's vector units (AVX2/AVX-512 + FMA) than with the x86-64 baseline
# (docs/benchmarks.md). The binaries then run only on CPUs like the build machine's:
# configure with -DECT_NATIVE=OFF for portable packages.
option(ECT_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
# The flags travel with the libraries (INTERFACE of ect_cpu_flags, linked PUBLIC by every
# module): Eigen's object layout (alignment) depends on them, so everything that links
# libect must be compiled with the same ones.
add_library(ect_cpu_flags INTERFACE)
if(ECT_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native ECT_HAVE_MARCH_NATIVE)
  if(ECT_HAVE_MARCH_NATIVE)
    # No contraction of a*b+c into FMA in our own scalar code: results (and the exact
    # floating-point guards, e.g. the concentration-model pole test) stay those of the
    # baseline build. Eigen's kernels use FMA through intrinsics regardless.
    target_compile_options(ect_cpu_flags INTERFACE -march=native -ffp-contract=off)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(ZLIB REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# Dense products of the reconstruction: OpenBLAS's OpenMP variant (Debian
# libopenblas-openmp-dev), held to one thread per call by the library. Not the serial
# variant: it does not lock its work buffers, so concurrent calls from our own threads
# corrupt each other's results; not the pthread variant: it starts its worker threads
# when loaded, before the CLI blocks SIGINT/SIGTERM, so a signal kills the process
# instead of being handled (tests/cli/test_cli_interrupt.cpp).
set(ENV{PKG_CONFIG_PATH} "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-openmp/pkgconfig:$ENV{PKG_CONFIG_PATH}")
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
# Deflate of the tomogram chunks (standard zlib streams, several times faster than zlib).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
if(ECT_BUILD_PLOT)
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
  pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
endif()

# Version string baked into every output file's provenance.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/libect/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/ect/version.hpp @ONLY)

set(ECT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
set(ECT_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(libect)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
  add_subdirectory(sim)
endif()
add_subdirectory(studies)
add_subdirectory(cli)
# The interpreter of the Python package (python/): its tests (tests/CMakeLists.txt) run
# with it and the pybind11 module libect.core (python/CMakeLists.txt) is built for it. It
# must import h5py, numpy and pytest (Debian: python3-h5py, python3-numpy, python3-pytest,
# installed by scripts/install-deps.sh); the pyenv or venv python3 first on PATH often
# lacks them, so /usr/bin/python3 is tried first. pytest exits 5 when it collects no
# test, which CTest, like any non-zero exit, counts as a failure.
set(ECT_PYTHON "" CACHE FILEPATH "Python 3 with h5py, numpy and pytest for the Python package's tests (empty: search)")
if(NOT ECT_PYTHON)
  find_program(ECT_PATH_PYTHON3 python3)
  foreach(candidate /usr/bin/python3 ${ECT_PATH_PYTHON3})
    if(NOT ECT_PYTHON AND EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import h5py, numpy, pytest" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(ECT_PYTHON ${candidate})
      endif()
    endif()
  endforeach()
endif()
add_subdirectory(python)
if(ECT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(ECT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
