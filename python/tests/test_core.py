"""libect.core, the pybind11 module (docs/python.md), against `ect` on the files of conftest.py.

Skips when the module is not built (no pybind11-dev / python3-dev), unless CTest says that
CMake built it (ECT_CORE_EXPECTED=1): then a failing import fails the tests.
"""
import json
import os

import numpy as np
import pytest

import libect

from conftest import SENSOR, run_ect


@pytest.fixture(scope="session")  # session: set up (and skipped) before the files fixture
def core():
    try:
        import libect.core as module
    except ImportError as e:
        if os.environ.get("ECT_CORE_EXPECTED") == "1":
            pytest.fail(f"libect.core was built by CMake but does not import: {e}")
        pytest.skip(f"libect.core is not built (needs pybind11-dev and python3-dev): {e}")
    return module


@pytest.fixture(scope="session")
def sensor(core):
    return core.load_sensor(str(SENSOR))


# `ect reconstruct` options and the same as keyword arguments of core.Reconstructor (both
# planes for the defaults, one plane for the others, to keep the test short).
METHODS = [
    ([], {}),  # the defaults: Landweber towards the LBP image, float32, secant rows
    (["--method", "tikhonov", "--precision", "float64", "--plane", "P2"], {"method": "tikhonov", "precision": "float64"}),
    (["--method", "ilbp", "--iterations", "20", "--plane", "P1"], {"method": "ilbp", "iterations": 20}),
]


@pytest.mark.parametrize("cli_args,kwargs", METHODS, ids=["landweber", "tikhonov", "ilbp"])
def test_reconstruct_equals_the_cli(core, sensor, files, tmp_path, cli_args, kwargs):
    out = tmp_path / "tomograms.h5"
    # Without drift correction `ect reconstruct` normalises with the calibration as stored,
    # which is what the frames given to the bindings are normalised with below.
    summary = json.loads(run_ect("reconstruct", files["recording"], "--sensitivity", files["sensitivity"],
                                 "--calibration", files["calibration"], "-o", out, "--no-drift-correction",
                                 "--json", *cli_args).stdout)
    assert not any("pressure" in n for n in summary["notes"]), summary["notes"]
    t = libect.read_tomogram(str(out))
    rec = libect.read_recording(str(files["recording"]))
    cal = libect.read_calibration(str(files["calibration"]))
    s = libect.read_sensitivity(str(files["sensitivity"]))
    recon = core.Reconstructor(core.Sensitivity(sensor, s.normalised), **kwargs)
    assert recon.options["method"] == summary["method"]
    assert recon.sigma_max == pytest.approx(summary["sigma_max"], rel=1e-12)
    p = t.parameters
    conv = core.Concentration(model=t.attrs["model"], packing_fraction=t.attrs["packing_fraction"],
                              k_high=p["k_high"], k_low=p["k_low"], range_policy=p["range_policy"])
    mask = t.mask
    for name, plane in t.planes.items():
        cn = core.normalise(rec.capacitance[name], cal.planes[name].c_low, cal.planes[name].c_high)
        np.testing.assert_allclose(cn, (rec.capacitance[name] - cal.planes[name].c_low)
                                   / (cal.planes[name].c_high - cal.planes[name].c_low), rtol=1e-12, atol=1e-12)
        k = recon.reconstruct(cn)
        assert k.shape == (t.time.size, mask.shape[0], mask.shape[1]) and k.dtype == np.float64
        assert np.all(np.isnan(k[:, ~mask]))
        ok = plane.frame_flags == 0  # flagged frames are NaN in the file
        assert ok.sum() > 0.9 * ok.size
        # The file holds float32(K_EN): the bindings' K_EN rounds to those values, to the last
        # float32 bit (the CLI multiplies blocks of 256 frames through OpenBLAS, the bindings all
        # frames at once; a double result a few ulp apart can round to the neighbouring float32)...
        stored = plane.permittivity[ok][:, mask]
        diff = np.abs(k[ok][:, mask].astype(np.float32) - stored)
        assert np.all(diff <= np.spacing(np.abs(stored))), (name, diff.max())
        assert np.mean(diff > 0) < 1e-4, (name, np.mean(diff > 0))
        # ... and lies within float32 rounding of them.
        np.testing.assert_allclose(k[ok][:, mask], plane.permittivity[ok][:, mask], rtol=1e-7, atol=1e-7)
        # The concentration model on those float32 images gives the file's porosity.
        por = conv.porosity(plane.permittivity[ok])
        assert por.dtype == np.float32
        np.testing.assert_array_equal(por, plane.porosity[ok])


def test_sensitivity_matches_the_cli_file(core, sensor, files):
    s = core.sensitivity(sensor, spacing_m=0.006)  # `ect sensitivity --spacing-mm 6` of conftest.py
    f = libect.read_sensitivity(str(files["sensitivity"]))
    n = sensor.grid_size
    assert s.normalised.shape == f.normalised.shape == (sensor.pair_count, n, n)
    np.testing.assert_allclose(s.normalised, f.normalised, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(s.pair_empty, f.capacitance["pair_empty"], rtol=1e-9)
    assert s.resolution["spacing_m"] == 0.006
    np.testing.assert_array_equal(s.mask, f.mask)
    np.testing.assert_allclose(s.x, f.x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.y, f.y, rtol=0, atol=1e-15)
    assert s.y[0] > 0 > s.y[-1]  # row 0 at the top
    np.testing.assert_array_equal(sensor.pairs, f.pairs)
    assert sensor.plane_names == f.sensor.plane_names
    np.testing.assert_allclose(sensor.electrode_angles_rad, f.sensor.electrode_angles_rad, atol=1e-15)


def test_shapes_zero_copy_input_and_uniform_beds(core, sensor, files):
    f = libect.read_sensitivity(str(files["sensitivity"]))
    sens = core.Sensitivity(sensor, f.normalised)
    for method in ("lbp", "tikhonov", "landweber", "ilbp", "projected-landweber"):
        r = core.Reconstructor(sens, method=method, precision="float64")
        n = r.grid_size
        # Secant row scaling with the LBP prior images both calibration points exactly.
        for level in (0.0, 1.0):
            img = r.reconstruct(np.full(r.pair_count, level))
            assert img.shape == (n, n)
            np.testing.assert_allclose(img[r.mask], level, atol=1e-9, err_msg=method)
    r = core.Reconstructor(sens, method="lbp")
    cn = np.random.default_rng(1).uniform(0, 1, (7, r.pair_count))
    img, summary = r.reconstruct(cn, with_summary=True)
    assert img.shape == (7, n, n) and summary["frames"] == 7 and summary["method"] == "lbp"
    # A Fortran-ordered or float32 block is converted, with the same result.
    np.testing.assert_array_equal(r.reconstruct(np.asfortranarray(cn)), img)
    np.testing.assert_allclose(r.reconstruct(cn.astype(np.float32)), r.reconstruct(cn.astype(np.float32).astype(float)))
    # LBP is linear: the operator reproduces the images on the masked pixels.
    op = r.linear_operator
    assert op.shape == (r.pixel_count, r.pair_count) == (int(r.mask.sum()), 66)
    np.testing.assert_allclose(img[:, r.mask], cn @ op.T, rtol=1e-6, atol=1e-6)
    assert core.Reconstructor(sens, method="ilbp").linear_operator is None
    assert core.reconstruction_defaults()["prior"] == "lbp"


def test_library_errors_become_exceptions_with_the_library_message(core, sensor, files):
    f = libect.read_sensitivity(str(files["sensitivity"]))
    sens = core.Sensitivity(sensor, f.normalised)
    with pytest.raises(core.OptionError, match=r"method = 'foo' is not one of lbp\|ilbp\|tikhonov"):
        core.Reconstructor(sens, method="foo")
    with pytest.raises(ValueError, match="iterations"):  # OptionError is a ValueError too
        core.Reconstructor(sens, iterations=-1)
    with pytest.raises(TypeError, match="unknown keyword argument 'metod'.*known: method, iterations"):
        core.Reconstructor(sens, metod="lbp")
    with pytest.raises(TypeError, match="iterations = 'many' has the wrong type"):
        core.Reconstructor(sens, iterations="many")
    r = core.Reconstructor(sens, method="lbp")
    with pytest.raises(core.DataError, match=r"shape \(3, 5\), expected \(frames, 66\)"):
        r.reconstruct(np.ones((3, 5)))
    with pytest.raises(core.OptionError, match="spacing_m = -1 violates"):
        core.sensitivity(sensor, spacing_m=-1.0)
    with pytest.raises(core.DataError, match=r"expected \(66, 32, 32\)"):
        core.Sensitivity(sensor, f.normalised[:10])
    with pytest.raises(core.Error, match="no_such.toml"):
        core.load_sensor("no_such.toml")
    with pytest.raises(core.OptionError, match="k_high"):
        core.Concentration(k_high=0.5, k_low=1.0)
    with pytest.raises(core.DataError, match="C_H <= C_L|C_H"):
        core.normalise(np.ones((2, 3)), np.ones(3), np.ones(3))
    assert issubclass(core.DataError, core.Error) and issubclass(core.OptionError, ValueError)


def test_concentration_and_analysis(core, sensor, files):
    conv = core.Concentration(model="parallel", packing_fraction=0.6, range_policy="clamp")
    # Parallel model: X = K_EN, porosity = 1 - alpha X; clamp keeps K_EN in [0, 1].
    k = np.array([[-0.2, 0.0, 0.5], [1.0, 1.3, np.nan]])
    por, summary = conv.porosity(k, with_summary=True)
    np.testing.assert_allclose(por, [[1.0, 1.0, 0.7], [0.4, 0.4, np.nan]])
    assert summary == {"values": 6, "below_range": 1, "above_range": 1, "non_finite": 1, "limited": 0}
    assert conv.options["model"] == "parallel" and core.concentration_defaults()["model"] == "inverted-maxwell"
    np.testing.assert_allclose(conv.volume_fraction(np.array([0.25])), [0.25])
    np.testing.assert_allclose(conv.porosity([0.0, 1.0]), [1.0, 0.4])  # a list is converted like numpy does
    with pytest.raises(TypeError):
        conv.porosity(["a"])
    inv = core.Concentration()
    x = np.linspace(0, 1, 5)
    np.testing.assert_allclose(inv.volume_fraction(inv.normalised_permittivity(x)), x, atol=1e-12)
    k_h = core.packed_bed_permittivity(2.25, 1.00056, 0.6)
    assert k_h == pytest.approx(2.25 * 0.6 + 1.00056 * 0.4)

    t = libect.read_tomogram(str(files["tomogram"]))
    por = t.planes["P1"].porosity
    pdf = core.porosity_pdf(por, t.mask, bin_width=0.02, window=(0, 500))
    values = por[:500][:, t.mask]
    values = values[np.all(np.isfinite(values), axis=1)]
    assert pdf.frames_used == values.shape[0] and pdf.total_count == values.size
    assert pdf.mean == pytest.approx(values.astype(np.float64).mean(), rel=1e-9)
    assert pdf.integral == pytest.approx(1.0)
    assert pdf.bin_width == 0.02 and pdf.density.shape == pdf.centres.shape == (len(pdf.counts),)
    prof = core.radial_profile(por, t.mask, ring_count=14)
    assert prof.porosity.shape == (14,) and prof.pixel_count == [58] * 14
    assert prof.mean_image.shape == t.mask.shape and np.all(np.isnan(prof.mean_image[~t.mask]))
    assert np.all(np.diff(prof.mean_radius) > 0)
    with pytest.raises(core.OptionError, match="ring_count"):
        core.radial_profile(por, t.mask, ring_count=0)
    with pytest.raises(core.DataError, match=r"mask has shape \(3, 3\)"):
        core.porosity_pdf(por, np.ones((3, 3), bool))
