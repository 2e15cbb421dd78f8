"""Read libect files into numpy arrays with coordinates.

>>> import libect
>>> t = libect.read_tomogram("tomograms.h5")
>>> t.planes["P1"].porosity.shape, t.x.shape, t.time.shape
"""
# libect.core (the pybind11 module, docs/python.md) is built into <build>/python/libect/:
# a second folder of this package when <build>/python is on sys.path.
__path__ = __import__("pkgutil").extend_path(__path__, __name__)

from .files import (  # noqa: F401
    Calibration,
    Conditions,
    FormatError,
    PlaneCalibration,
    Recording,
    Sensitivity,
    Sensor,
    Simulation,
    Tomogram,
    TomogramPlane,
    file_format,
    read,
    read_calibration,
    read_recording,
    read_sensitivity,
    read_simulation,
    read_tomogram,
)

__version__ = "0.1.0"
