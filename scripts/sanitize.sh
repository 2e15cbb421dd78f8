#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build and run of the tests that feed bad
# input to libect and to the `ect` program: every BadInput* test (the damaged-file corpus,
# the parser fuzz tests, implausible values, bad options, dead and saturated channels, ...),
# the io and calibration modules, and the CLI's interrupt and leftover tests
# (docs/reliability.md, "Sanitizer build": what it covers, what it costs and why this subset).
# Build dir: build-asan (its own CMake tree, ccache-friendly). Usage: scripts/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g1"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=None "${launcher[@]}" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build-asan -j"$(nproc)" --target ect ect_damage_probe test_io test_calibration test_cli
cd build-asan
# Leak checking off: HDF5 keeps its global state until exit by design (libect disables its
# exit handler, H5dont_atexit, see docs/reliability.md "Full disk"); every other error aborts.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:detect_stack_use_after_return=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --output-on-failure -j"$(nproc)" -L 'io|calibration' \
  -R '^(BadInput|Unit|Invariant|KnownAnswer|Verification)' "$@"
ctest --output-on-failure -j"$(nproc)" -L cli -R '^(BadInput|CliInterrupt|CliLeftovers|CliBadOptions|CliDiskFull)' "$@"
