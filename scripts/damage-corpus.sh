#!/usr/bin/env bash
# Regenerates the damaged-file corpus (docs/reliability.md) in DIR and runs it: fresh
# recording, calibration, sensitivity and tomogram files, N byte mutations of each (plus
# zeroed blocks and truncations), each read in a process of its own and checked; then
# `ect check` on every mutated file, tallied by exit code (0 valid, 3 problems/DAMAGED,
# 1 unreadable; anything else, e.g. 139 = SIGSEGV, is a failure).
# Usage: scripts/damage-corpus.sh [DIR] [N]   (defaults: /tmp/ect-damage-corpus, 100)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-/tmp/ect-damage-corpus}
n=${2:-100}
rm -rf "$dir"
mkdir -p "$dir"
ECT_DAMAGE_CORPUS_DIR="$dir" ECT_DAMAGE_MUTATIONS="$n" \
  build/tests/test_io --gtest_filter='BadInputDamagedFile.*Corpus*'
declare -A tally
bad=0
for f in "$dir"/*/*.h5; do
  set +e
  timeout 60 build/cli/ect check "$f" >/dev/null 2>&1
  rc=$?
  set -e
  tally[$rc]=$(( ${tally[$rc]:-0} + 1 ))
  case $rc in 0|1|3) ;; *) echo "ect check $f: exit $rc"; bad=1 ;; esac
done
for rc in "${!tally[@]}"; do echo "ect check exit $rc: ${tally[$rc]} files"; done
exit $bad
