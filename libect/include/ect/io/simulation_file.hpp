#pragma once
// Simulation files: what a DPM or TFM run of a fluidised bed writes (porosity field
// frames, pressure and bed-height series, particle snapshots, the scene and a run
// summary), layout in data-schema/simulation.md. Summary:
//   /                  format="libect-simulation", format_version=1, toolkit_version, created,
//                      model ("dpm"|"tfm"), scene_hash (FNV-1a 64 of /scene, 16 hex digits),
//                      scene_hash_algorithm="fnv1a-64", operating conditions (pressure_pa,
//                      temperature_k, gas_density_kg_m3, gas_viscosity_pa_s,
//                      superficial_velocity_m_s), particles (particle_diameter_m,
//                      particle_density_kg_m3, particle_count int64), frame_interval_s,
//                      pressure_interval_s, provenance
//   /scene             string: the scene TOML text the run was made from
//   /grid              attributes cells (int64 [nx, ny, nz]), lo_m, hi_m, cell_size_m (f64[3]),
//                      cell_order, axes; /grid/mask uint8 nz x ny x nx (1 = cell in the domain)
//   /time              frames f64 [s], dimension scale of the field frames
//   /fields/porosity   frames x nz x ny x nx, f32 (default) or f64 [1]: gas fraction eps_f
//   /fields/<cell field> optional, sampled with the porosity frames (CellField below):
//                      solids_velocity, gas_velocity  frames x nz x ny x nx x 3 [m/s] (x, y, z),
//                      granular_temperature           frames x nz x ny x nx [m^2/s^2]
//   /pressure          time, bottom_pa, top_pa: samples f64 [s], [Pa] (absolute)
//   /bed_height        time, height_m: samples f64 [s], [m]
//   /particles         time (snapshots f64 [s]), count (snapshots int64), and the rows of all
//                      snapshots one after the other: id (int64), position (rows x 3 [m]),
//                      velocity (rows x 3 [m/s]), diameter (rows [m]); f32 or f64 as the field
//   /summary           string: JSON object with the run's speed and accuracy figures
//
// Conventions: SI units; z is the vertical axis (gravity along -z); the grid is uniform,
// cell (ix, iy, iz) spans [lo + i*h, lo + (i+1)*h) per axis with h = (hi - lo) / n, and the
// flat cell index is c = (iz*ny + iy)*nx + ix (x fastest), which is also the element order of
// a frame in the row-major nz x ny x nx dataset. Cells outside the domain (mask 0, e.g. outside
// a cylinder) hold gas fraction 1.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::io {

// FNV-1a 64-bit hash of `text` (offset basis 0xcbf29ce484222325, prime 0x100000001b3, over
// the UTF-8 bytes) as 16 lowercase hex digits. The scene hash of a simulation file: the
// writer stores it, `ect check` and the reader recompute it from the stored scene text.
// Identifies a scene (same text = same hash); not a cryptographic hash.
std::string scene_text_hash(std::string_view text);

enum class SimulationModel { kDpm, kTfm };
inline constexpr std::array<std::pair<SimulationModel, std::string_view>, 2> kSimulationModelNames{{
    {SimulationModel::kDpm, "dpm"},
    {SimulationModel::kTfm, "tfm"},
}};
inline std::string to_string(SimulationModel m) { return enum_to_string(kSimulationModelNames, m); }
inline SimulationModel simulation_model_from_string(std::string_view s) {
  return enum_from_string(kSimulationModelNames, s, "model");
}

// Uniform Cartesian grid of the porosity field.
struct SimulationGrid {
  std::array<long, 3> cells{0, 0, 0};        // nx, ny, nz, each >= 1
  std::array<double, 3> lo_m{0.0, 0.0, 0.0};  // lower corner [m]
  std::array<double, 3> hi_m{0.0, 0.0, 0.0};  // upper corner [m], hi > lo per axis
  // 1 = cell inside the domain, 0 = outside (value 1 in every frame); nx*ny*nz entries in
  // cell order, or empty = every cell inside.
  std::vector<std::uint8_t> mask;

  long cell_count() const { return cells[0] * cells[1] * cells[2]; }
  // c = (iz*ny + iy)*nx + ix.
  long cell_index(long ix, long iy, long iz) const { return (iz * cells[1] + iy) * cells[0] + ix; }
  double cell_size_m(int axis) const { return (hi_m[axis] - lo_m[axis]) / static_cast<double>(cells[axis]); }
};

struct SimulationHeader {
  SimulationModel model = SimulationModel::kDpm;
  std::string scene_text;  // the scene TOML
  // scene_text_hash(scene_text); the writer fills it when empty and refuses a different one.
  std::string scene_hash;
  SimulationGrid grid;
  double pressure_pa = 0.0;               // absolute operating pressure, > 0
  double temperature_k = 0.0;             // > 0
  double gas_density_kg_m3 = 0.0;         // > 0
  double gas_viscosity_pa_s = 0.0;        // dynamic viscosity, > 0
  double superficial_velocity_m_s = 0.0;  // >= 0
  double particle_diameter_m = 0.0;       // mean (or only) diameter, > 0
  double particle_density_kg_m3 = 0.0;    // > 0
  long particle_count = 0;                // >= 0 (0 for a TFM)
  double frame_interval_s = 0.0;          // nominal interval of the field frames (0.01 = 100 Hz), > 0
  double pressure_interval_s = 0.0;       // nominal interval of the pressure samples (0.004), > 0
  std::string provenance;                 // free text: program, version, command

  // Throws DataError "<where>: <field> = <value> violates <constraint>".
  void validate(const std::string& where) const;
};

// Cell fields a run may store beside the gas fraction, sampled at the porosity frames' times:
// cell-centred phase velocities (a TFM averages its two faces per axis) and the granular
// temperature theta. Components are the fastest index (x, y, z). Cells outside the domain hold 0.
enum class CellField { kSolidsVelocity, kGasVelocity, kGranularTemperature };
inline constexpr std::array<std::pair<CellField, std::string_view>, 3> kCellFieldNames{{
    {CellField::kSolidsVelocity, "solids_velocity"},
    {CellField::kGasVelocity, "gas_velocity"},
    {CellField::kGranularTemperature, "granular_temperature"},
}};
inline std::string to_string(CellField f) { return enum_to_string(kCellFieldNames, f); }
inline CellField cell_field_from_string(std::string_view s) { return enum_from_string(kCellFieldNames, s, "cell field"); }
// Values per cell (3 for the velocities, 1 for theta) and the unit.
int cell_field_components(CellField f);
const char* cell_field_units(CellField f);
// A list of cell fields as text: names joined by ',' ("none" for an empty list), and back (also
// "all"; throws OptionError naming an unknown or repeated name).
std::string cell_fields_to_string(const std::vector<CellField>& fields);
std::vector<CellField> cell_fields_from_string(std::string_view text);

// Storage precision of the porosity field and the particle snapshots (times, pressures and
// bed heights are always f64). float32 halves the file (its 6e-8 relative step is far below
// any statistic made of these fields); float64 keeps the values bit for bit.
enum class FieldPrecision { kFloat32, kFloat64 };
inline constexpr std::array<std::pair<FieldPrecision, std::string_view>, 2> kFieldPrecisionNames{{
    {FieldPrecision::kFloat32, "float32"},
    {FieldPrecision::kFloat64, "float64"},
}};
inline std::string to_string(FieldPrecision p) { return enum_to_string(kFieldPrecisionNames, p); }
inline FieldPrecision field_precision_from_string(std::string_view s) {
  return enum_from_string(kFieldPrecisionNames, s, "precision");
}

struct SimulationWriteOptions {
  FieldPrecision precision = FieldPrecision::kFloat32;
  // HDF5 shuffle + deflate level of the field and particle datasets: 0 = none, 1..9 (1: the
  // ratio of higher levels on noisy floats at a fraction of the time, as the other files).
  int deflate_level = 1;
  // Cell fields written with every porosity frame (append_cell_field), each at most once.
  std::vector<CellField> cell_fields;
  void validate() const;  // throws OptionError naming the field
};

struct SimulationFile;

// Writes a simulation file while the run goes on. The constructor validates the header and
// creates "<path>.tmp-<pid>-<n>" with the header, scene and grid; porosity frames and particle
// snapshots go to disk as they are appended (memory: one chunk), the pressure and bed-height
// series are kept in memory (a few values per sample) and written by finish(), which also
// writes the summary, closes the file and renames it to `path`. A writer destroyed without a
// successful finish() (an exception, an interrupted run) removes its temporary and leaves
// `path` untouched. Every append validates its input and throws DataError naming the file,
// the dataset, the value and the constraint (the file is then still usable). HDF5 is not
// thread-safe here: call a writer from one thread at a time (e.g. outside OpenMP regions).
class SimulationWriter {
 public:
  SimulationWriter(std::string path, const SimulationHeader& header, SimulationWriteOptions options = {});
  ~SimulationWriter();
  SimulationWriter(const SimulationWriter&) = delete;
  SimulationWriter& operator=(const SimulationWriter&) = delete;

  // One porosity frame at time_s (finite, > the previous frame's time): the gas fraction of
  // every cell in cell order (grid.cell_count() values, each finite and in [0, 1]).
  void append_porosity_frame(double time_s, std::span<const double> gas_fraction);
  // Values of a cell field declared in the options for the newest porosity frame, in cell order
  // with the components fastest (cells x cell_field_components values), finite, theta >= 0 and
  // 0 outside the domain. Every declared field must be given once per frame before the next frame
  // (and before finish()); DataError otherwise.
  void append_cell_field(CellField field, std::span<const double> values);
  // Absolute gas pressure at the bottom (z = lo) and top (z = hi) of the domain [Pa], finite;
  // time_s finite and > the previous sample's time.
  void append_pressure(double time_s, double p_bottom_pa, double p_top_pa);
  // Bed height [m] (finite, >= 0); time_s finite and > the previous sample's time.
  void append_bed_height(double time_s, double height_m);
  // One snapshot of n particles (every array of size n, n >= 0): centre [m], velocity [m/s],
  // diameter [m] (> 0), all finite; time_s finite and > the previous snapshot's time.
  // `id` (n values) identifies particles across snapshots when the run reorders them; empty =
  // 0..n-1 (the index in this snapshot).
  void append_particle_snapshot(double time_s, std::span<const double> x, std::span<const double> y,
                                std::span<const double> z, std::span<const double> vx, std::span<const double> vy,
                                std::span<const double> vz, std::span<const double> diameter,
                                std::span<const std::int64_t> id = {});
  // Writes the series and `summary` (a JSON object: speed figures such as particle_steps_per_s,
  // wall_time_s, threads; accuracy figures such as mass_conservation_error, max_overlap,
  // simplifications with their measured effect), closes and renames into place. Once only.
  void finish(const nlohmann::json& summary);

  long frame_count() const;
  long snapshot_count() const;
  const std::string& temporary_path() const;

  struct Impl;

 private:
  // Writes whole blocks of frames through the same checks.
  friend void write_simulation_file(const std::string&, const SimulationFile&, const SimulationWriteOptions&);
  std::unique_ptr<Impl> impl_;
};

struct ParticleSnapshot {
  double time_s = 0.0;
  std::vector<std::int64_t> id;
  std::vector<double> x, y, z, vx, vy, vz, diameter;
  long size() const { return static_cast<long>(x.size()); }
};

struct SimulationFile {
  SimulationHeader header;
  FieldPrecision precision = FieldPrecision::kFloat32;  // as stored
  Eigen::VectorXd frame_time_s;                 // frames
  // Gas fraction, cells x frames column-major (column f = frame f in cell order): the same
  // element order as the row-major frames x nz x ny x nx dataset. Empty (0 x frames) when
  // read by read_simulation_header.
  Eigen::MatrixXd porosity;
  // The stored cell fields, (cells x components) x frames column-major (components fastest: the
  // element order of the frames x nz x ny x nx (x 3) dataset); 0 x frames when read by
  // read_simulation_header. Written by write_simulation_file whatever the options say.
  std::map<CellField, Eigen::MatrixXd> cell_fields;
  Eigen::VectorXd pressure_time_s, p_bottom_pa, p_top_pa;
  Eigen::VectorXd bed_height_time_s, bed_height_m;
  Eigen::VectorXd snapshot_time_s;              // snapshots
  std::vector<long> snapshot_sizes;             // particles per snapshot
  // All snapshots (read_simulation_file), or empty (read_simulation_header; read one with
  // read_particle_snapshot).
  std::vector<ParticleSnapshot> snapshots;
  nlohmann::json summary;                       // a JSON object

  long frame_count() const { return static_cast<long>(frame_time_s.size()); }
};

// Writes a simulation held in memory (header, porosity with frame_time_s, both series,
// snapshots with their own times, summary; snapshot_time_s and snapshot_sizes are ignored)
// through SimulationWriter, each dataset in one piece. Same checks and errors as the writer.
void write_simulation_file(const std::string& path, const SimulationFile& simulation,
                           const SimulationWriteOptions& options = {});

// Reads and validates everything: format and version, header attributes and their
// constraints, scene hash against the stored scene text, grid and mask, every shape, strictly
// increasing finite times of each series, field values finite and in [0, 1], particle values
// finite with diameters > 0, summary a JSON object. Throws DataError naming the file and the
// dataset or attribute (and the frame, cell or row and value where one is at fault).
SimulationFile read_simulation_file(const std::string& path);

// As read_simulation_file, without the field values and the particle arrays (porosity is
// 0 x frames, snapshots empty; snapshot_time_s and snapshot_sizes are read): for planning
// partial reads of long runs.
SimulationFile read_simulation_header(const std::string& path);

// Frames [begin, end) of the porosity field, cells x (end - begin), with the same checks.
// Throws OptionError unless 0 <= begin < end <= frames.
Eigen::MatrixXd read_porosity_frames(const std::string& path, long begin, long end);

// Frames [begin, end) of a stored cell field, (cells x components) x (end - begin), with the same
// checks. Throws DataError if the file has no such field, OptionError for a bad range.
Eigen::MatrixXd read_cell_field_frames(const std::string& path, CellField field, long begin, long end);

// Snapshot `index` (0 <= index < snapshots, else OptionError), with the same checks.
ParticleSnapshot read_particle_snapshot(const std::string& path, long index);

}  // namespace ect::io
