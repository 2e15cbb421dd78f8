#pragma once
// VTKHDF (VTK's HDF5 format, version 2.0: ImageData with time steps, read by vtkHDFReader of
// VTK >= 9.3 / ParaView >= 5.12) view of ONE plane of a tomogram, so that ParaView opens the
// image stack over time. Specification: docs.vtk.org, "VTKHDF File Format" (2.0 added
// temporal ImageData: arrays gain a leading time dimension, /VTKHDF/Steps holds NSteps and
// the time values).
//
// The images are not copied: /VTKHDF/CellData/porosity and .../permittivity are HDF5 external
// links to /planes/<plane>/porosity and .../permittivity of the tomogram (frames x n x n
// float32: for a 2-D WholeExtent the reader expects exactly (time, y, x) arrays), and
// /VTKHDF/Steps/Values links to /time. Only the mask is copied, as a (1, n, n) uint8 cell
// array whose Steps/CellDataOffsets/mask are all 0, so that every step shows the same one
// (n^2 bytes: an (n, n) dataset cannot be linked, it lacks the time dimension).
//
// Geometry (cells = pixels): WholeExtent [0 n 0 n 0 0] (n x n cells, one layer of points),
// Spacing h = 2R/n, Origin (-R, +R, z_plane) = the top-left pixel corner, Direction
// diag(1, -1, -1): index i runs along +x, j along -y (row 0 at the top, as in the file), and
// the matrix is a rotation (determinant +1), not a reflection. Cell (i, j) is pixel
// (row j, col i), centred at (x_i, y_j) of the tomogram's /x, /y.
//
// The tomogram is referenced by its file name when both files lie in one folder (HDF5
// resolves a relative external link from the linking file's folder), else by its absolute
// path. Layout of the tomogram: data-schema/tomogram.md.
#include <string>

namespace ect::io {

// VTKHDF version written (VTKHDF 2.0: temporal ImageData).
inline constexpr int kVtkhdfVersionMajor = 2;
inline constexpr int kVtkhdfVersionMinor = 0;

struct VtkhdfSummary {
  std::string path;       // the VTKHDF file written
  std::string data_file;  // the tomogram as the external links name it
  std::string plane;
  long frames = 0;
  int grid_size = 0;
};

// Writes `vtkhdf_path` (atomically: temporary + rename) for plane `plane` of `tomogram_path`.
// Throws DataError if the tomogram has no sensor (format_version 1: no pixel coordinates),
// no such plane (the message lists the planes), no frames, or cannot be read; Error if the
// file cannot be written.
VtkhdfSummary write_tomogram_vtkhdf(const std::string& tomogram_path, const std::string& plane,
                                    const std::string& vtkhdf_path);

}  // namespace ect::io
