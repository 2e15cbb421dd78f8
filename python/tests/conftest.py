"""Files of every libect kind, made once per test session with the built `ect`.

ECT_PROGRAM names the program (CTest sets it to the build's `ect`); ECT_SOURCE_DIR the
repository (default: two levels above this file), for the sensor files.
"""
import json
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("ECT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SENSOR = SOURCE_DIR / "sensors" / "pvc300-12e.toml"


def ect_program() -> str:
    program = os.environ.get("ECT_PROGRAM")
    if not program:
        candidate = SOURCE_DIR / "build" / "cli" / "ect"
        program = str(candidate) if candidate.exists() else ""
    if not program or not os.path.exists(program):
        pytest.fail("set ECT_PROGRAM to the built `ect` (CTest does: ctest -R CliPythonPackage)")
    return program


def run_ect(*args, expect=0):
    """Runs `ect ARGS`; returns the completed process (stdout, stderr as text)."""
    p = subprocess.run([ect_program(), *map(str, args)], capture_output=True, text=True, timeout=240)
    if p.returncode != expect:
        raise AssertionError(
            f"ect {' '.join(map(str, args))}: exit {p.returncode}, expected {expect}\n"
            f"stdout: {p.stdout[-2000:]}\nstderr: {p.stderr[-2000:]}"
        )
    return p


@pytest.fixture(scope="session")
def files(tmp_path_factory):
    """Paths of one file of each kind: the demo's chain, short and on coarse grids, plus
    a 0.02 s two-fluid simulation (about 12 s in all on 2 cores)."""
    d = tmp_path_factory.mktemp("libect-files")
    out = {}
    run_ect("sensitivity", SENSOR, "--spacing-mm", "6", "-o", d / "sensitivity.h5")
    out["sensitivity"] = d / "sensitivity.h5"
    # A 26 s run (2 s packed, 2 s ramp, 20 s bubbling at 0.8 m/s, 2 s packed) on a coarse FD grid.
    run_ect("synth", "--sensor", SENSOR, "-o", d / "sample", "--packed-start", 2, "--ramp", 2, "--bubbling", 20,
            "--packed-end", 2, "--jump-time", 10, "--spacing-mm", 6, "--shapes", 3)
    out["recording"] = d / "sample" / "run.h5"
    out["truth"] = d / "sample" / "truth.json"
    run_ect("calibrate", "--empty", d / "sample" / "empty.h5", "--full", d / "sample" / "full.h5",
            "-o", d / "calibration.h5")
    out["calibration"] = d / "calibration.h5"
    run_ect("reconstruct", out["recording"], "--sensitivity", out["sensitivity"], "--calibration",
            out["calibration"], "-o", d / "tomograms.h5")
    out["tomogram"] = d / "tomograms.h5"
    run_ect("tfm", "scene", "--preset", "ci", "--end-time", "0.02", "-o", d / "ci.toml")
    run_ect("tfm", "run", d / "ci.toml", "-o", d / "simulation.h5", "--quiet")
    out["simulation"] = d / "simulation.h5"
    out["dir"] = d
    return out


@pytest.fixture(scope="session")
def truth(files):
    return json.loads(pathlib.Path(files["truth"]).read_text())
