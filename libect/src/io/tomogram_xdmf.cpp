#include "ect/io/tomogram_xdmf.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/core/xml.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/tomogram_file.hpp"

namespace ect::io {
namespace {

namespace fs = std::filesystem;

// Shortest text that reads back as the same double.
std::string num(double v) {
  char buf[32];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}


}  // namespace

XdmfSummary write_tomogram_xdmf(const std::string& tomogram_path, const std::string& xdmf_path) {
  const data::Tomogram t = read_tomogram_header(tomogram_path);
  if (!t.sensor)
    throw DataError("file " + tomogram_path + ": no /sensor (a tomogram of format_version 1): the pixel "
                    "coordinates are unknown; image the recording again with this libect (ect reconstruct)");
  const int n = t.grid_size;
  const long frames = t.time_s.size();
  const geometry::PixelGrid grid(*t.sensor);
  const double r = grid.radius(), h = grid.pixel_size();

  XdmfSummary sum;
  sum.path = xdmf_path;
  sum.frames = frames;
  sum.planes = static_cast<int>(t.planes.size());
  sum.grid_size = n;
  const fs::path tomo = fs::absolute(tomogram_path).lexically_normal();
  const fs::path xdmf = fs::absolute(xdmf_path).lexically_normal();
  sum.data_file = tomo.parent_path() == xdmf.parent_path() ? tomo.filename().string() : tomo.string();
  const std::string data = xml_escape(sum.data_file);
  const std::string nodes = std::to_string(n + 1) + " " + std::to_string(n + 1);
  const std::string cells = std::to_string(n) + " " + std::to_string(n);
  const std::string stack = std::to_string(frames) + " " + cells;

  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n <Domain>\n";
  // Node coordinates of each plane, once: (n+1)^2 points x, y, z, x fastest.
  for (const auto& p : t.planes) {
    double z = 0.0;
    for (const auto& sp : t.sensor->planes)
      if (sp.name == p.name) z = sp.z_m;
    x << "  <DataItem Name=\"nodes_" << xml_escape(p.name) << "\" Dimensions=\"" << (n + 1) * (n + 1)
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">\n";
    for (int row = 0; row <= n; ++row) {
      x << "   ";
      for (int col = 0; col <= n; ++col) x << ' ' << num(-r + col * h) << ' ' << num(r - row * h) << ' ' << num(z);
      x << "\n";
    }
    x << "  </DataItem>\n";
  }
  for (const auto& p : t.planes) {
    const std::string name = xml_escape(p.name);
    x << "  <Grid Name=\"" << name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (long f = 0; f < frames; ++f) {
      x << "   <Grid Name=\"" << name << " frame " << f << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << num(t.time_s[f]) << "\"/>\n"
        << "    <Topology TopologyType=\"2DSMesh\" NumberOfElements=\"" << nodes << "\"/>\n"
        << "    <Geometry GeometryType=\"XYZ\"><DataItem Reference=\"XML\">/Xdmf/Domain/DataItem[@Name=\"nodes_" << name
        << "\"]</DataItem></Geometry>\n";
      for (const char* q : {"porosity", "permittivity"})
        x << "    <Attribute Name=\"" << q << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
          << "     <DataItem ItemType=\"HyperSlab\" Dimensions=\"1 " << cells << "\" Type=\"HyperSlab\">\n"
          << "      <DataItem Dimensions=\"3 3\" Format=\"XML\">" << f << " 0 0 1 1 1 1 " << cells << "</DataItem>\n"
          << "      <DataItem Dimensions=\"" << stack << "\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">"
          << data << ":/planes/" << name << "/" << q << "</DataItem>\n"
          << "     </DataItem>\n    </Attribute>\n";
      x << "    <Attribute Name=\"mask\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        << "     <DataItem Dimensions=\"" << cells << "\" NumberType=\"UChar\" Precision=\"1\" Format=\"HDF\">" << data
        << ":/mask</DataItem>\n    </Attribute>\n   </Grid>\n";
    }
    x << "  </Grid>\n";
  }
  x << " </Domain>\n</Xdmf>\n";

  const std::string tmp = xdmf_path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    out << x.str();
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error("file " + xdmf_path + ": cannot write " + tmp);
    }
  }
  std::error_code ec;
  fs::rename(tmp, xdmf_path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error("file " + xdmf_path + ": cannot rename the temporary " + tmp + ": " + ec.message());
  }
  return sum;
}

}  // namespace ect::io
