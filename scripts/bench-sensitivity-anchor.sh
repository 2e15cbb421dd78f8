#!/bin/bash
# Sensitivity of sensors/pvc300-12e.toml at <= 0.1 % capacitance error: ours (`ect sensitivity
# --extrapolate`) against the FreeFem++ P2 anchor (bench/fem/pvc300-12e.edp), in the same command,
# alternating, one core each (docs/benchmarks.md, "Sensitivity matrix"). Installs Debian's freefem++
# (never needed by the tests or CI) and builds `ect` and `fem_compare`.
# Times are CPU seconds (user + sys of the whole process, from /usr/bin/time) and wall seconds; on a
# shared machine only the CPU figures compare.
# Usage: bash scripts/bench-sensitivity-anchor.sh [--runs N] [--fem-h 0.004] [--fine]
#   --fem-h: FEM border spacing (0.004 m with grading p = 3: 0.076 % from the reference, the coarsest
#            of 4, 4.5, 5 mm within 0.1 %); --fine: also the h = 2 mm FEM map (about 25 CPU s) as the
#            reference of the map correlations.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
runs=3 fem_h=0.004 fine=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --fem-h) fem_h=$2; shift 2 ;;
    --fine) fine=1; shift ;;
    *) echo "usage: $0 [--runs N] [--fem-h H_M] [--fine]" >&2; exit 2 ;;
  esac
done
sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
if ! command -v FreeFem++ >/dev/null; then
  $sudo apt-get update -q && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q freefem++ time
fi
cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$here/build" -j2 --target ect fem_compare >/dev/null
ect="$here/build/cli/ect"
edp="$here/bench/fem/pvc300-12e.edp"
ref="$here/tests/data/pvc300-12e-fem-reference.csv"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
cpu() { awk '{print $1 + $2}' "$1"; }
wall() { awk '{print $3}' "$1"; }

echo "== $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg), FreeFem++ $(FreeFem++ -nw -v 0 2>&1 | head -1 | grep -o 'version [0-9.]*' || true)"
ours_cpu=() fem_cap_cpu=() fem_map_cpu=()
for i in $(seq 1 "$runs"); do
  /usr/bin/time -f "%U %S %e" -o "$work/t_fem_cap" FreeFem++ -nw "$edp" -h "$fem_h" -p 3 >"$work/fem_cap.txt" 2>&1
  /usr/bin/time -f "%U %S %e" -o "$work/t_ours" "$ect" sensitivity "$here/sensors/pvc300-12e.toml" --extrapolate \
    -o "$work/ours.h5" --json >"$work/ours.json"
  /usr/bin/time -f "%U %S %e" -o "$work/t_fem_map" FreeFem++ -nw "$edp" -h "$fem_h" -p 3 -sens 1 \
    -out "$work/fem_map.txt" >"$work/fem_map.txt.log" 2>&1
  ours_cpu+=("$(cpu "$work/t_ours")") fem_cap_cpu+=("$(cpu "$work/t_fem_cap")") fem_map_cpu+=("$(cpu "$work/t_fem_map")")
  printf "run %d: ours %.2f CPU s (%.2f wall) | FEM capacitances %.2f CPU s (%.2f wall) | FEM with map %.2f CPU s (%.2f wall)\n" \
    "$i" "$(cpu "$work/t_ours")" "$(wall "$work/t_ours")" "$(cpu "$work/t_fem_cap")" "$(wall "$work/t_fem_cap")" \
    "$(cpu "$work/t_fem_map")" "$(wall "$work/t_fem_map")"
done
median() { printf "%s\n" "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
o=$(median "${ours_cpu[@]}") fc=$(median "${fem_cap_cpu[@]}") fm=$(median "${fem_map_cpu[@]}")
grep -E "^mesh " "$work/fem_cap.txt" | sed 's/^/FEM /'
python3 -c "import json,sys; x=json.load(open(sys.argv[1]))['extrapolation']; print('ours: H = %.1f mm, meshes %s nodes, estimated error %.4f %%, target met: %s' % (1e3*x['base_spacing_m'], x['level_nodes'], 100*x['estimated_error'], x['accuracy_met']))" "$work/ours.json"
if [ "$fine" = 1 ]; then
  FreeFem++ -nw "$edp" -h 0.002 -p 3 -sens 1 -out "$work/fem_fine_map.txt" >/dev/null 2>&1
  "$here/build/bench/fem_compare" "$work/ours.h5" "$ref" "$work/fem_cap.txt" "$work/fem_map.txt" "$work/fem_fine_map.txt"
else
  "$here/build/bench/fem_compare" "$work/ours.h5" "$ref" "$work/fem_cap.txt" "$work/fem_map.txt"
fi
awk -v o="$o" -v fc="$fc" -v fm="$fm" 'BEGIN {
  printf "median CPU s: ours %.2f, FEM capacitances %.2f (ratio %.1fx), FEM with the map %.2f (ratio %.1fx)\n", o, fc, fc / o, fm, fm / o }'
