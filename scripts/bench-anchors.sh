#!/bin/bash
# Side-by-side DEM benchmark against the anchors (docs/benchmarks.md): installs Debian's LAMMPS and
# LIGGGHTS (never needed by the tests or CI), builds libect and runs `ect dpm bench` with both, on one
# and on two cores, for the 20k case (and the 286k case with --large).
# Usage: bash scripts/bench-anchors.sh [--large]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
need=""
command -v lmp >/dev/null || need="$need lammps"
command -v liggghts >/dev/null || need="$need liggghts"
command -v mpirun >/dev/null || need="$need openmpi-bin"
if [ -n "$need" ]; then $sudo apt-get update -q && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q $need; fi
bash "$here/scripts/build.sh"
ect="$here/build/cli/ect"
cases="20k"; [ "${1:-}" = "--large" ] && cases="20k 286k"
for c in $cases; do
  for n in 1 2; do
    echo "== case $c, $n core(s), $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
    "$ect" dpm bench --case "$c" --threads "$n" --ranks "$n" --lammps --liggghts --work-dir "bench-anchors-$c-$n"
  done
done
