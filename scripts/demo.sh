#!/usr/bin/env bash
# README command (1): install, build, and run the main job on the bundled sensor:
# sensitivity matrix of pvc300-12e, a synthetic 100 s twin-plane run made with the
# FD solver, calibration, drift check and reconstruction. Outputs go to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ect=build/cli/ect
out=out/demo
mkdir -p "$out"
$ect sensitivity sensors/pvc300-12e.toml -o "$out/pvc300-12e.h5"
$ect synth --sensor sensors/pvc300-12e.toml -o "$out/sample"
$ect calibrate --empty "$out/sample/empty.h5" --full "$out/sample/full.h5" -o "$out/calibration.h5"
$ect validate "$out/sample/run.h5" --calibration "$out/calibration.h5"
$ect reconstruct "$out/sample/run.h5" --sensitivity "$out/pvc300-12e.h5" --calibration "$out/calibration.h5" \
  -o "$out/tomograms.h5"
# Rig analysis of the one-minute analysis window (thesis section 6.3): PDFs, radial profile,
# fluctuations, twin-plane bubble velocity (truth: 0.8 m/s, out/demo/sample/truth.json), spectra, pictures.
$ect analyze all "$out/tomograms.h5" --sensor sensors/pvc300-12e.toml --window 30:90 -o "$out/analysis"
