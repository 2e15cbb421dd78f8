#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build and run of the io and calibration
# test modules: every reader and parser of libect under bad input (the damaged-file corpus,
# each mutated file read by build-asan/tests/ect_damage_probe, the CSV/TOML fuzz tests,
# implausible values, dead and saturated channels, drift and start-offset checks).
# docs/reliability.md, "Sanitizer build": what it covers, what it costs, why this subset.
# Build dir: build-asan (its own CMake tree). Usage: scripts/sanitize.sh [ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g1"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=None "${launcher[@]}" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build-asan -j"$(nproc)" --target ect_damage_probe test_io test_calibration
cd build-asan
# Leak checking off: HDF5 keeps its global state until the process ends (libect switches its
# exit handler off, H5dont_atexit: docs/reliability.md, "Full disk"). Any other error aborts.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --output-on-failure -j"$(nproc)" -L '^(io|calibration)$' "$@"
