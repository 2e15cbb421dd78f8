#!/usr/bin/env bash
# Installs dependencies and builds libect, the `ect` CLI, tests and benchmarks into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
