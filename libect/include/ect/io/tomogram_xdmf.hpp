#pragma once
// XDMF (eXtensible Data Model and Format, version 2) description of a tomogram file,
// so that ParaView and VisIt open the image stack over time. The XML only references
// the datasets of the HDF5 file (no copy of the images): per plane a temporal
// collection with one grid per frame, whose cell attributes `porosity` and
// `permittivity` are hyperslabs [frame, 0, 0] + [1, n, n] of /planes/<name>/<quantity>,
// and `mask` is /mask. The grid is a 2DSMesh of (n+1) x (n+1) nodes at the pixel
// corners, x = -R + col h, y = R - row h (h = 2R/n, row 0 at the top as in the file),
// z = the plane's height (sensor plane_z_m), so that the planes stand at their heights;
// the node coordinates are written once, inline, and referenced by every frame.
// Cells are in the file's order [row][col]. Layout of the tomogram: data-schema/tomogram.md.
#include <string>

namespace ect::io {

struct XdmfSummary {
  std::string path;       // the XDMF file written
  std::string data_file;  // the HDF5 file name as referenced (relative to the XDMF file's folder)
  long frames = 0;
  int planes = 0;
  int grid_size = 0;
};

// Writes `xdmf_path` (atomically: temporary + rename) describing `tomogram_path`. The
// HDF5 file is referenced by its file name when both lie in one folder, else by its
// absolute path. Throws DataError if the tomogram has no sensor (format_version 1:
// no pixel coordinates) or cannot be read, Error if the XDMF file cannot be written.
XdmfSummary write_tomogram_xdmf(const std::string& tomogram_path, const std::string& xdmf_path);

}  // namespace ect::io
