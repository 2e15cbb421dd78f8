"""`ect export --format vtkhdf`: the VTKHDF files opened with h5py (attributes of the VTKHDF
2.0 ImageData layout, external links into the tomogram, the cell geometry against the
tomogram's /x, /y) and, where VTK >= 9.3 is importable, read back with vtkHDFReader."""
import json
import os
import shutil

import h5py
import numpy as np
import pytest

import libect

from conftest import run_ect


def _text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def test_vtkhdf_links_the_tomograms_datasets(files, tmp_path):
    # A copy in a folder of its own: the files are written beside it.
    tomo = tmp_path / "run.h5"
    shutil.copy(files["tomogram"], tomo)
    report = json.loads(run_ect("export", tomo, "--format", "vtkhdf", "--json").stdout)
    t = libect.read_tomogram(str(tomo))
    n = t.mask.shape[0]
    frames = t.time.size
    assert report["format"] == "vtkhdf" and report["data_file"] == tomo.name
    assert report["frames"] == frames and report["grid_size"] == n
    assert [f["plane"] for f in report["files"]] == list(t.planes)
    for entry in report["files"]:
        plane = entry["plane"]
        path = tmp_path / f"run_{plane}.vtkhdf"
        assert entry["output"] == str(path)
        # No copy of the images: the file is small next to the tomogram.
        assert os.path.getsize(path) < 64 * 1024 < os.path.getsize(tomo)
        with h5py.File(path, "r") as f:
            v = f["VTKHDF"]
            assert list(v.attrs["Version"]) == [2, 0]
            assert _text(v.attrs["Type"]) == "ImageData"
            assert list(v.attrs["WholeExtent"]) == [0, n, 0, n, 0, 0]
            origin, spacing = v.attrs["Origin"], v.attrs["Spacing"]
            direction = np.asarray(v.attrs["Direction"]).reshape(3, 3)
            assert np.linalg.det(direction) == pytest.approx(1.0)  # a rotation, no mirror image
            # Cell (i, j) centre = Origin + Direction ((i + 1/2) h, (j + 1/2) h, 0) is pixel
            # (row j, col i) at the tomogram's (x_i, y_j), at the plane's height.
            i = np.arange(n) + 0.5
            centres_x = origin[0] + direction[0, 0] * i * spacing[0]
            centres_y = origin[1] + direction[1, 1] * i * spacing[1]
            np.testing.assert_allclose(centres_x, t.x, atol=1e-12)
            np.testing.assert_allclose(centres_y, t.y, atol=1e-12)
            assert origin[2] == t.planes[plane].z_m
            assert set(v["PointData"]) == set()
            cells = v["CellData"]
            assert _text(cells.attrs["Scalars"]) == "porosity"
            assert set(cells) == {"porosity", "permittivity", "mask"}
            for q in ("porosity", "permittivity"):
                link = cells.get(q, getlink=True)
                assert isinstance(link, h5py.ExternalLink)
                assert link.filename == tomo.name and link.path == f"/planes/{plane}/{q}"
                ds = cells[q]  # resolved through the link: (time, y, x) as VTKHDF 2.0 wants
                assert ds.shape == (frames, n, n) and ds.dtype == np.float32
                for k in (0, frames // 2, frames - 1):
                    np.testing.assert_array_equal(ds[k], getattr(t.planes[plane], q)[k])
            np.testing.assert_array_equal(cells["mask"][:], t.mask[None].astype(np.uint8))
            steps = v["Steps"]
            assert int(steps.attrs["NSteps"]) == frames
            assert steps.get("Values", getlink=True).path == "/time"
            np.testing.assert_array_equal(steps["Values"][:], t.time)
            # The mask is one (1, n, n) slab shown at every step.
            np.testing.assert_array_equal(steps["CellDataOffsets/mask"][:], np.zeros(frames))
            assert _text(f.attrs["plane"]) == plane
    # The links resolve from the VTKHDF file's folder, wherever the reader runs.
    cwd = os.getcwd()
    try:
        os.chdir("/")
        with h5py.File(tmp_path / "run_P1.vtkhdf", "r") as f:
            assert f["VTKHDF/CellData/porosity"].shape == (frames, n, n)
    finally:
        os.chdir(cwd)
    # Elsewhere than beside the tomogram it is linked by its absolute path; one plane, -o.
    other = tmp_path / "view" / "p2.vtkhdf"
    other.parent.mkdir()
    report = json.loads(run_ect("export", tomo, "--format", "vtkhdf", "--plane", "P2", "-o", other,
                                "--json").stdout)
    assert report["data_file"] == str(tomo.resolve()) and [f["plane"] for f in report["files"]] == ["P2"]
    with h5py.File(other, "r") as f:
        assert f["VTKHDF/CellData"].get("porosity", getlink=True).filename == str(tomo.resolve())
        np.testing.assert_array_equal(f["VTKHDF/CellData/porosity"][3], t.planes["P2"].porosity[3])


def test_vtkhdf_usage_errors(files, tmp_path):
    tomo = tmp_path / "run.h5"
    shutil.copy(files["tomogram"], tomo)
    p = run_ect("export", tomo, "--format", "vtkhdf", "-o", tmp_path / "x.vtkhdf", expect=1)
    assert "--output names one file" in p.stderr and "P1, P2" in p.stderr
    p = run_ect("export", tomo, "--format", "vtkhdf", "--plane", "P9", expect=1)
    assert "no plane 'P9' (planes: P1, P2)" in p.stderr
    p = run_ect("export", tomo, "--format", "xdmf", "--plane", "P1", expect=1)
    assert "--plane P1 applies to --format vtkhdf" in p.stderr
    assert not list(tmp_path.glob("*.vtkhdf")) and not list(tmp_path.glob("*.xdmf"))


def _vtk_hdf_reader():
    try:
        from vtkmodules.vtkCommonCore import vtkVersion
        from vtkmodules.vtkIOHDF import vtkHDFReader
    except ImportError as e:
        pytest.skip(f"vtk is not importable ({e})")
    version = (vtkVersion.GetVTKMajorVersion(), vtkVersion.GetVTKMinorVersion())
    if version < (9, 3):
        # Debian 12 has VTK 9.1, whose vtkHDFReader reads VTKHDF 1.0 without time steps.
        pytest.skip(f"VTK {vtkVersion.GetVTKVersion()} < 9.3: its vtkHDFReader reads no VTKHDF 2.0 (Steps)")
    return vtkHDFReader


def test_vtkhdf_reads_back_with_vtk(files, tmp_path):
    reader_class = _vtk_hdf_reader()
    from vtkmodules.util.numpy_support import vtk_to_numpy

    tomo = tmp_path / "run.h5"
    shutil.copy(files["tomogram"], tomo)
    run_ect("export", tomo, "--format", "vtkhdf", "--plane", "P1")
    t = libect.read_tomogram(str(tomo))
    n = t.mask.shape[0]
    reader = reader_class()
    reader.SetFileName(str(tmp_path / "run_P1.vtkhdf"))
    reader.UpdateInformation()
    assert reader.GetNumberOfSteps() == t.time.size
    for k in (0, t.time.size // 2):
        reader.SetStep(k)
        reader.Update()
        image = reader.GetOutput()
        assert image.GetDimensions() == (n + 1, n + 1, 1)
        por = vtk_to_numpy(image.GetCellData().GetArray("porosity")).reshape(n, n)
        np.testing.assert_array_equal(por, t.planes["P1"].porosity[k])
        x0, y0, _ = image.GetCenter()
        assert abs(x0) < 1e-12 and abs(y0) < 1e-12
