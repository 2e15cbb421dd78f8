#include "ect/io/tomogram_vtkhdf.hpp"

#include <cstdint>
#include <filesystem>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/version.hpp"
#include "hdf5.hpp"

namespace ect::io {

VtkhdfSummary write_tomogram_vtkhdf(const std::string& tomogram_path, const std::string& plane,
                                    const std::string& vtkhdf_path) {
  namespace fs = std::filesystem;
  const data::Tomogram t = read_tomogram_header(tomogram_path);
  if (!t.sensor)
    throw DataError("file " + tomogram_path + ": no /sensor (a tomogram of format_version 1): the pixel "
                    "coordinates are unknown; image the recording again with this libect (ect reconstruct)");
  std::string names;
  bool found = false;
  for (const auto& p : t.planes) {
    names += (names.empty() ? "" : ", ") + p.name;
    found = found || p.name == plane;
  }
  if (!found) throw DataError("file " + tomogram_path + ": no plane '" + plane + "' (planes: " + names + ")");
  const long frames = t.time_s.size();
  if (frames < 1) throw DataError("file " + tomogram_path + ": no frames; nothing to show over time");
  const int n = t.grid_size;
  const geometry::PixelGrid grid(*t.sensor);
  const double r = grid.radius(), h = grid.pixel_size();
  double z = 0.0;
  for (const auto& sp : t.sensor->planes)
    if (sp.name == plane) z = sp.z_m;

  VtkhdfSummary sum;
  sum.path = vtkhdf_path;
  sum.plane = plane;
  sum.frames = frames;
  sum.grid_size = n;
  const fs::path tomo = fs::absolute(tomogram_path).lexically_normal();
  const fs::path out = fs::absolute(vtkhdf_path).lexically_normal();
  sum.data_file = tomo.parent_path() == out.parent_path() ? tomo.filename().string() : tomo.string();

  h5::write_file_atomic(vtkhdf_path, [&](const h5::Node& root) {
    // Outside /VTKHDF: what the file shows (ignored by VTK).
    root.set_attr("description", "VTKHDF view of plane " + plane + " of the libect tomogram " + sum.data_file +
                                     " (external links to its datasets; open in ParaView >= 5.12)");
    root.set_attr("tomogram", sum.data_file);
    root.set_attr("plane", plane);
    root.set_attr("toolkit_version", std::string(kVersion));
    const h5::Node v = root.create_group("VTKHDF");
    v.set_attr_int64("Version", std::vector<long long>{kVtkhdfVersionMajor, kVtkhdfVersionMinor});
    v.set_attr("Type", "ImageData");
    v.set_attr_int64("WholeExtent", std::vector<long long>{0, n, 0, n, 0, 0});
    v.set_attr("Origin", std::vector<double>{-r, r, z});
    v.set_attr("Spacing", std::vector<double>{h, h, h});
    v.set_attr("Direction", std::vector<double>{1, 0, 0, 0, -1, 0, 0, 0, -1});
    v.create_group("PointData");
    v.create_group("FieldData");
    const h5::Node cells = v.create_group("CellData");
    cells.set_attr("Scalars", "porosity");  // the active array ParaView colours by
    for (const char* q : {"porosity", "permittivity"})
      cells.external_link(q, sum.data_file, "/planes/" + plane + "/" + q);
    std::vector<std::uint8_t> mask(t.mask.begin(), t.mask.end());
    cells.write_dataset("mask", mask.data(), {1, static_cast<hsize_t>(n), static_cast<hsize_t>(n)});
    const h5::Node steps = v.create_group("Steps");
    steps.set_attr_int64("NSteps", frames);
    steps.external_link("Values", sum.data_file, "/time");
    const h5::Node offsets = steps.create_group("CellDataOffsets");
    const std::vector<std::int64_t> zero(static_cast<std::size_t>(frames), 0);
    offsets.write_dataset("mask", zero.data(), {static_cast<hsize_t>(frames)});
  });
  return sum;
}

}  // namespace ect::io
