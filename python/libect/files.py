"""Readers of the libect HDF5 files (layouts: data-schema/*.md of the libect repository).

Every reader opens the file with h5py, checks its ``format`` and ``format_version``
attributes, and returns a small dataclass of numpy arrays in the file's own order
(row-major, first dimension = frame) with the coordinates that go with them:
frame times [s], pixel-centre coordinates x, y [m], plane heights z [m], pair
electrode numbers. Units are SI, as in the files.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import h5py
import numpy as np

# format attribute -> versions these readers understand
SUPPORTED_VERSIONS = {
    "libect-recording": (1,),
    "libect-calibration": (1,),
    "libect-sensitivity": (1,),
    "libect-tomogram": (1, 2),
    "libect-simulation": (1,),
}


class FormatError(ValueError):
    """The file is not the libect kind asked for, or of an unsupported version."""


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


def _texts(value) -> List[str]:
    return [_text(v) for v in np.atleast_1d(value)]


def _attrs(node) -> Dict[str, object]:
    """Attributes as Python values: strings decoded, scalars unwrapped, arrays kept."""
    out = {}
    for k, v in node.attrs.items():
        if isinstance(v, (bytes, str)):
            out[k] = _text(v)
        elif isinstance(v, np.ndarray) and v.dtype.kind in "SOU":
            out[k] = _texts(v)
        elif isinstance(v, np.ndarray) and v.shape == ():
            out[k] = v[()]
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = v
    return out


def file_format(path: str) -> Tuple[str, int]:
    """(format, format_version) of a libect file; FormatError if it has none."""
    with h5py.File(path, "r") as f:
        if "format" not in f.attrs:
            raise FormatError(f"{path}: not a libect file (no 'format' attribute on /)")
        return _text(f.attrs["format"]), int(f.attrs.get("format_version", 0))


def _open(path: str, fmt: str) -> Tuple[h5py.File, int]:
    f = h5py.File(path, "r")
    try:
        found = _text(f.attrs.get("format", ""))
        if found != fmt:
            raise FormatError(f"{path}: not a {fmt} file (format = '{found}')")
        version = int(f.attrs["format_version"])
        if version not in SUPPORTED_VERSIONS[fmt]:
            raise FormatError(
                f"{path}: format_version = {version} of {fmt} is not supported by this package "
                f"(supported: {', '.join(map(str, SUPPORTED_VERSIONS[fmt]))}); update libect"
            )
    except Exception:
        f.close()
        raise
    return f, version


def _plane_names(f) -> List[str]:
    return _texts(f["planes"].attrs["plane_names"])


def _segments(group) -> Dict[str, slice]:
    """Named segments: half-open, 0-based frame ranges, as Python slices."""
    return {name: slice(int(v[0]), int(v[1])) for name, v in group.attrs.items()}


# ---------------------------------------------------------------- common parts


@dataclass
class Sensor:
    """The sensor as sensitivity (and tomogram) files store it (/sensor attributes)."""

    name: str
    electrode_count: int
    electrode_angles_rad: np.ndarray  # (E,) centre angle of electrodes 1..E, counter-clockwise from +x
    pipe_inner_radius_m: float
    plane_names: List[str]
    plane_z_m: np.ndarray  # (P,) axial plane positions [m]
    grid_size: int
    attrs: Dict[str, object]  # every stored field (data-schema/sensitivity.md)

    def plane_z(self, plane: str) -> float:
        return float(self.plane_z_m[self.plane_names.index(plane)])

    def pixel_centres(self) -> Tuple[np.ndarray, np.ndarray]:
        """x of each image column and y of each image row [m] (row 0 at y = +R)."""
        n, r = self.grid_size, self.pipe_inner_radius_m
        h = 2.0 * r / n
        x = -r + (np.arange(n) + 0.5) * h
        return x, -x


def _sensor(group) -> Sensor:
    a = _attrs(group)
    return Sensor(
        name=a["name"],
        electrode_count=int(a["electrode_count"]),
        electrode_angles_rad=np.asarray(a.get("electrode_angles_rad", []), dtype=float),
        pipe_inner_radius_m=float(a["pipe_inner_radius_m"]),
        plane_names=list(a["plane_names"]),
        plane_z_m=np.atleast_1d(np.asarray(a["plane_z_m"], dtype=float)),
        grid_size=int(a["grid_size"]),
        attrs=a,
    )


@dataclass
class Conditions:
    pressure_pa: float
    temperature_k: float
    gas: str
    particles: str
    superficial_velocity_m_s: float  # 0 = unknown


def _conditions(group) -> Conditions:
    a = _attrs(group)
    return Conditions(
        float(a["pressure_pa"]), float(a["temperature_k"]), a["gas"], a["particles"], float(a["superficial_velocity_m_s"])
    )


# ---------------------------------------------------------------- recording


@dataclass
class Recording:
    """Raw capacitances of one run (data-schema/recording.md)."""

    path: str
    attrs: Dict[str, object]
    time: np.ndarray  # (frames,) [s]
    pairs: np.ndarray  # (M, 2) 1-based electrode numbers
    capacitance: Dict[str, np.ndarray]  # plane -> (frames, M) [F]
    segments: Dict[str, slice]  # name -> frame slice [begin, end)
    conditions: Conditions

    @property
    def planes(self) -> List[str]:
        return list(self.capacitance)

    @property
    def frame_rate_hz(self) -> float:
        return float(self.attrs["frame_rate_hz"])

    def segment(self, plane: str, name: str) -> np.ndarray:
        """Capacitances of one plane in a named segment, (frames, M)."""
        return self.capacitance[plane][self.segments[name]]


def read_recording(path: str) -> Recording:
    f, _ = _open(path, "libect-recording")
    with f:
        return Recording(
            path=path,
            attrs=_attrs(f),
            time=f["time"][()],
            pairs=f["pairs"][()],
            capacitance={p: f[f"planes/{p}/capacitance"][()] for p in _plane_names(f)},
            segments=_segments(f["segments"]),
            conditions=_conditions(f["conditions"]),
        )


# ---------------------------------------------------------------- calibration


@dataclass
class PlaneCalibration:
    c_low: np.ndarray  # (M,) [F] empty vessel
    c_high: np.ndarray  # (M,) [F] packed bed
    noise_low: np.ndarray  # (M,) [F] std over the calibration frames, 0 = unknown
    noise_high: np.ndarray

    def normalise(self, capacitance: np.ndarray) -> np.ndarray:
        """lambda = (C - C_L) / (C_H - C_L) (thesis eq. 3.3), for (..., M) arrays."""
        return (capacitance - self.c_low) / (self.c_high - self.c_low)


@dataclass
class Calibration:
    """Two-point calibration of every plane (data-schema/calibration.md)."""

    path: str
    attrs: Dict[str, object]
    pairs: np.ndarray  # (M, 2)
    planes: Dict[str, PlaneCalibration]


def read_calibration(path: str) -> Calibration:
    f, _ = _open(path, "libect-calibration")
    with f:
        planes = {}
        for p in _plane_names(f):
            g = f[f"planes/{p}"]
            planes[p] = PlaneCalibration(*(g[k][()] for k in ("c_low", "c_high", "noise_low", "noise_high")))
        return Calibration(path=path, attrs=_attrs(f), pairs=f["pairs"][()], planes=planes)


# ---------------------------------------------------------------- sensitivity


@dataclass
class Sensitivity:
    """Sensitivity matrix of a sensor (data-schema/sensitivity.md)."""

    path: str
    attrs: Dict[str, object]
    sensor: Sensor
    pairs: np.ndarray  # (M, 2)
    mask: np.ndarray  # (n, n) bool, True = imaged pixel; [row, col], row 0 at y = +R
    x: np.ndarray  # (n,) pixel-centre x of each column [m]
    y: np.ndarray  # (n,) pixel-centre y of each row [m]
    raw: np.ndarray  # (M, n, n) s_m(p) [F]
    normalised: np.ndarray  # (M, n, n) S_m(p) [1], 0 outside the mask
    capacitance: Dict[str, np.ndarray]  # empty_matrix, full_matrix (E, E); pair_empty, pair_full, gas_derivative (M,)
    solver: Dict[str, object]


def read_sensitivity(path: str) -> Sensitivity:
    f, _ = _open(path, "libect-sensitivity")
    with f:
        sensor = _sensor(f["sensor"])
        x, y = sensor.pixel_centres()
        return Sensitivity(
            path=path,
            attrs=_attrs(f),
            sensor=sensor,
            pairs=f["pairs"][()],
            mask=f["mask"][()].astype(bool),
            x=x,
            y=y,
            raw=f["sensitivity/raw"][()],
            normalised=f["sensitivity/normalised"][()],
            capacitance={k: v[()] for k, v in f["capacitance"].items()},
            solver=_attrs(f["solver"]),
        )


# ---------------------------------------------------------------- tomogram


@dataclass
class TomogramPlane:
    name: str
    porosity: np.ndarray  # (frames, n, n) gas fraction; NaN outside the mask and in flagged frames
    permittivity: np.ndarray  # (frames, n, n) normalised permittivity K_EN
    frame_flags: np.ndarray  # (frames,) uint8: 0 ok, bit 1 input NaN/inf, bit 2 saturated
    # Pixel values (mask pixels x frames) by K_EN: converted, below_range (< 0),
    # above_range (> 1), out_of_range (the sum), non_finite. format_version 1 stored
    # only out_of_range (as clamped_pixels); the others are then None.
    range_counts: Dict[str, Optional[int]]
    z_m: Optional[float]  # plane height [m], None if the file has no sensor


@dataclass
class Tomogram:
    """Reconstructed images of every plane (data-schema/tomogram.md).

    Images are (frames, n, n) with [frame, row, col]; row 0 is at y = +R, so
    ``y`` decreases along axis 1. ``x``/``y`` are None for format_version 1 files.
    """

    path: str
    format_version: int
    attrs: Dict[str, object]
    time: np.ndarray  # (frames,) [s]
    x: Optional[np.ndarray]  # (n,) [m]
    y: Optional[np.ndarray]  # (n,) [m]
    mask: np.ndarray  # (n, n) bool
    sensor: Optional[Sensor]
    conditions: Optional[Conditions]
    segments: Dict[str, slice]
    planes: Dict[str, TomogramPlane]
    parameters: Dict[str, object] = field(default_factory=dict)  # the reconstruction's parameters (JSON)

    @property
    def frame_rate_hz(self) -> float:
        return float(self.attrs["frame_rate_hz"])

    def plane_mean(self, plane: str, quantity: str = "porosity") -> np.ndarray:
        """Mean over the mask of each frame, (frames,)."""
        images = getattr(self.planes[plane], quantity)
        return np.nanmean(np.where(self.mask, images, np.nan), axis=(1, 2))


def read_tomogram(path: str, planes: Optional[List[str]] = None, frames: Optional[slice] = None) -> Tomogram:
    """Reads a tomogram; `planes` (default all) and `frames` (a slice, default all)
    select a part, read as a hyperslab (other chunks are not decompressed)."""
    f, version = _open(path, "libect-tomogram")
    sel = frames if frames is not None else slice(None)
    with f:
        names = _plane_names(f)
        if planes is not None:
            missing = [p for p in planes if p not in names]
            if missing:
                raise KeyError(f"{path}: no plane {missing[0]!r} (planes: {', '.join(names)})")
            names = list(planes)
        sensor = _sensor(f["sensor"]) if "sensor" in f else None
        out = {}
        for p in names:
            g = f[f"planes/{p}"]
            a = _attrs(g)
            if version == 1:
                counts = dict(converted=None, below_range=None, above_range=None, non_finite=None,
                              out_of_range=int(a["clamped_pixels"]))
            else:
                counts = {k: int(a[k + "_values"]) for k in
                          ("converted", "below_range", "above_range", "out_of_range", "non_finite")}
            out[p] = TomogramPlane(
                name=p,
                porosity=g["porosity"][sel],
                permittivity=g["permittivity"][sel],
                frame_flags=g["frame_flags"][sel],
                range_counts=counts,
                z_m=sensor.plane_z(p) if sensor and p in sensor.plane_names else None,
            )
        attrs = _attrs(f)
        params = json.loads(attrs["parameters"]) if attrs.get("parameters") else {}
        return Tomogram(
            path=path,
            format_version=version,
            attrs=attrs,
            time=f["time"][sel],
            x=f["x"][()] if "x" in f else None,
            y=f["y"][()] if "y" in f else None,
            mask=f["mask"][()].astype(bool),
            sensor=sensor,
            conditions=_conditions(f["conditions"]) if "conditions" in f else None,
            segments=_segments(f["segments"]) if "segments" in f else {},
            planes=out,
            parameters=params,
        )


# ---------------------------------------------------------------- simulation


@dataclass
class Simulation:
    """A DPM or TFM run (data-schema/simulation.md). Field frames are
    (frames, nz, ny, nx) with cell centres ``x``, ``y``, ``z`` [m]."""

    path: str
    attrs: Dict[str, object]
    model: str  # "dpm" | "tfm"
    scene: str  # TOML text
    summary: Dict[str, object]
    grid: Dict[str, object]
    mask: np.ndarray  # (nz, ny, nx) bool
    x: np.ndarray  # (nx,) cell centres [m]
    y: np.ndarray  # (ny,)
    z: np.ndarray  # (nz,)
    time: np.ndarray  # (frames,) [s]
    porosity: np.ndarray  # (frames, nz, ny, nx)
    pressure_time: np.ndarray
    pressure_bottom_pa: np.ndarray
    pressure_top_pa: np.ndarray
    bed_height_time: np.ndarray
    bed_height_m: np.ndarray
    particle_time: np.ndarray  # (snapshots,)
    particle_count: np.ndarray  # (snapshots,)
    particle_id: np.ndarray  # (R,)
    particle_position: np.ndarray  # (R, 3) [m]
    particle_velocity: np.ndarray  # (R, 3) [m/s]
    particle_diameter: np.ndarray  # (R,) [m]

    def snapshot(self, k: int) -> slice:
        """Rows of particle snapshot k in the particle arrays."""
        start = int(np.sum(self.particle_count[:k]))
        return slice(start, start + int(self.particle_count[k]))


def read_simulation(path: str) -> Simulation:
    f, _ = _open(path, "libect-simulation")
    with f:
        grid = _attrs(f["grid"])
        cells = np.asarray(grid["cells"], dtype=int)
        lo = np.asarray(grid["lo_m"], dtype=float)
        hi = np.asarray(grid["hi_m"], dtype=float)
        centres = [lo[i] + (np.arange(cells[i]) + 0.5) * (hi[i] - lo[i]) / cells[i] for i in range(3)]
        p = f["particles"]
        return Simulation(
            path=path,
            attrs=_attrs(f),
            model=_text(f.attrs["model"]),
            scene=_text(f["scene"][()]),
            summary=json.loads(_text(f["summary"][()]) or "{}"),
            grid=grid,
            mask=f["grid/mask"][()].astype(bool),
            x=centres[0],
            y=centres[1],
            z=centres[2],
            time=f["time"][()],
            porosity=f["fields/porosity"][()],
            pressure_time=f["pressure/time"][()],
            pressure_bottom_pa=f["pressure/bottom_pa"][()],
            pressure_top_pa=f["pressure/top_pa"][()],
            bed_height_time=f["bed_height/time"][()],
            bed_height_m=f["bed_height/height_m"][()],
            particle_time=p["time"][()],
            particle_count=p["count"][()],
            particle_id=p["id"][()],
            particle_position=p["position"][()],
            particle_velocity=p["velocity"][()],
            particle_diameter=p["diameter"][()],
        )


_READERS = {
    "libect-recording": read_recording,
    "libect-calibration": read_calibration,
    "libect-sensitivity": read_sensitivity,
    "libect-tomogram": read_tomogram,
    "libect-simulation": read_simulation,
}


def read(path: str):
    """Reads any libect file with the reader of its ``format`` attribute."""
    fmt, _ = file_format(path)
    if fmt not in _READERS:
        raise FormatError(f"{path}: format = '{fmt}' is not a libect format ({', '.join(_READERS)})")
    return _READERS[fmt](path)
