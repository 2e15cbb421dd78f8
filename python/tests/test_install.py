"""The package installs with pip from the checkout into a venv that uses the system's
h5py and numpy (Debian 12: --system-site-packages; --no-deps because Debian's h5py is
registered as the distribution h5py._debian_h5py_serial; --no-build-isolation builds
offline with the system's setuptools)."""
import os
import pathlib
import shutil
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).resolve().parents[1]


def test_pip_installs_the_package_into_a_venv(tmp_path):
    src = tmp_path / "src"  # a copy: the build leaves build/ and *.egg-info beside the sources
    shutil.copytree(PACKAGE, src, ignore=shutil.ignore_patterns("tests", "build", "*.egg-info", "__pycache__"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    p = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-build-isolation", "--no-deps",
                        "--no-index", str(src)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # CTest points it at the sources
    p = subprocess.run([str(py), "-c", "import libect, h5py, numpy; print(libect.__file__); print(libect.__version__)"],
                       capture_output=True, text=True, cwd=tmp_path, env=env, check=True)
    where, version = p.stdout.split()
    assert pathlib.Path(where).is_relative_to(venv)
    assert version == (src / "pyproject.toml").read_text().split('version = "')[1].split('"')[0]
