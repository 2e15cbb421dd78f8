"""The readers of the libect package on files made by `ect` (conftest.py)."""
import json
import shutil

import h5py
import numpy as np
import pytest

import libect

from conftest import run_ect


def test_read_dispatches_on_the_format_attribute(files):
    kinds = {
        "recording": libect.Recording,
        "calibration": libect.Calibration,
        "sensitivity": libect.Sensitivity,
        "tomogram": libect.Tomogram,
        "simulation": libect.Simulation,
    }
    for kind, cls in kinds.items():
        assert isinstance(libect.read(str(files[kind])), cls), kind
        fmt, version = libect.file_format(str(files[kind]))
        assert fmt == "libect-" + kind
        assert version >= 1
    with pytest.raises(libect.FormatError, match="not a libect-tomogram file"):
        libect.read_tomogram(str(files["recording"]))


def test_every_file_passes_ect_check(files):
    for kind in ("recording", "calibration", "sensitivity", "tomogram", "simulation"):
        report = json.loads(run_ect("check", files[kind], "--json").stdout)
        assert report["ok"], (kind, report["problems"])
        assert report["kind"] == kind


def test_recording(files):
    r = libect.read_recording(str(files["recording"]))
    m = r.pairs.shape[0]
    assert r.pairs.shape == (m, 2)
    assert m == r.attrs["electrode_count"] * (r.attrs["electrode_count"] - 1) // 2
    assert r.planes == ["P1", "P2"]
    for p in r.planes:
        assert r.capacitance[p].shape == (r.time.size, m)
    assert np.all(np.diff(r.time) > 0)
    assert set(r.segments) >= {"packed-start", "analysis", "packed-end"}
    a = r.segments["analysis"]
    assert 0 <= a.start < a.stop <= r.time.size
    assert r.segment("P1", "analysis").shape == (a.stop - a.start, m)
    assert r.conditions.pressure_pa > 0 and r.conditions.gas


def test_calibration_normalises_the_packed_bed_to_one(files):
    cal = libect.read_calibration(str(files["calibration"]))
    full = libect.read_recording(str(files["dir"] / "sample" / "full.h5"))
    empty = libect.read_recording(str(files["dir"] / "sample" / "empty.h5"))
    for p, c in cal.planes.items():
        assert np.all(c.c_high > c.c_low)
        assert abs(np.mean(c.normalise(full.capacitance[p])) - 1.0) < 1e-2
        assert abs(np.mean(c.normalise(empty.capacitance[p]))) < 1e-2
    assert np.array_equal(cal.pairs, full.pairs)


def test_sensitivity(files):
    s = libect.read_sensitivity(str(files["sensitivity"]))
    n = s.sensor.grid_size
    m = s.pairs.shape[0]
    assert s.mask.shape == (n, n)
    assert s.raw.shape == s.normalised.shape == (m, n, n)
    assert np.all(s.normalised[:, ~s.mask] == 0)
    # Pixel centres span the pipe symmetrically; y decreases along rows (row 0 at y = +R).
    r = s.sensor.pipe_inner_radius_m
    assert np.isclose(s.x[0], -r + r / n) and np.isclose(s.x[-1], r - r / n)
    assert np.allclose(s.y, -s.x)
    # The mask is the pixels whose centre lies inside the pipe.
    xx, yy = np.meshgrid(s.x, s.y)
    assert np.array_equal(s.mask, xx**2 + yy**2 < r**2)
    assert s.sensor.electrode_angles_rad.shape == (s.sensor.electrode_count,)
    assert s.capacitance["empty_matrix"].shape == (s.sensor.electrode_count,) * 2


def test_tomogram_has_coordinates_sensor_conditions_segments(files):
    t = libect.read_tomogram(str(files["tomogram"]))
    rec = libect.read_recording(str(files["recording"]))
    assert t.format_version == 2
    n = t.attrs["grid_size"]
    assert t.x.shape == t.y.shape == (n,)
    x, y = t.sensor.pixel_centres()
    assert np.allclose(t.x, x) and np.allclose(t.y, y)
    assert set(t.planes) <= set(t.sensor.plane_names)
    assert t.planes["P2"].z_m - t.planes["P1"].z_m == pytest.approx(np.diff(t.sensor.plane_z_m)[0])
    assert t.conditions.pressure_pa == pytest.approx(rec.conditions.pressure_pa)
    assert t.conditions.gas == rec.conditions.gas
    assert t.segments == rec.segments  # the whole run was imaged
    for p in t.planes.values():
        assert p.porosity.shape == p.permittivity.shape == (t.time.size, n, n)
        assert np.all(np.isnan(p.porosity[:, ~t.mask]))
        c = p.range_counts
        assert c["out_of_range"] == c["below_range"] + c["above_range"]
        assert c["converted"] == t.mask.sum() * t.time.size
        # The counts say what they count: K_EN outside [0, 1] among the stored images.
        k = p.permittivity[:, t.mask]
        assert c["below_range"] == np.count_nonzero(k < 0)
        assert c["above_range"] == np.count_nonzero(k > 1)
    assert t.attrs["range_policy"] == "extrapolate"
    assert t.parameters["method"] == t.attrs["method"]
    # A partial read is the same as slicing the whole.
    part = libect.read_tomogram(str(files["tomogram"]), planes=["P2"], frames=slice(100, 164))
    assert list(part.planes) == ["P2"]
    assert np.array_equal(part.time, t.time[100:164])
    np.testing.assert_array_equal(part.planes["P2"].porosity, t.planes["P2"].porosity[100:164])
    with pytest.raises(KeyError, match="no plane 'P9'"):
        libect.read_tomogram(str(files["tomogram"]), planes=["P9"])


def test_tomogram_nexus_default_plot(files):
    """What silx and h5web do: follow `default` from the root to an NXdata group and
    plot its `signal` over its `axes`, with units and long names."""
    def text(v):  # libect writes fixed-length UTF-8 strings: h5py gives bytes
        return v.decode() if isinstance(v, bytes) else v

    with h5py.File(files["tomogram"], "r") as f:
        assert text(f.attrs["NX_class"]) == "NXroot"
        entry = f[text(f.attrs["default"])]
        assert text(entry.attrs["NX_class"]) == "NXentry"
        data = entry[text(entry.attrs["default"])]
        assert text(data.attrs["NX_class"]) == "NXdata"
        signal = data[text(data.attrs["signal"])]
        axes = [text(a) for a in data.attrs["axes"]]
        assert axes == ["time", "y", "x"]
        for dim, name in enumerate(axes):
            axis = data[name]
            assert axis.shape == (signal.shape[dim],)
            assert text(axis.attrs["units"]) in ("s", "m")
            assert text(axis.attrs["long_name"])
            assert int(data.attrs[name + "_indices"]) == dim
            # The same object as the root's dimension scale, attached to the signal.
            assert axis == f[name]
            assert signal.dims[dim][0] == f[name]
            assert signal.dims[dim].label == name
        assert text(signal.attrs["long_name"]) == "porosity (gas fraction)"
        assert np.isnan(signal.fillvalue)
        assert text(signal.attrs["interpretation"]) == "image"


def test_tomogram_of_format_version_1_is_still_read(files, tmp_path):
    old = tmp_path / "v1.h5"
    shutil.copy(files["tomogram"], old)
    with h5py.File(old, "r+") as f:  # the layout of format_version 1
        f.attrs["format_version"] = np.int32(1)
        for name in ("sensor", "conditions", "segments", "x", "y"):
            del f[name]
        for p in ("P1", "P2"):
            g = f["planes/" + p]
            for name in ("x", "y"):
                del g[name]
            g.attrs["clamped_pixels"] = np.int64(g.attrs["out_of_range_values"])
            for a in ("converted", "below_range", "above_range", "out_of_range", "non_finite"):
                del g.attrs[a + "_values"]
    t = libect.read_tomogram(str(old))
    assert t.format_version == 1
    assert t.x is None and t.sensor is None and t.segments == {}
    assert t.planes["P1"].range_counts["converted"] is None
    assert t.planes["P1"].range_counts["out_of_range"] >= 0
    with h5py.File(old, "r+") as f:
        f.attrs["format_version"] = np.int32(3)
    with pytest.raises(libect.FormatError, match="format_version = 3"):
        libect.read_tomogram(str(old))


def test_simulation(files):
    s = libect.read_simulation(str(files["simulation"]))
    nx, ny, nz = (int(c) for c in s.grid["cells"])
    assert s.model == "tfm"
    assert s.porosity.shape == (s.time.size, nz, ny, nx)
    assert s.mask.shape == (nz, ny, nx)
    assert (s.x.size, s.y.size, s.z.size) == (nx, ny, nz)
    lo, hi = np.asarray(s.grid["lo_m"]), np.asarray(s.grid["hi_m"])
    assert lo[2] < s.z[0] < s.z[-1] < hi[2]
    assert np.all((s.porosity >= 0) & (s.porosity <= 1))
    assert s.pressure_bottom_pa.shape == s.pressure_time.shape
    assert int(np.sum(s.particle_count)) == s.particle_position.shape[0]
    if s.particle_count.size:
        k = s.particle_count.size - 1
        assert s.particle_position[s.snapshot(k)].shape == (int(s.particle_count[k]), 3)
    assert "[" in s.scene  # TOML text
    assert isinstance(s.summary, dict)


def test_analyze_uses_the_tomograms_segment_and_sensor(files, truth, tmp_path):
    """`ect analyze velocity --segment analysis` with no sensor file: the plane spacing
    comes from the tomogram's /sensor, the window from its /segments."""
    p = run_ect("analyze", "velocity", files["tomogram"], "--segment", "analysis", "-o", tmp_path / "a", "--json")
    report = json.loads(p.stdout)
    run = report["runs"][0]
    seg = libect.read_tomogram(str(files["tomogram"]), planes=["P1"], frames=slice(0, 1)).segments["analysis"]
    assert run["window_frames"] == [seg.start, seg.stop]
    v = run["velocity"]["overall"]
    assert v["valid"]
    assert v["velocity_m_s"] == pytest.approx(truth["bubble_velocity_m_s"], rel=0.05)
    # --segment with a simulation file (which has no segments) is refused.
    p = run_ect("analyze", "pdf", files["simulation"], "--segment", "analysis", "-o", tmp_path / "c", expect=1)
    assert "--segment" in p.stderr and not (tmp_path / "c").exists()
    # A segment the tomogram lacks is refused with the ones it has.
    p = run_ect("analyze", "pdf", files["tomogram"], "--segment", "bubbling", "-o", tmp_path / "b", expect=1)
    assert "no segment 'bubbling'" in p.stderr and "analysis" in p.stderr
