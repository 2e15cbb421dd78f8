#include "ect/io/sensitivity_file.hpp"

#include <cmath>
#include <cstdint>

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/formats.hpp"
#include "ect/version.hpp"

namespace ect::io {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::string dims_text(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + "x" + std::to_string(c); }

void require_shape(const std::string& path, const std::string& field, Eigen::Index rows, Eigen::Index cols,
                   Eigen::Index want_rows, Eigen::Index want_cols, const std::string& meaning) {
  if (rows != want_rows || cols != want_cols)
    throw Error("file " + path + ": cannot write sensitivity: " + field + " is " + dims_text(rows, cols) +
                ", expected " + dims_text(want_rows, want_cols) + " (" + meaning + ")");
}

// Writes a column-major matrix as a row-major dataset of shape `dims`.
void write_matrix(const h5::Node& g, const std::string& name, const Eigen::MatrixXd& m,
                  const std::vector<hsize_t>& dims, const std::string& units) {
  const RowMatrix rm = m;
  g.write_dataset(name, rm.data(), dims).set_attr("units", units);
}

Eigen::MatrixXd read_matrix(const h5::Node& g, const std::string& name, Eigen::Index rows, Eigen::Index cols,
                            const std::vector<hsize_t>& dims, const std::string& meaning) {
  const h5::Node ds = detail::dataset_with_shape(g, name, dims, meaning);
  RowMatrix rm(rows, cols);
  ds.read_all_into(rm.data());
  detail::require_finite(rm.data(), static_cast<long>(rm.size()), ds.where());
  return rm;
}

Eigen::VectorXd read_vector(const h5::Node& g, const std::string& name, Eigen::Index n, const std::string& meaning) {
  const h5::Node ds = detail::dataset_with_shape(g, name, {static_cast<hsize_t>(n)}, meaning);
  Eigen::VectorXd v(n);
  ds.read_all_into(v.data());
  detail::require_finite(v.data(), static_cast<long>(v.size()), ds.where());
  return v;
}

}  // namespace

void write_sensitivity(const std::string& path, const data::SensitivityMatrix& s) {
  s.sensor.validate();
  const int e = s.sensor.electrode_count;
  const int m = s.sensor.pair_count();
  const int n = s.sensor.grid_size;
  const int np = n * n;
  require_shape(path, "c_empty", s.c_empty.rows(), s.c_empty.cols(), e, e, "electrodes x electrodes");
  require_shape(path, "c_full", s.c_full.rows(), s.c_full.cols(), e, e, "electrodes x electrodes");
  require_shape(path, "pair_empty", s.pair_empty.size(), 1, m, 1, "pairs");
  require_shape(path, "pair_full", s.pair_full.size(), 1, m, 1, "pairs");
  require_shape(path, "gas_derivative", s.gas_derivative.size(), 1, m, 1, "pairs");
  require_shape(path, "raw", s.raw.rows(), s.raw.cols(), m, np, "pairs x n*n pixels");
  require_shape(path, "normalised", s.normalised.rows(), s.normalised.cols(), m, np, "pairs x n*n pixels");
  const geometry::PixelGrid grid(s.sensor);

  h5::write_file_atomic(path, [&](const h5::Node& root) {
    h5::write_format_header(root, kSensitivityFormat, kSensitivityFormatVersion);
    // The toolkit that computed the matrix may differ from the one writing it.
    root.set_attr("toolkit_version", s.toolkit_version.empty() ? std::string(ect::kVersion) : s.toolkit_version);
    detail::write_sensor_attrs(root.create_group("sensor"), s.sensor);
    detail::write_pairs(root, e);

    std::vector<std::uint8_t> mask(static_cast<std::size_t>(np));
    for (int p = 0; p < np; ++p) mask[p] = grid.in_mask(p) ? 1 : 0;
    h5::Node mds = root.write_dataset("mask", mask.data(), {hsize_t(n), hsize_t(n)});
    mds.set_attr("units", std::string("1"));
    mds.set_attr("pixel_order", std::string("p = row*n + col, row 0 at y = +R, col 0 at x = -R"));

    const h5::Node cap = root.create_group("capacitance");
    write_matrix(cap, "empty_matrix", s.c_empty, {hsize_t(e), hsize_t(e)}, "F");
    write_matrix(cap, "full_matrix", s.c_full, {hsize_t(e), hsize_t(e)}, "F");
    cap.write_dataset("pair_empty", s.pair_empty.data(), {hsize_t(m)}).set_attr("units", std::string("F"));
    cap.write_dataset("pair_full", s.pair_full.data(), {hsize_t(m)}).set_attr("units", std::string("F"));
    cap.write_dataset("gas_derivative", s.gas_derivative.data(), {hsize_t(m)}).set_attr("units", std::string("F"));

    const h5::Node sens = root.create_group("sensitivity");
    write_matrix(sens, "raw", s.raw, {hsize_t(m), hsize_t(n), hsize_t(n)}, "F");
    write_matrix(sens, "normalised", s.normalised, {hsize_t(m), hsize_t(n), hsize_t(n)}, "1");
    sens.set_attr("rim_attribution", s.rim_attribution);

    const h5::Node solver = root.create_group("solver");
    solver.set_attr("spacing_m", s.resolution.spacing_m);
    solver.set_attr_int32("refinement", s.resolution.refinement);
    solver.set_attr_int64("nodes", s.resolution.nodes);
    solver.set_attr_int64("radial_nodes", s.resolution.radial_nodes);
    solver.set_attr_int64("angular_nodes", s.resolution.angular_nodes);
    const auto& r = s.resolution;
    solver.set_attr("mode", std::string(r.extrapolated ? "extrapolated" : "single"));
    if (r.extrapolated) {
      solver.set_attr("base_spacing_m", r.base_spacing_m);
      solver.set_attr("estimated_error", r.estimated_error());
      solver.write_dataset("pair_error_empty", r.pair_error_empty.data(), {hsize_t(m)}).set_attr("units", std::string("1"));
      solver.write_dataset("pair_error_full", r.pair_error_full.data(), {hsize_t(m)}).set_attr("units", std::string("1"));
    }
  });
}

data::SensitivityMatrix read_sensitivity(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  h5::check_format_header(root, kSensitivityFormat, kSensitivityFormatVersion, "sensitivity file");
  data::SensitivityMatrix s;
  s.toolkit_version = root.attr_string("toolkit_version");
  s.sensor = detail::read_sensor_attrs(root.open_group("sensor"));
  const int e = s.sensor.electrode_count;
  const int m = s.sensor.pair_count();
  const int n = s.sensor.grid_size;
  const int np = n * n;
  detail::check_pairs(root, e);

  const geometry::PixelGrid grid(s.sensor);
  {
    const h5::Node mds = detail::dataset_with_shape(root, "mask", {hsize_t(n), hsize_t(n)}, "n x n, n = grid_size");
    const auto mask = mds.read_all<std::uint8_t>();
    for (int p = 0; p < np; ++p)
      if ((mask[p] != 0) != grid.in_mask(p))
        throw DataError(mds.where() + ": pixel " + std::to_string(p) + " (row " + std::to_string(p / n) + ", col " +
                        std::to_string(p % n) + ") differs from the mask of the stored sensor (pixel_rule " +
                        geometry::to_string(s.sensor.pixel_rule) + ")");
  }

  const h5::Node cap = root.open_group("capacitance");
  s.c_empty = read_matrix(cap, "empty_matrix", e, e, {hsize_t(e), hsize_t(e)}, "electrodes x electrodes");
  s.c_full = read_matrix(cap, "full_matrix", e, e, {hsize_t(e), hsize_t(e)}, "electrodes x electrodes");
  s.pair_empty = read_vector(cap, "pair_empty", m, "pairs");
  s.pair_full = read_vector(cap, "pair_full", m, "pairs");
  s.gas_derivative = read_vector(cap, "gas_derivative", m, "pairs");

  const h5::Node sens = root.open_group("sensitivity");
  s.raw = read_matrix(sens, "raw", m, np, {hsize_t(m), hsize_t(n), hsize_t(n)}, "pairs x n x n");
  s.normalised = read_matrix(sens, "normalised", m, np, {hsize_t(m), hsize_t(n), hsize_t(n)}, "pairs x n x n");
  s.rim_attribution = sens.has_attr("rim_attribution") ? sens.attr_string("rim_attribution") : std::string("drop");
  for (int p = 0; p < np; ++p) {
    if (grid.in_mask(p)) continue;
    for (int i = 0; i < m; ++i)
      if (s.normalised(i, p) != 0.0)
        throw DataError("file " + path + ": /sensitivity/normalised: pair index " + std::to_string(i) + ", pixel " +
                        std::to_string(p) + " outside the mask = " + ect::detail::to_text(s.normalised(i, p)) +
                        " violates zero outside the mask");
  }

  const h5::Node solver = root.open_group("solver");
  s.resolution.spacing_m = solver.attr_double("spacing_m");
  s.resolution.refinement = static_cast<int>(solver.attr_int("refinement"));
  s.resolution.nodes = static_cast<long>(solver.attr_int("nodes"));
  s.resolution.radial_nodes = static_cast<long>(solver.attr_int("radial_nodes"));
  s.resolution.angular_nodes = static_cast<long>(solver.attr_int("angular_nodes"));
  // Files written before the extrapolated mode have no "mode": single builds.
  const std::string mode = solver.has_attr("mode") ? solver.attr_string("mode") : std::string("single");
  if (mode != "single" && mode != "extrapolated")
    throw DataError("file " + path + ": /solver: mode = '" + mode + "' violates one of single, extrapolated");
  if (mode == "extrapolated") {
    s.resolution.extrapolated = true;
    s.resolution.base_spacing_m = solver.attr_double("base_spacing_m");
    s.resolution.pair_error_empty = read_vector(solver, "pair_error_empty", m, "pairs");
    s.resolution.pair_error_full = read_vector(solver, "pair_error_full", m, "pairs");
    for (const auto* v : {&s.resolution.pair_error_empty, &s.resolution.pair_error_full})
      for (Eigen::Index i = 0; i < v->size(); ++i)
        if (!((*v)[i] >= 0.0))
          throw DataError("file " + path + ": /solver/" + (v == &s.resolution.pair_error_empty ? "pair_error_empty"
                                                                                             : "pair_error_full") +
                          ": pair index " + std::to_string(i) + " = " + ect::detail::to_text((*v)[i]) +
                          " violates >= 0 (a relative error estimate)");
  }
  return s;
}

}  // namespace ect::io
