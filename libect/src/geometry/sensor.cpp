#include "ect/geometry/sensor.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"

namespace ect::geometry {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Reads one table, remembering which keys were consumed so that leftovers
// (typos, unsupported options) are rejected with their full dotted name.
class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, std::string source)
      : t_(t), prefix_(std::move(prefix)), source_(std::move(source)) {}

  std::string key_name(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }

  bool has(const std::string& k) const { return t_.contains(k); }

  double number(const std::string& k, std::optional<double> def = std::nullopt) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) {
      if (def) return *def;
      throw OptionError(source_ + ": missing required key '" + key_name(k) + "'");
    }
    if (auto v = n->value<double>()) {
      // TOML allows inf and nan; no sensor dimension or permittivity can be either.
      if (!std::isfinite(*v))
        throw OptionError(source_ + ": " + key_name(k) + " = " + detail::to_text(*v) + " violates finite (no inf/nan)");
      return *v;
    }
    throw OptionError(source_ + ": " + key_name(k) + " must be a number");
  }
  int integer(const std::string& k, std::optional<int> def = std::nullopt) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) {
      if (def) return *def;
      throw OptionError(source_ + ": missing required key '" + key_name(k) + "'");
    }
    if (n->is_integer()) {
      // TOML integers are 64-bit: narrowing 4294967308 to int would give 12.
      const int64_t v = *n->value<int64_t>();
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        throw OptionError(source_ + ": " + key_name(k) + " = " + std::to_string(v) + " violates " +
                          std::to_string(std::numeric_limits<int>::min()) + " <= " + key_name(k) +
                          " <= " + std::to_string(std::numeric_limits<int>::max()));
      return static_cast<int>(v);
    }
    throw OptionError(source_ + ": " + key_name(k) + " must be an integer");
  }
  std::string string(const std::string& k, std::optional<std::string> def = std::nullopt) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) {
      if (def) return *def;
      throw OptionError(source_ + ": missing required key '" + key_name(k) + "'");
    }
    if (auto v = n->value<std::string>()) return *v;
    throw OptionError(source_ + ": " + key_name(k) + " must be a string");
  }
  bool boolean(const std::string& k, bool def) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) return def;
    if (auto v = n->value<bool>()) return *v;
    throw OptionError(source_ + ": " + key_name(k) + " must be true or false");
  }
  const toml::table* table(const std::string& k, bool required) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) {
      if (required) throw OptionError(source_ + ": missing required table [" + key_name(k) + "]");
      return nullptr;
    }
    if (!n->is_table()) throw OptionError(source_ + ": " + key_name(k) + " must be a table");
    return n->as_table();
  }
  const toml::array* array(const std::string& k, bool required) {
    used_.insert(k);
    const toml::node* n = t_.get(k);
    if (!n) {
      if (required) throw OptionError(source_ + ": missing required array [[" + key_name(k) + "]]");
      return nullptr;
    }
    if (!n->is_array()) throw OptionError(source_ + ": " + key_name(k) + " must be an array of tables");
    return n->as_array();
  }
  template <class E, std::size_t N>
  E choice(const std::array<std::pair<E, std::string_view>, N>& table, const std::string& k, const char* def) {
    const std::string text = string(k, std::string(def));
    try {
      return enum_from_string(table, text, key_name(k));
    } catch (const OptionError& e) {
      throw OptionError(source_ + ": " + e.what());
    }
  }
  void reject_unknown() const {
    for (const auto& [k, v] : t_) {
      std::string key(k.str());
      if (!used_.count(key))
        throw OptionError(source_ + ": unknown key '" + key_name(key) + "'");
    }
  }

 private:
  const toml::table& t_;
  std::string prefix_;
  std::string source_;
  std::set<std::string> used_;
};

}  // namespace

double Sensor::electrode_angle(int k) const {
  const double s = numbering == Numbering::kCounterClockwise ? 1.0 : -1.0;
  return first_electrode_angle_rad + s * k * 2.0 * std::numbers::pi / electrode_count;
}

std::vector<std::pair<int, int>> Sensor::pairs() const {
  std::vector<std::pair<int, int>> out;
  out.reserve(pair_count());
  for (int a = 0; a < electrode_count; ++a)
    for (int b = a + 1; b < electrode_count; ++b) out.emplace_back(a, b);
  return out;
}

int Sensor::pair_index(int a, int b) const {
  if (a > b) std::swap(a, b);
  require(a >= 0 && b < electrode_count && a != b, name, "pair", std::to_string(a + 1) + "-" + std::to_string(b + 1),
          "1 <= a < b <= electrode count");
  // Pairs before row a: sum_{i<a} (E-1-i); then offset b-a-1.
  const int e = electrode_count;
  return a * (2 * e - a - 1) / 2 + (b - a - 1);
}

void Sensor::validate() const {
  const std::string& w = source.empty() ? name : source;
  require(electrode_count >= 3, w, "electrodes.count", electrode_count, "at least 3 electrodes");
  require(electrode_count <= 64, w, "electrodes.count", electrode_count, "at most 64 electrodes");
  const double pitch = 2.0 * std::numbers::pi / electrode_count;
  require(electrode_span_rad > 0.0, w, "electrodes.span_deg", electrode_span_rad / kDeg, "> 0");
  require(electrode_span_rad < pitch, w, "electrodes.span_deg", electrode_span_rad / kDeg,
          "< 360/count = " + detail::to_text(pitch / kDeg) + " (electrode arcs overlap)");
  require(pipe_inner_radius_m > 0.0, w, "pipe.inner_radius_m", pipe_inner_radius_m, "> 0");
  require(pipe_outer_radius_m > pipe_inner_radius_m, w, "pipe.outer_radius_m", pipe_outer_radius_m,
          "> pipe.inner_radius_m = " + detail::to_text(pipe_inner_radius_m) + " (radii must increase)");
  require(electrode_radius_m >= pipe_inner_radius_m, w, "electrodes.radius_m", electrode_radius_m,
          ">= pipe.inner_radius_m = " + detail::to_text(pipe_inner_radius_m) +
              " (electrodes sit on the inner surface, in or outside the wall, never in the imaging region)");
  require(screen_radius_m > electrode_radius_m, w, "screen.radius_m", screen_radius_m,
          "> electrodes.radius_m = " + detail::to_text(electrode_radius_m) + " (radii must increase)");
  require(electrode_length_m > 0.0, w, "electrodes.length_m", electrode_length_m, "> 0");
  require(wall_permittivity >= 1.0, w, "pipe.wall_permittivity", wall_permittivity, ">= 1");
  require(gap_permittivity >= 1.0, w, "screen.gap_permittivity", gap_permittivity, ">= 1");
  if (radial_guards) {
    require(guard_inner_radius_m >= pipe_outer_radius_m, w, "guards.inner_radius_m", guard_inner_radius_m,
            ">= pipe.outer_radius_m (guards cannot enter the wall)");
    require(guard_outer_radius_m > guard_inner_radius_m, w, "guards.outer_radius_m", guard_outer_radius_m,
            "> guards.inner_radius_m = " + detail::to_text(guard_inner_radius_m));
    require(guard_outer_radius_m <= screen_radius_m, w, "guards.outer_radius_m", guard_outer_radius_m,
            "<= screen.radius_m = " + detail::to_text(screen_radius_m));
  }
  require(grid_size >= 4 && grid_size <= 256, w, "image.grid_size", grid_size, "4 <= grid_size <= 256");
  require(empty_permittivity >= 1.0, w, "materials.empty_permittivity", empty_permittivity, ">= 1");
  require(particle_permittivity > empty_permittivity, w, "materials.particle_permittivity",
          particle_permittivity, "> materials.empty_permittivity = " + detail::to_text(empty_permittivity));
  require(packing_fraction > 0.0 && packing_fraction < 1.0, w, "materials.packing_fraction", packing_fraction,
          "0 < packing_fraction < 1");
  require(!planes.empty(), w, "planes", 0, "at least one [[planes]] entry");
  std::set<std::string> names;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    require(!planes[i].name.empty(), w, "planes[" + std::to_string(i) + "].name", "''", "non-empty");
    require(names.insert(planes[i].name).second, w, "planes[" + std::to_string(i) + "].name", planes[i].name,
            "unique plane names");
    if (i > 0)
      require(planes[i].z_m > planes[i - 1].z_m, w, "planes[" + std::to_string(i) + "].z_m", planes[i].z_m,
              "> z_m of the plane before (planes listed bottom to top)");
  }
}

Sensor parse_sensor(const std::string& toml_text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw OptionError(os.str());
  }
  Sensor s;
  s.source = source;
  TableReader top(root, "", source);
  s.name = top.string("name");
  s.description = top.string("description", std::string());

  {
    TableReader t(*top.table("electrodes", true), "electrodes", source);
    s.electrode_count = t.integer("count");
    s.electrode_span_rad = t.number("span_deg") * kDeg;
    s.first_electrode_angle_rad = t.number("first_angle_deg", 0.0) * kDeg;
    s.numbering = t.choice(kNumberingNames, "direction", "counter-clockwise");
    s.electrode_radius_m = t.number("radius_m");
    s.electrode_length_m = t.number("length_m");
    t.reject_unknown();
  }
  {
    TableReader t(*top.table("pipe", true), "pipe", source);
    s.pipe_inner_radius_m = t.number("inner_radius_m");
    s.pipe_outer_radius_m = t.number("outer_radius_m");
    s.wall_permittivity = t.number("wall_permittivity");
    t.reject_unknown();
  }
  {
    TableReader t(*top.table("screen", true), "screen", source);
    s.screen_radius_m = t.number("radius_m");
    s.gap_permittivity = t.number("gap_permittivity", 1.0);
    t.reject_unknown();
  }
  if (const toml::table* g = top.table("guards", false)) {
    TableReader t(*g, "guards", source);
    s.radial_guards = t.boolean("radial", true);
    s.guard_inner_radius_m = t.number("inner_radius_m", s.electrode_radius_m);
    s.guard_outer_radius_m = t.number("outer_radius_m", s.screen_radius_m);
    t.reject_unknown();
  }
  if (const toml::array* arr = top.array("planes", true)) {
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table* pt = (*arr)[i].as_table();
      if (!pt) throw OptionError(source + ": planes[" + std::to_string(i) + "] must be a table");
      TableReader t(*pt, "planes[" + std::to_string(i) + "]", source);
      Plane p;
      p.name = t.string("name");
      p.z_m = t.number("z_m");
      t.reject_unknown();
      s.planes.push_back(p);
    }
  }
  if (const toml::table* im = top.table("image", false)) {
    TableReader t(*im, "image", source);
    s.grid_size = t.integer("grid_size", 32);
    s.pixel_rule = t.choice(kPixelRuleNames, "pixel_rule", "centre-inside");
    t.reject_unknown();
  }
  if (const toml::table* m = top.table("materials", false)) {
    TableReader t(*m, "materials", source);
    s.empty_permittivity = t.number("empty_permittivity", 1.0);
    s.particle_name = t.string("particle_name", std::string("LLDPE"));
    s.particle_permittivity = t.number("particle_permittivity", 2.25);
    s.packing_fraction = t.number("packing_fraction", 0.6);
    t.reject_unknown();
  }
  top.reject_unknown();
  s.source_sha256 = sha256_hex(toml_text);
  s.validate();
  return s;
}

Sensor load_sensor(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open sensor file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_sensor(ss.str(), path);
}

}  // namespace ect::geometry
