"""`ect export --format xdmf`: the XML parsed with xml.etree, every referenced dataset
opened with h5py and its shape compared with the one the XDMF states."""
import json
import xml.etree.ElementTree as ET

import h5py
import numpy as np

import libect

from conftest import run_ect


def dims(item):
    return tuple(int(v) for v in item.get("Dimensions").split())


def test_xdmf_references_the_tomograms_datasets(files, tmp_path):
    tomo = files["tomogram"]
    report = json.loads(run_ect("export", tomo, "--format", "xdmf", "--json").stdout)
    xdmf = tomo.with_suffix(".xdmf")
    assert report["output"] == str(xdmf)
    assert report["data_file"] == tomo.name  # beside the HDF5 file: referenced by name
    t = libect.read_tomogram(str(tomo))
    n = t.mask.shape[0]
    root = ET.parse(xdmf).getroot()
    assert root.tag == "Xdmf"
    domain = root.find("Domain")
    nodes = {d.get("Name"): d for d in domain.findall("DataItem")}
    collections = domain.findall("Grid")
    assert [g.get("Name") for g in collections] == list(t.planes)
    with h5py.File(tomo, "r") as f:
        for coll in collections:
            plane = coll.get("Name")
            assert coll.get("CollectionType") == "Temporal"
            frames = coll.findall("Grid")
            assert len(frames) == t.time.size == report["frames"]
            times = np.array([float(g.find("Time").get("Value")) for g in frames])
            np.testing.assert_array_equal(times, t.time)
            # Node coordinates: the pixel corners in metres at the plane's height.
            xyz = np.array(nodes["nodes_" + plane].text.split(), dtype=float).reshape(-1, 3)
            assert xyz.shape == ((n + 1) ** 2, 3) == dims(nodes["nodes_" + plane])
            corners_x = xyz[: n + 1, 0]
            np.testing.assert_allclose((corners_x[:-1] + corners_x[1:]) / 2, t.x, atol=1e-12)
            corners_y = xyz[:: n + 1, 1]
            np.testing.assert_allclose((corners_y[:-1] + corners_y[1:]) / 2, t.y, atol=1e-12)
            assert np.all(xyz[:, 2] == t.planes[plane].z_m)
            for k in (0, len(frames) // 2, len(frames) - 1):
                g = frames[k]
                topo = g.find("Topology")
                assert dims_of(topo.get("NumberOfElements")) == (n + 1, n + 1)
                ref = g.find("Geometry/DataItem")
                assert ref.get("Reference") == "XML" and f'"nodes_{plane}"' in ref.text
                attrs = {a.get("Name"): a for a in g.findall("Attribute")}
                assert set(attrs) == {"porosity", "permittivity", "mask"}
                for q in ("porosity", "permittivity"):
                    slab = attrs[q].find("DataItem")
                    assert slab.get("ItemType") == "HyperSlab" and dims(slab) == (1, n, n)
                    select, heavy = slab.findall("DataItem")
                    start, stride, count = np.array(select.text.split(), dtype=int).reshape(3, 3)
                    assert list(start) == [k, 0, 0] and list(stride) == [1, 1, 1] and list(count) == [1, n, n]
                    file_name, path = heavy.text.strip().split(":", 1)
                    assert heavy.get("Format") == "HDF" and file_name == tomo.name
                    ds = f[path]  # the dataset exists, with the stated shape and type
                    assert ds.shape == dims(heavy) == (t.time.size, n, n)
                    assert ds.dtype == np.float32 and heavy.get("Precision") == "4"
                    assert path == f"/planes/{plane}/{q}"
                    np.testing.assert_array_equal(ds[k], getattr(t.planes[plane], q)[k])
                mask = attrs["mask"].find("DataItem")
                file_name, path = mask.text.strip().split(":", 1)
                assert f[path].shape == dims(mask) == (n, n)
    # Elsewhere than beside the HDF5 file it is referenced by its absolute path.
    other = tmp_path / "view.xdmf"
    report = json.loads(run_ect("export", tomo, "--format", "xdmf", "-o", other, "--json").stdout)
    assert report["data_file"] == str(tomo.resolve())
    assert ET.parse(other).getroot().find(".//DataItem[@Format='HDF']").text.startswith(str(tomo.resolve()))
    # A format it does not know is a usage error.
    run_ect("export", tomo, "--format", "vtk", expect=2)


def dims_of(text):
    return tuple(int(v) for v in text.split())
