#include "ect/io/simulation_file.hpp"

#include <hdf5_hl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"
#include "hdf5.hpp"

namespace ect::io {
namespace {

using ect::detail::to_text;

constexpr const char* kHashAlgorithm = "fnv1a-64";
constexpr const char* kCellOrder = "c = (iz*ny + iy)*nx + ix (x fastest); frame dataset [frame][iz][iy][ix]";
constexpr const char* kAxes = "x, y horizontal, z vertical (gravity along -z); cell i spans [lo + i*h, lo + (i+1)*h)";
constexpr hsize_t kSeriesChunk = 1024;
constexpr hsize_t kParticleChunkRows = 32768;  // 32768 x 3 f64 = 768 kB: inside the 1 MB chunk cache
constexpr hsize_t kFrameChunkBytes = 256 * 1024;

// ---- strings as scalar datasets (scene text and summary can exceed the 64 kB of an attribute)

// A fixed-length string (a variable-length one lives in the global heap, which has no
// checksum); up to kCompactBytes it is stored in the object header (compact layout),
// which the 1.8+ file formats checksum.
void write_string_dataset(const h5::Node& parent, const std::string& name, const std::string& text) {
  constexpr std::size_t kCompactBytes = 48 * 1024;
  h5::Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), text.size() + 1);
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  h5::Id space(H5Screate(H5S_SCALAR));
  h5::Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (text.size() + 1 <= kCompactBytes) H5Pset_layout(dcpl.get(), H5D_COMPACT);
  h5::Id ds(H5Dcreate2(parent.id(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
  if (!ds.valid() || H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, text.c_str()) < 0)
    throw Error("file " + parent.file() + ": cannot write dataset " + parent.child_path(name));
}

std::string read_string_dataset(const h5::Node& parent, const std::string& name) {
  const h5::Node ds = parent.open_dataset(name);
  h5::Id type(H5Dget_type(ds.id()));
  h5::Id space(H5Dget_space(ds.id()));
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw DataError(ds.where() + ": dataset is not a string (expected one UTF-8 string)");
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    throw DataError(ds.where() + ": shape " + detail::shape_text(ds.shape()) + ", expected scalar (one string)");
  if (H5Tis_variable_str(type.get()) > 0) {
    char* p = nullptr;
    if (H5Dread(ds.id(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0)
      h5::throw_damaged(ds.file(), ds.path() + ": cannot read dataset");
    std::string s = p ? p : "";
    H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, &p);
    return s;
  }
  const std::size_t size = H5Tget_size(type.get());
  constexpr std::size_t kMaxBytes = std::size_t{256} << 20;
  if (size > kMaxBytes)
    throw DataError(ds.where() + ": string of " + std::to_string(size) + " bytes violates <= " +
                    std::to_string(kMaxBytes) + " bytes");
  std::string buf(size, '\0');
  if (size > 0 && H5Dread(ds.id(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    h5::throw_damaged(ds.file(), ds.path() + ": cannot read dataset");
  const auto nul = buf.find('\0');
  if (nul != std::string::npos) buf.resize(nul);
  return buf;
}

// ---- validation shared by writer and reader

void check_time_step(double t, std::optional<double> previous, const std::string& where, long index) {
  if (!std::isfinite(t))
    throw DataError(where + ": time[" + std::to_string(index) + "] = " + to_text(t) + " s violates finite");
  if (previous && !(t > *previous))
    throw DataError(where + ": time[" + std::to_string(index) + "] = " + to_text(t) +
                    " s violates strictly increasing (time[" + std::to_string(index - 1) + "] = " + to_text(*previous) +
                    " s)");
}

std::string cell_text(const SimulationGrid& g, long c) {
  const long nx = g.cells[0], ny = g.cells[1];
  return "cell " + std::to_string(c) + " (ix " + std::to_string(c % nx) + ", iy " + std::to_string((c / nx) % ny) +
         ", iz " + std::to_string(c / (nx * ny)) + ")";
}

void check_gas_fraction(const double* v, long n, const SimulationGrid& g, const std::string& where) {
  for (long c = 0; c < n; ++c) {
    if (!(v[c] >= 0.0 && v[c] <= 1.0))  // false for NaN too
      throw DataError(where + ": " + cell_text(g, c) + " = " + to_text(v[c]) +
                      (std::isfinite(v[c]) ? " violates 0 <= gas fraction <= 1" : " violates finite (no NaN/inf)"));
    if (!g.mask.empty() && g.mask[static_cast<std::size_t>(c)] == 0 && v[c] != 1.0)
      throw DataError(where + ": " + cell_text(g, c) + " = " + to_text(v[c]) +
                      " violates = 1 outside the domain (/grid/mask = 0)");
  }
}

void check_particles(const std::vector<double>& position, const std::vector<double>& velocity,
                     const std::vector<double>& diameter, const std::string& where, long first_row) {
  const long n = static_cast<long>(diameter.size());
  for (long i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double p = position[static_cast<std::size_t>(3 * i + k)], v = velocity[static_cast<std::size_t>(3 * i + k)];
      if (!std::isfinite(p))
        throw DataError(where + "/position: row " + std::to_string(first_row + i) + " component " + "xyz"[k] + " = " +
                        to_text(p) + " violates finite (no NaN/inf)");
      if (!std::isfinite(v))
        throw DataError(where + "/velocity: row " + std::to_string(first_row + i) + " component " + "xyz"[k] + " = " +
                        to_text(v) + " violates finite (no NaN/inf)");
    }
    const double d = diameter[static_cast<std::size_t>(i)];
    if (!(d > 0.0) || !std::isfinite(d))
      throw DataError(where + "/diameter: row " + std::to_string(first_row + i) + " = " + to_text(d) +
                      " m violates finite and > 0");
  }
}

void require_positive(double v, const std::string& where, const char* field) {
  if (!(v > 0.0) || !std::isfinite(v)) throw DataError(where + ": " + field + " = " + to_text(v) + " violates finite and > 0");
}

// Appends `rows` rows to a chunked dataset with an unlimited first dimension.
template <class T>
void append_rows(const h5::Node& ds, const T* data, hsize_t rows) {
  if (rows == 0) return;
  std::vector<hsize_t> dims = ds.shape();
  const hsize_t first = dims[0];
  dims[0] += rows;
  if (H5Dset_extent(ds.id(), dims.data()) < 0) throw Error(ds.where() + ": cannot extend the dataset");
  ds.write_rows(first, rows, data);
}

h5::Node make_scale(const h5::Node& parent, const std::string& name, const std::string& scale_name) {
  h5::Node ds = parent.write_dataset<double>(name, nullptr, {0}, {{kSeriesChunk}, detail::kDeflateLevel});
  ds.set_attr("units", std::string("s"));
  if (H5DSset_scale(ds.id(), scale_name.c_str()) < 0) throw Error(ds.where() + ": cannot make it a dimension scale");
  return ds;
}

}  // namespace

std::string scene_text_hash(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void SimulationHeader::validate(const std::string& where) const {
  for (int a = 0; a < 3; ++a) {
    const std::string axis(1, "xyz"[a]);
    if (grid.cells[a] < 1 || grid.cells[a] > (1L << 20))
      throw DataError(where + ": grid cells along " + axis + " = " + std::to_string(grid.cells[a]) +
                      " violates 1 <= n <= 1048576");
    if (!std::isfinite(grid.lo_m[a]) || !std::isfinite(grid.hi_m[a]) || !(grid.hi_m[a] > grid.lo_m[a]))
      throw DataError(where + ": grid along " + axis + " lo = " + to_text(grid.lo_m[a]) + " m, hi = " +
                      to_text(grid.hi_m[a]) + " m violates finite and hi > lo");
  }
  if (grid.cell_count() > (1L << 31))
    throw DataError(where + ": grid of " + std::to_string(grid.cell_count()) + " cells violates <= 2^31 cells");
  if (!grid.mask.empty() && static_cast<long>(grid.mask.size()) != grid.cell_count())
    throw DataError(where + ": grid mask has " + std::to_string(grid.mask.size()) + " values, expected 0 or nx*ny*nz = " +
                    std::to_string(grid.cell_count()));
  for (std::size_t c = 0; c < grid.mask.size(); ++c)
    if (grid.mask[c] > 1)
      throw DataError(where + ": grid mask " + cell_text(grid, static_cast<long>(c)) + " = " +
                      std::to_string(grid.mask[c]) + " violates 0 or 1");
  if (!scene_hash.empty() && scene_hash != scene_text_hash(scene_text))
    throw DataError(where + ": scene_hash = '" + scene_hash + "' violates = FNV-1a 64 of the scene text ('" +
                    scene_text_hash(scene_text) + "')");
  require_positive(pressure_pa, where, "pressure_pa");
  require_positive(temperature_k, where, "temperature_k");
  require_positive(gas_density_kg_m3, where, "gas_density_kg_m3");
  require_positive(gas_viscosity_pa_s, where, "gas_viscosity_pa_s");
  if (!(superficial_velocity_m_s >= 0.0) || !std::isfinite(superficial_velocity_m_s))
    throw DataError(where + ": superficial_velocity_m_s = " + to_text(superficial_velocity_m_s) +
                    " violates finite and >= 0");
  require_positive(particle_diameter_m, where, "particle_diameter_m");
  require_positive(particle_density_kg_m3, where, "particle_density_kg_m3");
  if (particle_count < 0)
    throw DataError(where + ": particle_count = " + std::to_string(particle_count) + " violates >= 0");
  require_positive(frame_interval_s, where, "frame_interval_s");
  require_positive(pressure_interval_s, where, "pressure_interval_s");
}

void SimulationWriteOptions::validate() const {
  require(deflate_level >= 0 && deflate_level <= 9, "SimulationWriteOptions", "deflate_level", deflate_level,
          "0 <= deflate_level <= 9 (0 = no compression)");
  for (std::size_t i = 0; i < cell_fields.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      require(cell_fields[i] != cell_fields[j], "SimulationWriteOptions", "cell_fields", to_string(cell_fields[i]),
              "each field at most once");
}

int cell_field_components(CellField f) { return f == CellField::kGranularTemperature ? 1 : 3; }
const char* cell_field_units(CellField f) { return f == CellField::kGranularTemperature ? "m^2/s^2" : "m/s"; }

std::string cell_fields_to_string(const std::vector<CellField>& fields) {
  if (fields.empty()) return "none";
  std::string t;
  for (const CellField f : fields) t += (t.empty() ? "" : ",") + to_string(f);
  return t;
}

std::vector<CellField> cell_fields_from_string(std::string_view text) {
  std::vector<CellField> out;
  if (text == "none") return out;
  if (text == "all") {
    for (const auto& [f, name] : kCellFieldNames) out.push_back(f);
    return out;
  }
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const CellField f = cell_field_from_string(text.substr(start, comma - start));
    require(std::find(out.begin(), out.end(), f) == out.end(), "cell fields", "list", std::string(text),
            "each field at most once");
    out.push_back(f);
    start = comma + 1;
  }
  return out;
}

namespace {

const char* cell_field_quantity(CellField f) {
  switch (f) {
    case CellField::kSolidsVelocity: return "cell-centred solids velocity (x, y, z)";
    case CellField::kGasVelocity: return "cell-centred gas velocity (x, y, z)";
    case CellField::kGranularTemperature: return "granular temperature theta";
  }
  return "";
}

// Values of `frames` frames of a cell field: finite, theta >= 0, 0 outside the domain.
void check_cell_field(CellField field, const double* v, long frames, long first_frame, const SimulationGrid& g,
                      const std::string& where) {
  const int nc = cell_field_components(field);
  const long cells = g.cell_count();
  for (long f = 0; f < frames; ++f)
    for (long c = 0; c < cells; ++c)
      for (int k = 0; k < nc; ++k) {
        const double x = v[(f * cells + c) * nc + k];
        auto at = [&] {
          std::string t = where + ": frame " + std::to_string(first_frame + f) + " " + cell_text(g, c);
          if (nc > 1) t += std::string(" component ") + "xyz"[k];
          return t;
        };
        if (!std::isfinite(x)) throw DataError(at() + " = " + to_text(x) + " violates finite (no NaN/inf)");
        if (field == CellField::kGranularTemperature && x < 0.0)
          throw DataError(at() + " = " + to_text(x) + " m^2/s^2 violates >= 0");
        if (!g.mask.empty() && g.mask[static_cast<std::size_t>(c)] == 0 && x != 0.0)
          throw DataError(at() + " = " + to_text(x) + " violates = 0 outside the domain (/grid/mask = 0)");
      }
}

}  // namespace

// ---- writer ------------------------------------------------------------------

struct SimulationWriter::Impl {
  std::string path, tmp;
  SimulationHeader header;
  SimulationWriteOptions options;
  std::optional<h5::Node> root, time, porosity, p_time, p_count, p_id, p_pos, p_vel, p_diam;
  std::optional<double> last_frame, last_pressure, last_height, last_snapshot;
  long frames = 0, snapshots = 0, particle_rows = 0;
  std::vector<double> pressure_t, p_bottom, p_top, height_t, height;
  struct FieldSink {
    CellField field;
    std::optional<h5::Node> ds;
    long frames = 0;
  };
  std::vector<FieldSink> cell_fields;
  bool done = false;

  std::string where(const std::string& object) const { return "file " + path + ": " + object; }

  // Frames t[0..n) with values of n frames in cell order, one after the other (size values).
  void append_frames(const double* t, long n, const double* values, std::size_t size);
  // n frames of a declared cell field (size values), at most up to the porosity frames.
  void append_field_frames(CellField field, long n, const double* values, std::size_t size);
  // DataError unless every declared cell field has as many frames as the porosity.
  void require_fields_complete(const std::string& before) const;

  void close_datasets() noexcept {
    for (auto* n : {&time, &porosity, &p_time, &p_count, &p_id, &p_pos, &p_vel, &p_diam}) n->reset();
    for (auto& f : cell_fields) f.ds.reset();
  }

  void discard() noexcept {
    close_datasets();
    root.reset();  // strong close: closes whatever is still open in the file
    std::error_code ec;
    if (!tmp.empty()) std::filesystem::remove(tmp, ec);
  }

  template <class T>
  h5::Node create(const h5::Node& parent, const std::string& name, std::vector<hsize_t> dims,
                  std::vector<hsize_t> chunk, const char* units, int level) {
    h5::Node ds = parent.write_dataset<T>(name, nullptr, dims, {std::move(chunk), level});
    ds.set_attr("units", std::string(units));
    return ds;
  }

  // Field or particle dataset in the stored precision.
  h5::Node create_real(const h5::Node& parent, const std::string& name, std::vector<hsize_t> dims,
                       std::vector<hsize_t> chunk, const char* units) {
    return options.precision == FieldPrecision::kFloat32
               ? create<float>(parent, name, std::move(dims), std::move(chunk), units, options.deflate_level)
               : create<double>(parent, name, std::move(dims), std::move(chunk), units, options.deflate_level);
  }

  void write_header() {
    const h5::Node& r = *root;
    const SimulationGrid& g = header.grid;
    h5::write_format_header(r, kSimulationFormat, kSimulationFormatVersion);
    r.set_attr("model", to_string(header.model));
    r.set_attr("scene_hash", header.scene_hash);
    r.set_attr("scene_hash_algorithm", std::string(kHashAlgorithm));
    r.set_attr("pressure_pa", header.pressure_pa);
    r.set_attr("temperature_k", header.temperature_k);
    r.set_attr("gas_density_kg_m3", header.gas_density_kg_m3);
    r.set_attr("gas_viscosity_pa_s", header.gas_viscosity_pa_s);
    r.set_attr("superficial_velocity_m_s", header.superficial_velocity_m_s);
    r.set_attr("particle_diameter_m", header.particle_diameter_m);
    r.set_attr("particle_density_kg_m3", header.particle_density_kg_m3);
    r.set_attr_int64("particle_count", header.particle_count);
    r.set_attr("frame_interval_s", header.frame_interval_s);
    r.set_attr("pressure_interval_s", header.pressure_interval_s);
    r.set_attr("provenance", header.provenance);
    write_string_dataset(r, "scene", header.scene_text);
    r.open_dataset("scene").set_attr("content_type", std::string("application/toml"));

    const h5::Node grid = r.create_group("grid", true);
    grid.set_attr_int64("cells", std::vector<long long>{g.cells[0], g.cells[1], g.cells[2]});
    grid.set_attr("lo_m", std::vector<double>(g.lo_m.begin(), g.lo_m.end()));
    grid.set_attr("hi_m", std::vector<double>(g.hi_m.begin(), g.hi_m.end()));
    grid.set_attr("cell_size_m", std::vector<double>{g.cell_size_m(0), g.cell_size_m(1), g.cell_size_m(2)});
    grid.set_attr("cell_order", std::string(kCellOrder));
    grid.set_attr("axes", std::string(kAxes));
    const hsize_t nx = static_cast<hsize_t>(g.cells[0]), ny = static_cast<hsize_t>(g.cells[1]),
                  nz = static_cast<hsize_t>(g.cells[2]);
    std::vector<std::uint8_t> mask = g.mask;
    if (mask.empty()) mask.assign(static_cast<std::size_t>(g.cell_count()), 1);
    const h5::Node mds = grid.write_dataset("mask", mask.data(), {nz, ny, nx}, {{nz, ny, nx}, detail::kDeflateLevel});
    mds.set_attr("units", std::string("1"));
    mds.set_attr("meaning", std::string("1 = cell inside the domain; 0 = outside (gas fraction 1)"));

    time.emplace(make_scale(r, "time", "time"));
    const h5::Node fields = r.create_group("fields", true);
    const std::size_t value_bytes = options.precision == FieldPrecision::kFloat32 ? 4 : 8;
    const hsize_t frame_bytes = static_cast<hsize_t>(g.cell_count()) * value_bytes;
    const hsize_t chunk_frames = std::max<hsize_t>(1, kFrameChunkBytes / std::max<hsize_t>(frame_bytes, 1));
    porosity.emplace(create_real(fields, "porosity", {0, nz, ny, nx}, {chunk_frames, nz, ny, nx}, "1"));
    porosity->set_attr("quantity", std::string("gas fraction eps_f (void fraction)"));
    detail::attach_time(*porosity, *time, {"time", "z", "y", "x"});
    for (const CellField f : options.cell_fields) {
      const int nc = cell_field_components(f);
      std::vector<hsize_t> dims{0, nz, ny, nx}, chunk{chunk_frames, nz, ny, nx};
      if (nc > 1) {
        dims.push_back(static_cast<hsize_t>(nc));
        chunk.push_back(static_cast<hsize_t>(nc));
        chunk[0] = std::max<hsize_t>(1, chunk_frames / static_cast<hsize_t>(nc));
      }
      FieldSink sink{f, {}, 0};
      sink.ds.emplace(create_real(fields, to_string(f), dims, chunk, cell_field_units(f)));
      sink.ds->set_attr("quantity", std::string(cell_field_quantity(f)));
      std::vector<std::string> labels{"time", "z", "y", "x"};
      if (nc > 1) labels.push_back("component (x, y, z)");
      detail::attach_time(*sink.ds, *time, labels);
      cell_fields.push_back(std::move(sink));
    }

    const h5::Node parts = r.create_group("particles", true);
    p_time.emplace(make_scale(parts, "time", "snapshot time"));
    p_count.emplace(create<std::int64_t>(parts, "count", {0}, {kSeriesChunk}, "1", detail::kDeflateLevel));
    p_count->set_attr("meaning", std::string("rows of each snapshot; snapshot k is rows [sum(count[:k]), sum(count[:k+1]))"));
    if (H5DSattach_scale(p_count->id(), p_time->id(), 0) < 0) throw Error(p_count->where() + ": cannot attach time");
    p_id.emplace(create<std::int64_t>(parts, "id", {0}, {kParticleChunkRows}, "1", options.deflate_level));
    p_pos.emplace(create_real(parts, "position", {0, 3}, {kParticleChunkRows, 3}, "m"));
    p_vel.emplace(create_real(parts, "velocity", {0, 3}, {kParticleChunkRows, 3}, "m/s"));
    p_diam.emplace(create_real(parts, "diameter", {0}, {kParticleChunkRows}, "m"));
  }

  void write_series(const std::string& group, const std::vector<double>& t,
                    const std::vector<std::pair<std::string, const std::vector<double>*>>& values, const char* units,
                    const std::string& scale) {
    const h5::Node g = root->create_group(group, true);
    const h5::Node ts = make_scale(g, "time", scale);
    append_rows(ts, t.data(), t.size());
    for (const auto& [name, v] : values) {
      const h5::Node ds = create<double>(g, name, {0}, {kSeriesChunk}, units, detail::kDeflateLevel);
      append_rows(ds, v->data(), v->size());
      detail::attach_time(ds, ts, {"time"});
    }
  }
};

SimulationWriter::SimulationWriter(std::string path, const SimulationHeader& header, SimulationWriteOptions options)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = std::move(path);
  options.validate();
  m.options = options;
  m.header = header;
  m.header.validate("file " + m.path);
  if (m.header.scene_hash.empty()) m.header.scene_hash = scene_text_hash(m.header.scene_text);
  static std::atomic<int> serial{0};  // two writers of one process never share a temporary
  m.tmp = m.path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(serial++);
  m.root.emplace(h5::create_file(m.tmp, m.path), m.path, "/");
  try {
    m.write_header();
  } catch (...) {
    m.discard();
    throw;
  }
}

SimulationWriter::~SimulationWriter() {
  if (impl_ && !impl_->done) impl_->discard();
}

long SimulationWriter::frame_count() const { return impl_->frames; }
long SimulationWriter::snapshot_count() const { return impl_->snapshots; }
const std::string& SimulationWriter::temporary_path() const { return impl_->tmp; }

void SimulationWriter::Impl::append_frames(const double* t, long n, const double* values, std::size_t size) {
  if (done) throw Error(where("/fields/porosity") + ": append after finish()");
  require_fields_complete("porosity frame " + std::to_string(frames));
  const long cells = header.grid.cell_count();
  if (static_cast<long>(size) != cells * n)
    throw DataError(where("/fields/porosity") + ": frame " + std::to_string(frames) + " has " + std::to_string(size) +
                    " values, expected nx*ny*nz = " + std::to_string(cells));
  // Everything is checked before anything is written: a rejected block leaves the file as it was.
  std::optional<double> previous = last_frame;
  for (long f = 0; f < n; ++f) {
    check_time_step(t[f], previous, where("/time"), frames + f);
    check_gas_fraction(values + f * cells, cells, header.grid,
                       where("/fields/porosity") + ": frame " + std::to_string(frames + f));
    previous = t[f];
  }
  append_rows(*porosity, values, static_cast<hsize_t>(n));
  append_rows(*time, t, static_cast<hsize_t>(n));
  last_frame = previous;
  frames += n;
}

void SimulationWriter::Impl::append_field_frames(CellField field, long n, const double* values, std::size_t size) {
  const std::string name = "/fields/" + to_string(field);
  if (done) throw Error(where(name) + ": append after finish()");
  auto it = std::find_if(cell_fields.begin(), cell_fields.end(), [&](const FieldSink& s) { return s.field == field; });
  if (it == cell_fields.end())
    throw DataError(where(name) + ": field not declared in SimulationWriteOptions::cell_fields");
  if (it->frames + n > frames)
    throw DataError(where(name) + ": frame " + std::to_string(it->frames + n - 1) + " given before porosity frame " +
                    std::to_string(it->frames + n - 1) + " (append the porosity frame first)");
  const long cells = header.grid.cell_count();
  const long expected = cells * cell_field_components(field);
  if (static_cast<long>(size) != expected * n)
    throw DataError(where(name) + ": frame " + std::to_string(it->frames) + " has " + std::to_string(size) +
                    " values, expected nx*ny*nz*components = " + std::to_string(expected));
  check_cell_field(field, values, n, it->frames, header.grid, where(name));
  append_rows(*it->ds, values, static_cast<hsize_t>(n));
  it->frames += n;
}

void SimulationWriter::Impl::require_fields_complete(const std::string& before) const {
  for (const FieldSink& s : cell_fields)
    if (s.frames != frames)
      throw DataError(where("/fields/" + to_string(s.field)) + ": " + std::to_string(s.frames) +
                      " frames before " + before + ", expected " + std::to_string(frames) +
                      " (one per porosity frame)");
}

void SimulationWriter::append_porosity_frame(double time_s, std::span<const double> gas_fraction) {
  impl_->append_frames(&time_s, 1, gas_fraction.data(), gas_fraction.size());
}

void SimulationWriter::append_cell_field(CellField field, std::span<const double> values) {
  impl_->append_field_frames(field, 1, values.data(), values.size());
}

void SimulationWriter::append_pressure(double time_s, double p_bottom_pa, double p_top_pa) {
  auto& m = *impl_;
  if (m.done) throw Error(m.where("/pressure") + ": append after finish()");
  const long i = static_cast<long>(m.pressure_t.size());
  check_time_step(time_s, m.last_pressure, m.where("/pressure/time"), i);
  for (const auto& [name, v] : {std::pair{"/pressure/bottom_pa", p_bottom_pa}, std::pair{"/pressure/top_pa", p_top_pa}})
    if (!std::isfinite(v))
      throw DataError(m.where(name) + ": sample " + std::to_string(i) + " = " + to_text(v) + " Pa violates finite");
  m.pressure_t.push_back(time_s);
  m.p_bottom.push_back(p_bottom_pa);
  m.p_top.push_back(p_top_pa);
  m.last_pressure = time_s;
}

void SimulationWriter::append_bed_height(double time_s, double height_m) {
  auto& m = *impl_;
  if (m.done) throw Error(m.where("/bed_height") + ": append after finish()");
  const long i = static_cast<long>(m.height_t.size());
  check_time_step(time_s, m.last_height, m.where("/bed_height/time"), i);
  if (!std::isfinite(height_m) || height_m < 0.0)
    throw DataError(m.where("/bed_height/height_m") + ": sample " + std::to_string(i) + " = " + to_text(height_m) +
                    " m violates finite and >= 0");
  m.height_t.push_back(time_s);
  m.height.push_back(height_m);
  m.last_height = time_s;
}

void SimulationWriter::append_particle_snapshot(double time_s, std::span<const double> x, std::span<const double> y,
                                                std::span<const double> z, std::span<const double> vx,
                                                std::span<const double> vy, std::span<const double> vz,
                                                std::span<const double> diameter, std::span<const std::int64_t> id) {
  auto& m = *impl_;
  if (m.done) throw Error(m.where("/particles") + ": append after finish()");
  const std::string where = m.where("/particles") + ": snapshot " + std::to_string(m.snapshots);
  const std::size_t n = x.size();
  const std::pair<const char*, std::size_t> sizes[] = {{"y", y.size()},   {"z", z.size()},   {"vx", vx.size()},
                                                       {"vy", vy.size()}, {"vz", vz.size()}, {"diameter", diameter.size()}};
  for (const auto& [name, size] : sizes)
    if (size != n)
      throw DataError(where + ": " + name + " has " + std::to_string(size) + " values, x has " + std::to_string(n) +
                      " (every array must have one value per particle)");
  if (!id.empty() && id.size() != n)
    throw DataError(where + ": id has " + std::to_string(id.size()) + " values, expected 0 (= index) or " +
                    std::to_string(n));
  check_time_step(time_s, m.last_snapshot, m.where("/particles/time"), m.snapshots);
  std::vector<double> pos(3 * n), vel(3 * n), diam(diameter.begin(), diameter.end());
  for (std::size_t i = 0; i < n; ++i) {
    pos[3 * i] = x[i];
    pos[3 * i + 1] = y[i];
    pos[3 * i + 2] = z[i];
    vel[3 * i] = vx[i];
    vel[3 * i + 1] = vy[i];
    vel[3 * i + 2] = vz[i];
  }
  check_particles(pos, vel, diam, m.where("/particles"), m.particle_rows);
  std::vector<std::int64_t> ids(id.begin(), id.end());
  if (ids.empty())
    for (std::size_t i = 0; i < n; ++i) ids.push_back(static_cast<std::int64_t>(i));
  append_rows(*m.p_id, ids.data(), n);
  append_rows(*m.p_pos, pos.data(), n);
  append_rows(*m.p_vel, vel.data(), n);
  append_rows(*m.p_diam, diam.data(), n);
  const std::int64_t count = static_cast<std::int64_t>(n);
  append_rows(*m.p_count, &count, 1);
  append_rows(*m.p_time, &time_s, 1);
  m.particle_rows += static_cast<long>(n);
  m.last_snapshot = time_s;
  ++m.snapshots;
}

void SimulationWriter::finish(const nlohmann::json& summary) {
  auto& m = *impl_;
  if (m.done) throw Error("file " + m.path + ": finish() called twice");
  if (!summary.is_object())
    throw DataError(m.where("/summary") + ": summary is a JSON " + std::string(summary.type_name()) +
                    ", expected an object");
  try {
    m.require_fields_complete("finish()");
    m.write_series("pressure", m.pressure_t, {{"bottom_pa", &m.p_bottom}, {"top_pa", &m.p_top}}, "Pa", "pressure time");
    m.write_series("bed_height", m.height_t, {{"height_m", &m.height}}, "m", "bed height time");
    write_string_dataset(*m.root, "summary", summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace));
    m.root->open_dataset("summary").set_attr("content_type", std::string("application/json"));
    m.close_datasets();
    h5::commit_streamed_file(m.root, m.tmp, m.path);
    m.done = true;
  } catch (...) {
    m.discard();
    m.done = true;
    throw;
  }
}

void write_simulation_file(const std::string& path, const SimulationFile& s, const SimulationWriteOptions& options) {
  const std::string where = "file " + path;
  const long cells = s.header.grid.cell_count();
  if (s.porosity.cols() != s.frame_time_s.size() || (s.porosity.cols() > 0 && s.porosity.rows() != cells))
    throw DataError(where + ": porosity is " + std::to_string(s.porosity.rows()) + "x" +
                    std::to_string(s.porosity.cols()) + ", expected cells x frames = " + std::to_string(cells) + "x" +
                    std::to_string(s.frame_time_s.size()));
  const auto same = [&](const Eigen::VectorXd& t, const Eigen::VectorXd& v, const char* what) {
    if (v.size() != t.size())
      throw DataError(where + ": " + what + " has " + std::to_string(v.size()) + " samples, its time " +
                      std::to_string(t.size()));
  };
  same(s.pressure_time_s, s.p_bottom_pa, "p_bottom_pa");
  same(s.pressure_time_s, s.p_top_pa, "p_top_pa");
  same(s.bed_height_time_s, s.bed_height_m, "bed_height_m");
  SimulationWriteOptions o = options;
  o.cell_fields.clear();
  for (const auto& [field, values] : s.cell_fields) {
    o.cell_fields.push_back(field);
    if (values.cols() != s.frame_time_s.size())
      throw DataError(where + ": cell field " + to_string(field) + " has " + std::to_string(values.cols()) +
                      " frames, expected " + std::to_string(s.frame_time_s.size()));
  }
  SimulationWriter w(path, s.header, o);
  if (s.frame_count() > 0)
    w.impl_->append_frames(s.frame_time_s.data(), s.frame_count(), s.porosity.data(),
                           static_cast<std::size_t>(s.porosity.size()));
  for (const auto& [field, values] : s.cell_fields)
    if (s.frame_count() > 0)
      w.impl_->append_field_frames(field, s.frame_count(), values.data(), static_cast<std::size_t>(values.size()));
  for (Eigen::Index i = 0; i < s.pressure_time_s.size(); ++i)
    w.append_pressure(s.pressure_time_s[i], s.p_bottom_pa[i], s.p_top_pa[i]);
  for (Eigen::Index i = 0; i < s.bed_height_time_s.size(); ++i) w.append_bed_height(s.bed_height_time_s[i], s.bed_height_m[i]);
  for (const auto& p : s.snapshots) w.append_particle_snapshot(p.time_s, p.x, p.y, p.z, p.vx, p.vy, p.vz, p.diameter, p.id);
  w.finish(s.summary.is_null() ? nlohmann::json::object() : s.summary);
}

// ---- reader ------------------------------------------------------------------

namespace {

// A strictly increasing, finite 1-D time dataset.
Eigen::VectorXd read_times(const h5::Node& parent, const std::string& rel) {
  const h5::Node ds = parent.open_dataset(rel);
  const auto dims = ds.shape();
  if (dims.size() != 1) throw DataError(ds.where() + ": shape " + detail::shape_text(dims) + ", expected (samples)");
  Eigen::VectorXd t(static_cast<Eigen::Index>(dims[0]));
  ds.read_all_into(t.data());
  for (Eigen::Index i = 0; i < t.size(); ++i)
    check_time_step(t[i], i > 0 ? std::optional<double>(t[i - 1]) : std::nullopt, ds.where(), static_cast<long>(i));
  return t;
}

Eigen::VectorXd read_values(const h5::Node& parent, const std::string& rel, Eigen::Index n, const std::string& meaning) {
  const h5::Node ds = detail::dataset_with_shape(parent, rel, {static_cast<hsize_t>(n)}, meaning);
  Eigen::VectorXd v(n);
  ds.read_all_into(v.data());
  detail::require_finite(v.data(), static_cast<long>(n), ds.where());
  return v;
}

struct ReadLayout {
  SimulationFile file;
  hsize_t rows = 0;  // particle rows of all snapshots
};

ReadLayout read_layout(const h5::Node& root) {
  h5::check_format_header(root, kSimulationFormat, kSimulationFormatVersion, "simulation");
  const std::string file = "file " + root.file();
  ReadLayout out;
  SimulationFile& s = out.file;
  SimulationHeader& h = s.header;
  {
    const std::string model = root.attr_string("model");
    const auto it = std::find_if(kSimulationModelNames.begin(), kSimulationModelNames.end(),
                                 [&](const auto& p) { return p.second == model; });
    if (it == kSimulationModelNames.end())
      throw DataError(file + ": / attribute model = '" + model + "' violates one of dpm|tfm");
    h.model = it->first;
  }
  const std::string algorithm = root.attr_string("scene_hash_algorithm");
  if (algorithm != kHashAlgorithm)
    throw DataError(file + ": / attribute scene_hash_algorithm = '" + algorithm + "' violates = '" + kHashAlgorithm + "'");
  h.scene_hash = root.attr_string("scene_hash");
  h.pressure_pa = root.attr_double("pressure_pa");
  h.temperature_k = root.attr_double("temperature_k");
  h.gas_density_kg_m3 = root.attr_double("gas_density_kg_m3");
  h.gas_viscosity_pa_s = root.attr_double("gas_viscosity_pa_s");
  h.superficial_velocity_m_s = root.attr_double("superficial_velocity_m_s");
  h.particle_diameter_m = root.attr_double("particle_diameter_m");
  h.particle_density_kg_m3 = root.attr_double("particle_density_kg_m3");
  h.particle_count = static_cast<long>(root.attr_int("particle_count"));
  h.frame_interval_s = root.attr_double("frame_interval_s");
  h.pressure_interval_s = root.attr_double("pressure_interval_s");
  h.provenance = root.attr_string("provenance");
  h.scene_text = read_string_dataset(root, "scene");
  const std::string computed = scene_text_hash(h.scene_text);
  if (h.scene_hash != computed)
    throw DataError(file + ": /scene: FNV-1a 64 hash of the stored scene text is '" + computed +
                    "', but / attribute scene_hash = '" + h.scene_hash + "' (scene text or hash altered)");

  const h5::Node grid = root.open_group("grid");
  const auto cells = grid.attr_ints("cells");
  const auto lo = grid.attr_doubles("lo_m"), hi = grid.attr_doubles("hi_m");
  for (const auto& [name, size] : {std::pair{"cells", cells.size()}, std::pair{"lo_m", lo.size()},
                                   std::pair{"hi_m", hi.size()}})
    if (size != 3)
      throw DataError(grid.where() + ": attribute '" + name + "' has " + std::to_string(size) +
                      " elements, expected 3 (x, y, z)");
  for (int a = 0; a < 3; ++a) {
    h.grid.cells[a] = static_cast<long>(cells[a]);
    h.grid.lo_m[a] = lo[a];
    h.grid.hi_m[a] = hi[a];
  }
  const std::string order = grid.attr_string("cell_order");
  if (order != kCellOrder)
    throw DataError(grid.where() + ": attribute cell_order = '" + order + "' violates = '" + kCellOrder + "'");
  h.validate(file + ": /");  // grid sizes first: the shapes below depend on them
  const hsize_t nx = static_cast<hsize_t>(h.grid.cells[0]), ny = static_cast<hsize_t>(h.grid.cells[1]),
                nz = static_cast<hsize_t>(h.grid.cells[2]);
  const h5::Node mds = detail::dataset_with_shape(grid, "mask", {nz, ny, nx}, "nz x ny x nx from /grid@cells");
  h.grid.mask = mds.read_all<std::uint8_t>();
  h.validate(file + ": /");

  s.frame_time_s = read_times(root, "time");
  const hsize_t frames = static_cast<hsize_t>(s.frame_time_s.size());
  const h5::Node por = detail::dataset_with_shape(root, "fields/porosity", {frames, nz, ny, nx},
                                                  "frames x nz x ny x nx, frames from /time, n from /grid@cells");
  if (por.type_class() != H5T_FLOAT)
    throw DataError(por.where() + ": dataset is not floating point (expected f32 or f64)");
  {
    h5::Id type(H5Dget_type(por.id()));
    s.precision = H5Tget_size(type.get()) > 4 ? FieldPrecision::kFloat64 : FieldPrecision::kFloat32;
  }

  for (const auto& [field, name] : kCellFieldNames) {
    const std::string rel = "fields/" + std::string(name);
    if (!root.has_dataset(rel)) continue;
    const int nc = cell_field_components(field);
    std::vector<hsize_t> dims{frames, nz, ny, nx};
    if (nc > 1) dims.push_back(static_cast<hsize_t>(nc));
    const h5::Node ds = detail::dataset_with_shape(
        root, rel, dims, nc > 1 ? "frames x nz x ny x nx x 3 as /fields/porosity" : "frames x nz x ny x nx as /fields/porosity");
    if (ds.type_class() != H5T_FLOAT)
      throw DataError(ds.where() + ": dataset is not floating point (expected f32 or f64)");
    s.cell_fields[field].resize(static_cast<Eigen::Index>(h.grid.cell_count() * nc), 0);
  }

  const h5::Node pg = root.open_group("pressure");
  s.pressure_time_s = read_times(pg, "time");
  const std::string pm = "samples of /pressure/time";
  s.p_bottom_pa = read_values(pg, "bottom_pa", s.pressure_time_s.size(), pm);
  s.p_top_pa = read_values(pg, "top_pa", s.pressure_time_s.size(), pm);
  const h5::Node bg = root.open_group("bed_height");
  s.bed_height_time_s = read_times(bg, "time");
  s.bed_height_m = read_values(bg, "height_m", s.bed_height_time_s.size(), "samples of /bed_height/time");
  for (Eigen::Index i = 0; i < s.bed_height_m.size(); ++i)
    if (s.bed_height_m[i] < 0.0)
      throw DataError(file + ": /bed_height/height_m: sample " + std::to_string(i) + " = " + to_text(s.bed_height_m[i]) +
                      " m violates >= 0");

  const h5::Node parts = root.open_group("particles");
  s.snapshot_time_s = read_times(parts, "time");
  const hsize_t snaps = static_cast<hsize_t>(s.snapshot_time_s.size());
  const h5::Node cds = detail::dataset_with_shape(parts, "count", {snaps}, "snapshots of /particles/time");
  const auto counts = cds.read_all<std::int64_t>();
  for (std::size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] < 0)
      throw DataError(cds.where() + ": snapshot " + std::to_string(k) + " = " + std::to_string(counts[k]) +
                      " violates >= 0");
    s.snapshot_sizes.push_back(static_cast<long>(counts[k]));
    out.rows += static_cast<hsize_t>(counts[k]);
  }
  const std::string rm = "rows = sum of /particles/count";
  detail::dataset_with_shape(parts, "id", {out.rows}, rm);
  detail::dataset_with_shape(parts, "position", {out.rows, 3}, rm + " x 3");
  detail::dataset_with_shape(parts, "velocity", {out.rows, 3}, rm + " x 3");
  detail::dataset_with_shape(parts, "diameter", {out.rows}, rm);

  const std::string text = read_string_dataset(root, "summary");
  try {
    s.summary = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw DataError(file + ": /summary: not valid JSON: " + e.what());
  }
  if (!s.summary.is_object())
    throw DataError(file + ": /summary: JSON " + std::string(s.summary.type_name()) + ", expected an object");
  s.porosity.resize(static_cast<Eigen::Index>(h.grid.cell_count()), 0);
  return out;
}

Eigen::MatrixXd read_frames(const h5::Node& root, const SimulationGrid& g, hsize_t begin, hsize_t count) {
  const h5::Node ds = root.open_dataset("fields/porosity");
  const long cells = g.cell_count();
  Eigen::MatrixXd v(cells, static_cast<Eigen::Index>(count));
  ds.read_rows(begin, count, v.data());
  for (Eigen::Index f = 0; f < v.cols(); ++f)
    check_gas_fraction(v.col(f).data(), cells, g, ds.where() + ": frame " + std::to_string(begin + f));
  return v;
}

Eigen::MatrixXd read_field_frames(const h5::Node& root, const SimulationGrid& g, CellField field, hsize_t begin,
                                  hsize_t count) {
  const h5::Node ds = root.open_dataset("fields/" + to_string(field));
  Eigen::MatrixXd v(g.cell_count() * cell_field_components(field), static_cast<Eigen::Index>(count));
  ds.read_rows(begin, count, v.data());
  check_cell_field(field, v.data(), static_cast<long>(count), static_cast<long>(begin), g, ds.where());
  return v;
}

ParticleSnapshot read_snapshot(const h5::Node& root, const ReadLayout& l, long index) {
  const SimulationFile& s = l.file;
  hsize_t first = 0;
  for (long k = 0; k < index; ++k) first += static_cast<hsize_t>(s.snapshot_sizes[static_cast<std::size_t>(k)]);
  const hsize_t n = static_cast<hsize_t>(s.snapshot_sizes[static_cast<std::size_t>(index)]);
  const h5::Node parts = root.open_group("particles");
  ParticleSnapshot p;
  p.time_s = s.snapshot_time_s[index];
  p.id.resize(n);
  std::vector<double> pos(3 * n), vel(3 * n), diam(n);
  parts.open_dataset("id").read_rows(first, n, p.id.data());
  parts.open_dataset("position").read_rows(first, n, pos.data());
  parts.open_dataset("velocity").read_rows(first, n, vel.data());
  parts.open_dataset("diameter").read_rows(first, n, diam.data());
  check_particles(pos, vel, diam, parts.where(), static_cast<long>(first));
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz}) v->resize(n);
  for (hsize_t i = 0; i < n; ++i) {
    p.x[i] = pos[3 * i];
    p.y[i] = pos[3 * i + 1];
    p.z[i] = pos[3 * i + 2];
    p.vx[i] = vel[3 * i];
    p.vy[i] = vel[3 * i + 1];
    p.vz[i] = vel[3 * i + 2];
  }
  p.diameter = std::move(diam);
  return p;
}

}  // namespace

SimulationFile read_simulation_header(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  return read_layout(root).file;
}

SimulationFile read_simulation_file(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  ReadLayout l = read_layout(root);
  SimulationFile& s = l.file;
  s.porosity = read_frames(root, s.header.grid, 0, static_cast<hsize_t>(s.frame_count()));
  for (auto& [field, values] : s.cell_fields)
    values = read_field_frames(root, s.header.grid, field, 0, static_cast<hsize_t>(s.frame_count()));
  for (long k = 0; k < static_cast<long>(s.snapshot_sizes.size()); ++k) s.snapshots.push_back(read_snapshot(root, l, k));
  return std::move(l.file);
}

namespace {

void require_frame_range(const std::string& path, long begin, long end, long frames) {
  std::string range = "[";
  range += std::to_string(begin);
  range += ", ";
  range += std::to_string(end);
  range += ")";
  require(0 <= begin && begin < end && end <= frames, "file " + path, "frame range", range,
          "0 <= begin < end <= frames = " + std::to_string(frames));
}

}  // namespace

Eigen::MatrixXd read_porosity_frames(const std::string& path, long begin, long end) {
  const h5::Node root = h5::open_file(path);
  const ReadLayout l = read_layout(root);
  require_frame_range(path, begin, end, l.file.frame_count());
  return read_frames(root, l.file.header.grid, static_cast<hsize_t>(begin), static_cast<hsize_t>(end - begin));
}

Eigen::MatrixXd read_cell_field_frames(const std::string& path, CellField field, long begin, long end) {
  const h5::Node root = h5::open_file(path);
  const ReadLayout l = read_layout(root);
  if (!l.file.cell_fields.count(field))
    throw DataError("file " + path + ": /fields/" + to_string(field) + " is not stored (this run wrote " +
                    [&] {
                      std::string t = "porosity";
                      for (const auto& kv : l.file.cell_fields) t += ", " + to_string(kv.first);
                      return t;
                    }() + ")");
  require_frame_range(path, begin, end, l.file.frame_count());
  return read_field_frames(root, l.file.header.grid, field, static_cast<hsize_t>(begin),
                           static_cast<hsize_t>(end - begin));
}

ParticleSnapshot read_particle_snapshot(const std::string& path, long index) {
  const h5::Node root = h5::open_file(path);
  const ReadLayout l = read_layout(root);
  const long n = static_cast<long>(l.file.snapshot_sizes.size());
  require(0 <= index && index < n, "file " + path, "snapshot index", index,
          "0 <= index < snapshots = " + std::to_string(n));
  return read_snapshot(root, l, index);
}

}  // namespace ect::io
