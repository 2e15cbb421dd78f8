"""Read libect files into numpy arrays with coordinates.

>>> import libect
>>> t = libect.read_tomogram("tomograms.h5")
>>> t.planes["P1"].porosity.shape, t.x.shape, t.time.shape
"""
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
