#include "ect/sim/import/openfoam_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/version.hpp"
#include "parse_number.hpp"

namespace ect::sim::import {
namespace {

namespace fs = std::filesystem;

std::string num_text(double v) {
  std::ostringstream o;
  o.precision(8);
  o << v;
  return o.str();
}

using detail::parse_double;
using detail::parse_long;

// Lazy tokenizer of OpenFOAM dictionary text: punctuation ( ) { } [ ] ; as single tokens,
// everything else split at white space and punctuation; // and /* */ comments skipped;
// "strings" kept whole. Errors name the file and the line.
class Tokens {
 public:
  explicit Tokens(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw DataError("OpenFOAM file " + path + ": cannot open the file");
    std::ostringstream s;
    s << in.rdbuf();
    text_ = s.str();
  }
  // Next token; empty at the end of the file.
  std::string next() {
    skip_space();
    tok_line_ = line_;
    if (pos_ >= text_.size()) return "";
    const char c = text_[pos_];
    if (is_punct(c)) {
      ++pos_;
      return std::string(1, c);
    }
    if (c == '"') {
      const auto e = text_.find('"', pos_ + 1);
      const std::size_t stop = e == std::string::npos ? text_.size() : e + 1;
      std::string t = text_.substr(pos_, stop - pos_);
      count_lines(pos_, stop);
      pos_ = stop;
      return t;
    }
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !is_punct(text_[pos_]) && !std::isspace(static_cast<unsigned char>(text_[pos_])) &&
           !(text_[pos_] == '/' && pos_ + 1 < text_.size() && (text_[pos_ + 1] == '/' || text_[pos_ + 1] == '*')))
      ++pos_;
    return text_.substr(b, pos_ - b);
  }
  std::string expect(const std::string& what) {
    const std::string t = next();
    if (t.empty()) fail(what, "end of file");
    return t;
  }
  void expect_token(const std::string& token, const std::string& context) {
    const std::string t = next();
    if (t != token) fail("'" + token + "' " + context, t.empty() ? "end of file" : t);
  }
  double expect_number(const std::string& what) {
    const std::string t = next();
    double v = 0;
    if (!parse_double(t, v)) fail(what, t.empty() ? "end of file" : t);
    return v;
  }
  long expect_integer(const std::string& what) {
    const std::string t = next();
    long v = 0;
    if (!parse_long(t, v)) fail(what, t.empty() ? "end of file" : t);
    return v;
  }
  // Skips a value: up to the ';' at depth 0, or one balanced ( ) / { } group (and a ';' after it).
  void skip_value() {
    int depth = 0;
    for (std::string t = next(); !t.empty(); t = next()) {
      if (t == "(" || t == "{" || t == "[") ++depth;
      if (t == ")" || t == "}" || t == "]") {
        if (--depth == 0) {
          const std::size_t save = pos_;
          const long save_line = line_;
          if (next() != ";") {
            pos_ = save;
            line_ = save_line;
          }
          return;
        }
      }
      if (t == ";" && depth == 0) return;
    }
  }
  [[noreturn]] void fail(const std::string& expected, const std::string& found) const {
    throw DataError("OpenFOAM file " + path_ + ", line " + std::to_string(tok_line_) + ": expected " + expected +
                    ", found '" + (found.size() > 60 ? found.substr(0, 60) + "..." : found) + "'");
  }
  const std::string& path() const { return path_; }

 private:
  static bool is_punct(char c) { return c == '(' || c == ')' || c == '{' || c == '}' || c == '[' || c == ']' || c == ';'; }
  void count_lines(std::size_t b, std::size_t e) {
    line_ += static_cast<long>(std::count(text_.begin() + static_cast<long>(b), text_.begin() + static_cast<long>(e), '\n'));
  }
  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '*') {
        const auto e = text_.find("*/", pos_ + 2);
        const std::size_t stop = e == std::string::npos ? text_.size() : e + 2;
        count_lines(pos_, stop);
        pos_ = stop;
      } else {
        return;
      }
    }
  }
  std::string path_, text_;
  std::size_t pos_ = 0;
  long line_ = 1, tok_line_ = 1;
};

// FoamFile { ... format ascii; ... }: refuses binary files.
void read_foam_header(Tokens& t) {
  t.expect_token("{", "after FoamFile");
  int depth = 1;
  std::string prev;
  for (std::string s = t.expect("the end of the FoamFile header '}'"); ; s = t.expect("the end of the FoamFile header '}'")) {
    if (s == "{") ++depth;
    if (s == "}" && --depth == 0) return;
    if (prev == "format" && s != "ascii") t.fail("format ascii (binary OpenFOAM files are not supported: "
                                                 "set writeFormat ascii in system/controlDict and foamFormatConvert)", s);
    prev = s;
  }
}

}  // namespace

BlockMeshGrid read_block_mesh_dict(const std::string& path) {
  Tokens t(path);
  double scale = 1.0;
  std::vector<std::array<double, 3>> vertices;
  bool have_vertices = false, have_block = false;
  std::array<long, 8> hex{};
  BlockMeshGrid g;
  for (std::string k = t.next(); !k.empty(); k = t.next()) {
    if (k[0] == '#' || k[0] == '$')
      t.fail("plain keywords and numbers (" + std::string(k[0] == '#' ? "#directives" : "$variables") +
                 " in a blockMeshDict are not supported: write the numbers out)",
             k);
    if (k == "FoamFile") {
      read_foam_header(t);
    } else if (k == "convertToMeters" || k == "scale") {
      scale = t.expect_number("a number after " + k);
      if (!(scale > 0)) t.fail("a positive " + k, num_text(scale));
      t.expect_token(";", "after " + k);
    } else if (k == "vertices") {
      t.expect_token("(", "opening the vertices list");
      for (std::string s = t.expect("'(' of a vertex or ')'"); s != ")"; s = t.expect("'(' of a vertex or ')'")) {
        if (s != "(") t.fail("'(' of a vertex (x y z) or ')' ending the list", s);
        std::array<double, 3> v{};
        for (int a = 0; a < 3; ++a) v[a] = t.expect_number("vertex coordinate " + std::string(1, "xyz"[a]));
        t.expect_token(")", "closing a vertex (x y z)");
        vertices.push_back(v);
      }
      t.expect_token(";", "after the vertices list");
      have_vertices = true;
    } else if (k == "blocks") {
      t.expect_token("(", "opening the blocks list");
      int blocks = 0;
      for (std::string s = t.expect("'hex' or ')'"); s != ")"; s = t.expect("'hex' or ')'")) {
        if (s != "hex") t.fail("'hex' (the only block type supported)", s);
        if (++blocks > 1) t.fail("one block (multi-block meshes are not supported)", "a second hex");
        t.expect_token("(", "opening the hex's 8 vertex labels");
        for (int i = 0; i < 8; ++i) hex[i] = t.expect_integer("vertex label " + std::to_string(i + 1) + " of 8");
        t.expect_token(")", "after the hex's 8 vertex labels");
        std::string c = t.expect("'(' of the cell counts (nx ny nz)");
        if (c != "(") c = t.expect("'(' of the cell counts (nx ny nz)");  // an optional zone name
        if (c != "(") t.fail("'(' of the cell counts (nx ny nz)", c);
        for (int a = 0; a < 3; ++a) {
          g.cells[a] = t.expect_integer("cell count n" + std::string(1, "xyz"[a]));
          if (g.cells[a] < 1) t.fail("a cell count >= 1", std::to_string(g.cells[a]));
        }
        t.expect_token(")", "after the cell counts");
        const std::string grading = t.expect("simpleGrading");
        if (grading != "simpleGrading") t.fail("'simpleGrading (1 1 1)' (other gradings are not supported)", grading);
        t.expect_token("(", "after simpleGrading");
        for (int a = 0; a < 3; ++a) {
          const std::string gs = t.expect("grading 1");
          double gv = 0;
          if (!parse_double(gs, gv) || gv != 1.0)
            t.fail("grading 1 along " + std::string(1, "xyz"[a]) + " (only uniform grids, simpleGrading (1 1 1))", gs);
        }
        t.expect_token(")", "closing simpleGrading (1 1 1)");
      }
      t.expect_token(";", "after the blocks list");
      have_block = blocks == 1;
    } else if (k == "edges") {
      t.expect_token("(", "opening the edges list");
      const std::string s = t.expect("')' (curved edges are not supported)");
      if (s != ")") t.fail("an empty edges list ')' (curved edges are not supported)", s);
      t.expect_token(";", "after the edges list");
    } else {
      t.skip_value();  // boundary, patches, mergePatchPairs, defaultPatch, ...
    }
  }
  if (!have_vertices) throw DataError("OpenFOAM file " + path + ": no 'vertices' list");
  if (!have_block) throw DataError("OpenFOAM file " + path + ": no 'blocks' list with one hex block");
  for (int i = 0; i < 8; ++i)
    if (hex[i] < 0 || hex[i] >= static_cast<long>(vertices.size()))
      throw DataError("OpenFOAM file " + path + ": hex vertex label " + std::to_string(hex[i]) +
                      " outside the vertices list (" + std::to_string(vertices.size()) + " vertices)");
  std::array<std::array<double, 3>, 8> v;
  for (int i = 0; i < 8; ++i)
    for (int a = 0; a < 3; ++a) v[i][a] = vertices[hex[i]][a] * scale;
  // blockMesh's local axes: x1 = v0 -> v1, x2 = v0 -> v3, x3 = v0 -> v4; corner i has offsets
  // (bit pattern of the hex order) along them.
  static constexpr int kOff[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                     {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int a = 0; a < 3; ++a) {
    g.lo_m[a] = v[0][a];
    g.hi_m[a] = v[a == 0 ? 1 : a == 1 ? 3 : 4][a];
  }
  double ext = 0.0;
  for (int a = 0; a < 3; ++a) ext = std::max(ext, std::abs(g.hi_m[a] - g.lo_m[a]));
  bool box = ext > 0;
  for (int a = 0; a < 3 && box; ++a) box = g.hi_m[a] - g.lo_m[a] > 1e-9 * ext;
  for (int i = 0; i < 8 && box; ++i)
    for (int a = 0; a < 3; ++a)
      if (std::abs(v[i][a] - (kOff[i][a] ? g.hi_m[a] : g.lo_m[a])) > 1e-9 * ext) box = false;
  if (!box)
    throw DataError("OpenFOAM file " + path +
                    ": the hex block is not an axis-aligned box in blockMesh order (v0 the lower corner, v1 along +x, "
                    "v3 along +y, v4 along +z); only such grids have a known cell order");
  return g;
}

std::vector<double> read_internal_field(const std::string& path, long cells) {
  Tokens t(path);
  for (std::string k = t.next(); !k.empty(); k = t.next()) {
    if (k == "FoamFile") {
      read_foam_header(t);
      continue;
    }
    if (k != "internalField") {
      t.skip_value();
      continue;
    }
    const std::string kind = t.expect("'uniform' or 'nonuniform'");
    if (kind == "uniform") {
      const double v = t.expect_number("the uniform value");
      t.expect_token(";", "after the uniform value");
      return std::vector<double>(static_cast<std::size_t>(cells), v);
    }
    if (kind != "nonuniform") t.fail("'uniform' or 'nonuniform' after internalField", kind);
    const std::string type = t.expect("List<scalar>");
    if (type != "List<scalar>") t.fail("List<scalar> (a volScalarField)", type);
    const long n = t.expect_integer("the number of values");
    if (n != cells)
      t.fail(std::to_string(cells) + " values (one per cell of the blockMesh grid)", std::to_string(n));
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(n));
    const std::string open = t.expect("'(' or '{'");
    if (open == "{") {  // n{v}: n equal values
      const double v = t.expect_number("the value of n{v}");
      t.expect_token("}", "closing n{v}");
      out.assign(static_cast<std::size_t>(n), v);
    } else {
      if (open != "(") t.fail("'(' opening the list of values", open);
      for (long i = 0; i < n; ++i) out.push_back(t.expect_number("value " + std::to_string(i + 1) + " of " + std::to_string(n)));
      t.expect_token(")", "closing the list of " + std::to_string(n) + " values");
    }
    t.expect_token(";", "after the internalField list");
    return out;
  }
  throw DataError("OpenFOAM file " + path + ": no internalField");
}

void OpenFoamReadOptions::validate() const {
  const char* w = "OpenFoamReadOptions";
  require(!phase.empty() && phase.find('/') == std::string::npos, w, "phase", phase, "a phase name (alpha.<phase>)");
  require(std::isfinite(frame_interval_s) && frame_interval_s > 0, w, "frame_interval_s", frame_interval_s, "> 0");
  require(std::isfinite(first_time_s), w, "first_time_s", first_time_s, "finite");
  require(std::isfinite(last_time_s) && (last_time_s < 0 || last_time_s >= first_time_s), w, "last_time_s",
          last_time_s, "< 0 (no limit) or >= first_time_s");
  bed.validate(w);
}

bool looks_like_openfoam_case(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) &&
         (fs::exists(fs::path(path) / "system" / "blockMeshDict", ec) || fs::exists(fs::path(path) / "system" / "controlDict", ec));
}

io::SimulationFile read_openfoam_case(const std::string& case_dir, const OpenFoamReadOptions& opt) {
  opt.validate();
  const fs::path dir(case_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw DataError("OpenFOAM case " + case_dir + ": not a directory");
  const fs::path bmd = dir / "system" / "blockMeshDict";
  if (!fs::exists(bmd, ec))
    throw DataError("OpenFOAM case " + case_dir + ": no system/blockMeshDict (only blockMesh grids are read)");
  const BlockMeshGrid bg = read_block_mesh_dict(bmd.string());

  // Vertical axis from constant/g.
  int vertical = 2;
  const fs::path gfile = dir / "constant" / "g";
  if (fs::exists(gfile, ec)) {
    Tokens t(gfile.string());
    bool found = false;
    for (std::string k = t.next(); !k.empty() && !found; k = t.next()) {
      if (k == "FoamFile") {
        read_foam_header(t);
      } else if (k == "value") {
        t.expect_token("(", "opening the gravity vector (gx gy gz)");
        std::array<double, 3> gv{};
        for (int a = 0; a < 3; ++a) gv[a] = t.expect_number("gravity component " + std::string(1, "xyz"[a]));
        t.expect_token(")", "closing the gravity vector");
        int best = 2;
        for (int a = 0; a < 3; ++a)
          if (std::abs(gv[a]) > std::abs(gv[best])) best = a;
        if (gv[best] != 0.0) vertical = best;
        found = true;
      } else {
        t.skip_value();
      }
    }
  }
  const std::array<int, 3> axes{(vertical + 1) % 3, (vertical + 2) % 3, vertical};  // libect axis -> OpenFOAM axis

  // Time directories with alpha.<phase>.
  const std::string field = "alpha." + opt.phase;
  struct TimeDir {
    double t;
    fs::path path;
  };
  std::vector<TimeDir> times;
  std::vector<std::string> seen;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_directory()) continue;
    const std::string name = e.path().filename().string();
    double tv = 0;
    if (!parse_double(name, tv)) continue;
    seen.push_back(name);
    if (tv < opt.first_time_s - 1e-12 || (opt.last_time_s >= 0 && tv > opt.last_time_s + 1e-12)) continue;
    const fs::path f = e.path() / field;
    if (fs::exists(f, ec)) {
      times.push_back({tv, f});
    } else if (fs::exists(e.path() / (field + ".gz"), ec)) {
      throw DataError("OpenFOAM case " + case_dir + ": " + name + "/" + field +
                      ".gz is compressed; set writeCompression off (or gunzip the fields)");
    }
  }
  std::sort(times.begin(), times.end(), [](const TimeDir& a, const TimeDir& b) { return a.t < b.t; });
  if (times.empty()) {
    std::sort(seen.begin(), seen.end());
    std::string list;
    for (const auto& s : seen) list += (list.empty() ? "" : ", ") + s;
    throw DataError("OpenFOAM case " + case_dir + ": no time directory holds " + field + " (time directories: " +
                    (list.empty() ? "none" : list) + "); choose the phase (alpha.<phase>) or the time range");
  }
  double interval = opt.frame_interval_s;
  if (times.size() > 1) {
    interval = (times.back().t - times.front().t) / static_cast<double>(times.size() - 1);
    for (std::size_t k = 1; k < times.size(); ++k)
      if (std::abs(times[k].t - times[k - 1].t - interval) > 0.01 * interval)
        throw DataError("OpenFOAM case " + case_dir + ": time directories are not uniformly spaced (" +
                        num_text(times[k - 1].t) + " -> " + num_text(times[k].t) + ", mean interval " +
                        num_text(interval) + " s); select a uniformly written range (first/last time)");
  }

  io::SimulationFile sim;
  auto& h = sim.header;
  h.model = io::SimulationModel::kTfm;
  for (int a = 0; a < 3; ++a) {
    h.grid.cells[a] = bg.cells[axes[a]];
    h.grid.lo_m[a] = bg.lo_m[axes[a]];
    h.grid.hi_m[a] = bg.hi_m[axes[a]];
  }
  auto vec = [](const std::array<double, 3>& v) {
    return "[" + num_text(v[0]) + ", " + num_text(v[1]) + ", " + num_text(v[2]) + "]";
  };
  std::ostringstream scene;
  scene << "# imported from the OpenFOAM case " << case_dir << " (" << field << ", vertical axis "
        << "xyz"[vertical] << ")\n[domain]\nlo_m = " << vec(h.grid.lo_m) << "\nhi_m = " << vec(h.grid.hi_m)
        << "\nperiodic = [false, false, false]\ncylinder_diameter_m = " << num_text(opt.bed.cylinder_diameter_m)
        << "\n[particles]\n";
  h.scene_text = scene.str();
  h.scene_hash = io::scene_text_hash(h.scene_text);
  const long nc = h.grid.cell_count();
  if (opt.bed.cylinder_diameter_m > 0) {
    h.grid.mask.assign(static_cast<std::size_t>(nc), 1);
    const double cx = 0.5 * (h.grid.lo_m[0] + h.grid.hi_m[0]), cy = 0.5 * (h.grid.lo_m[1] + h.grid.hi_m[1]);
    const double r2 = 0.25 * opt.bed.cylinder_diameter_m * opt.bed.cylinder_diameter_m;
    for (long iz = 0; iz < h.grid.cells[2]; ++iz)
      for (long iy = 0; iy < h.grid.cells[1]; ++iy)
        for (long ix = 0; ix < h.grid.cells[0]; ++ix) {
          const double x = h.grid.lo_m[0] + (ix + 0.5) * h.grid.cell_size_m(0) - cx;
          const double y = h.grid.lo_m[1] + (iy + 0.5) * h.grid.cell_size_m(1) - cy;
          if (x * x + y * y > r2) h.grid.mask[h.grid.cell_index(ix, iy, iz)] = 0;
        }
  }
  h.pressure_pa = opt.bed.pressure_pa;
  h.temperature_k = opt.bed.temperature_k;
  h.gas_density_kg_m3 = opt.bed.pressure_pa * 0.028 / (8.314462618 * opt.bed.temperature_k);  // nominal (N2)
  h.gas_viscosity_pa_s = 1.8e-5;
  h.superficial_velocity_m_s = 0.0;
  h.particle_diameter_m = 1e-4;  // not in the fields; nominal
  h.particle_density_kg_m3 = 1000.0;
  h.particle_count = 0;
  h.frame_interval_s = interval;
  h.pressure_interval_s = interval;
  h.provenance = std::string("libect ") + kVersion + " sim::import::read_openfoam_case: " + case_dir + ", " + field +
                 (opt.phase_is_gas ? " (gas: porosity = alpha)" : " (solids: porosity = 1 - alpha)") + ", " +
                 std::to_string(times.size()) + " time directories " + num_text(times.front().t) + ".." +
                 num_text(times.back().t) + " s, blockMesh " + std::to_string(bg.cells[0]) + " x " +
                 std::to_string(bg.cells[1]) + " x " + std::to_string(bg.cells[2]) + ", vertical " +
                 std::string(1, "xyz"[vertical]) + ", blockMeshDict sha256:" + sha256_file_hex(bmd.string()) +
                 "; gas and particle properties nominal";
  sim.frame_time_s.resize(static_cast<long>(times.size()));
  sim.porosity.resize(nc, static_cast<long>(times.size()));
  const long onx = bg.cells[0], ony = bg.cells[1];
  for (std::size_t k = 0; k < times.size(); ++k) {
    const auto alpha = read_internal_field(times[k].path.string(), nc);
    for (long iz = 0; iz < h.grid.cells[2]; ++iz)
      for (long iy = 0; iy < h.grid.cells[1]; ++iy)
        for (long ix = 0; ix < h.grid.cells[0]; ++ix) {
          std::array<long, 3> o{};
          o[axes[0]] = ix;
          o[axes[1]] = iy;
          o[axes[2]] = iz;
          const long of = (o[2] * ony + o[1]) * onx + o[0];  // blockMesh order: x fastest, then y, then z
          double a = alpha[static_cast<std::size_t>(of)];
          if (!(a >= -1e-6 && a <= 1.0 + 1e-6))
            throw DataError("OpenFOAM file " + times[k].path.string() + ": internalField value " +
                            std::to_string(of + 1) + " = " + num_text(a) + " is not a volume fraction in [0, 1]");
          a = std::clamp(a, 0.0, 1.0);
          const long c = h.grid.cell_index(ix, iy, iz);
          const bool outside = !h.grid.mask.empty() && h.grid.mask[static_cast<std::size_t>(c)] == 0;
          sim.porosity(c, static_cast<long>(k)) = outside ? 1.0 : (opt.phase_is_gas ? a : 1.0 - a);
        }
    sim.frame_time_s[static_cast<long>(k)] = times[k].t;
  }
  return sim;
}

}  // namespace ect::sim::import
