#pragma once
// What a simulation run (DPM or TFM) keeps of its samples until it writes the simulation file, how
// they go into a checkpoint, and the checkpoint file itself (private to the sim library).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"
#include "dpm/state_bytes.hpp"

namespace ect::sim::run_io {

// Every sample of the run so far (kept for the checkpoint and written at the end).
struct Samples {
  std::vector<double> frame_time, frames;  // frames: cells per frame, concatenated
  std::vector<double> pressure_time, p_bottom, p_top;
  std::vector<double> bed_time, bed_height;
  std::vector<double> snap_time;
  std::vector<std::uint64_t> snap_size;
  std::vector<double> snap_data;  // per snapshot: x, y, z, vx, vy, vz, d (size each)
  std::vector<std::int64_t> snap_id;  // per snapshot: the particles' ids (size each)
  long next_frame = 1, next_pressure = 1, next_snapshot = 1;  // k of the next t = k dt sample

  void put(state::ByteWriter& w) const {
    for (const auto* v : {&frame_time, &frames, &pressure_time, &p_bottom, &p_top, &bed_time, &bed_height, &snap_time,
                          &snap_data})
      w.put_array(*v);
    w.put_array(snap_size);
    w.put_array(snap_id);
    w.put<std::int64_t>(next_frame);
    w.put<std::int64_t>(next_pressure);
    w.put<std::int64_t>(next_snapshot);
  }
  void get(state::ByteReader& r) {
    for (auto* v : {&frame_time, &frames, &pressure_time, &p_bottom, &p_top, &bed_time, &bed_height, &snap_time,
                    &snap_data})
      *v = r.get_array<double>();
    snap_size = r.get_array<std::uint64_t>();
    snap_id = r.get_array<std::int64_t>();
    next_frame = r.get<std::int64_t>();
    next_pressure = r.get<std::int64_t>();
    next_snapshot = r.get<std::int64_t>();
  }
};

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError("checkpoint '" + path + "': cannot open");
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

inline void write_bytes_atomic(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("checkpoint '" + path + "': cannot write " + tmp);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw Error("checkpoint '" + path + "': write failed");
  }
  std::filesystem::rename(tmp, path);
}

inline bool due(double t, long k, double interval, double dt_flow) { return t >= k * interval - 0.5 * dt_flow; }

// The series and snapshots of `smp` into `f` (cells: values per porosity frame).
inline void fill_series(io::SimulationFile& f, const Samples& smp, long cells) {
  f.frame_time_s = Eigen::Map<const Eigen::VectorXd>(smp.frame_time.data(), static_cast<long>(smp.frame_time.size()));
  f.porosity = Eigen::Map<const Eigen::MatrixXd>(smp.frames.data(), cells, static_cast<long>(smp.frame_time.size()));
  auto vec = [](const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<long>(v.size())); };
  f.pressure_time_s = vec(smp.pressure_time);
  f.p_bottom_pa = vec(smp.p_bottom);
  f.p_top_pa = vec(smp.p_top);
  f.bed_height_time_s = vec(smp.bed_time);
  f.bed_height_m = vec(smp.bed_height);
  std::size_t off = 0, id_off = 0;
  for (std::size_t k = 0; k < smp.snap_time.size(); ++k) {
    io::ParticleSnapshot ps;
    ps.time_s = smp.snap_time[k];
    const std::size_t m = smp.snap_size[k];
    std::vector<double>* dst[7] = {&ps.x, &ps.y, &ps.z, &ps.vx, &ps.vy, &ps.vz, &ps.diameter};
    for (auto* d : dst) {
      d->assign(smp.snap_data.begin() + static_cast<long>(off), smp.snap_data.begin() + static_cast<long>(off + m));
      off += m;
    }
    ps.id.assign(smp.snap_id.begin() + static_cast<long>(id_off), smp.snap_id.begin() + static_cast<long>(id_off + m));
    id_off += m;
    f.snapshots.push_back(std::move(ps));
  }
}

// The checks every run-options struct shares (`where` names it: "dpm run options").
inline void validate_run_paths(const std::string& where, const std::string& output_path, int threads,
                               double end_time_s, double checkpoint_every_s, const std::string& checkpoint_path,
                               const std::string& restart_path) {
  require(!output_path.empty(), where, "output_path", std::string("(empty)"), "a file path");
  require(threads >= 0, where, "threads", threads, ">= 0");
  require(std::isfinite(end_time_s), where, "end_time_s", end_time_s, "finite");
  require(std::isfinite(checkpoint_every_s) && checkpoint_every_s >= 0, where, "checkpoint_every_s",
          checkpoint_every_s, "finite and >= 0");
  require(restart_path.empty() || restart_path != output_path, where, "restart_path", restart_path,
          "different from output_path");
  const std::string ck = checkpoint_path.empty() ? output_path + ".checkpoint" : checkpoint_path;
  require(ck != output_path, where, "checkpoint_path", ck, "different from output_path");
}

// Checkpoint header: magic, version, scene hash.
inline void put_checkpoint_header(state::ByteWriter& w, const char* magic, std::uint32_t version,
                                  const std::string& hash) {
  w.put_string(magic);
  w.put(version);
  w.put_string(hash);
}
// Reads and checks it; `model` names the kind in messages ("DPM", "TFM").
inline void check_checkpoint_header(state::ByteReader& rd, const std::string& path, const char* magic,
                                    std::uint32_t version, const std::string& hash, const char* model) {
  if (rd.get_string() != magic) throw DataError("checkpoint '" + path + "': not a " + model + " checkpoint");
  const auto v = rd.get<std::uint32_t>();
  if (v != version)
    throw DataError("checkpoint '" + path + "': version " + std::to_string(v) + ", this library reads " +
                    std::to_string(version));
  const std::string saved = rd.get_string();
  if (saved != hash)
    throw DataError("checkpoint '" + path + "': scene hash " + saved + " differs from this scene's " + hash +
                    " (restart needs the same scene)");
}

}  // namespace ect::sim::run_io
