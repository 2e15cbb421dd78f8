#!/bin/bash
# Side-by-side TFM benchmark against OpenFOAM v1912 twoPhaseEulerFoam (docs/benchmarks.md, docs/tfm.md):
# installs Debian's OpenFOAM (never needed by the tests or CI), builds libect and runs `ect tfm bench
# --openfoam` on the tutorial scene (fluidisedBed) and on table5.4, one core each.
# Usage: bash scripts/bench-tfm.sh [steps]   (default 500)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
if [ ! -f /usr/share/openfoam/etc/bashrc ]; then
  $sudo apt-get update -q && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q openfoam
fi
bash "$here/scripts/build.sh"
ect="$here/build/cli/ect"
steps="${1:-500}"
for c in fluidisedBed table5.4; do
  echo "== case $c, $steps steps, 1 core, $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
  "$ect" tfm bench --case "$c" --steps "$steps" --threads 1 --openfoam --work-dir bench-tfm
done
