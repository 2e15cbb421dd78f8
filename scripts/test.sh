#!/usr/bin/env bash
# README command (2): install, build, run every test (in CI also the sanitizer build).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure -j"$(nproc)" "$@"
# In CI (CI=true) or on request (ECT_SANITIZE=1): the io and calibration tests again under
# AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh, docs/reliability.md).
if [[ "${CI:-}" == "true" || "${ECT_SANITIZE:-0}" == "1" ]]; then
  cd ..
  bash scripts/sanitize.sh
fi
