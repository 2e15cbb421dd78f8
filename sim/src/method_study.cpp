// Reconstruction method study: the computations (see method_study.hpp; output in study_writers.cpp).
#include "ect/sim/method_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <thread>

#include "ect/core/error.hpp"
#include "ect/forward/solver.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/version.hpp"

namespace ect::sim {
namespace {

namespace rc = reconstruct;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string number(double v) { return detail::to_text(v); }

bool iterative(rc::Method m) { return m == rc::Method::kIlbp || m == rc::Method::kProjectedLandweber; }

geometry::Sensor load_case_sensor(const StudyCase& c) {
  auto s = geometry::load_sensor(c.sensor_file);
  if (c.particle_permittivity > 0) s.particle_permittivity = c.particle_permittivity;
  s.validate();
  return s;
}

forward::MeshOptions mesh_for(const geometry::Sensor& s, double spacing_pixels) {
  forward::MeshOptions m;
  m.spacing_m = spacing_pixels * 2.0 * s.pipe_inner_radius_m / s.grid_size;
  return m;
}

// Frame-level measures of one reconstruction against its truth.
struct FrameMeasures {
  double relative_error = kNaN, truncated_error = kNaN, correlation = kNaN, mean_porosity_error = kNaN,
         pdf_l1 = kNaN;
};

FrameMeasures measure_frame(const Eigen::VectorXd& k, const Eigen::VectorXd& truth, const geometry::PixelGrid& grid,
                            double alpha, double bin_width) {
  FrameMeasures out;
  if (!k.allFinite()) return out;
  const auto m = compare_images(k, truth, grid);
  out.relative_error = m.relative_error;
  out.correlation = m.correlation;
  out.truncated_error = compare_images(k.cwiseMax(0.0).cwiseMin(1.0), truth, grid).relative_error;
  // Parallel model (X = K_EN), values outside [0, 1] kept: the porosity the image implies.
  const Eigen::VectorXd por_k = (1.0 - alpha * k.array()).matrix();
  const Eigen::VectorXd por_t = (1.0 - alpha * truth.array()).matrix();
  out.mean_porosity_error = std::abs(por_k.mean() - por_t.mean());
  out.pdf_l1 = histogram_l1_distance(por_k, por_t, bin_width);
  return out;
}

// Frames per second of `r` on `frames`: the fastest of repeated calls, repeated until
// `min_seconds` of calls have run (a single call if one already takes that long).
double frames_per_second(const rc::Reconstructor& r, const Eigen::MatrixXd& frames, double min_seconds) {
  Eigen::MatrixXd k;
  rc::ReconstructionWorkspace ws;
  auto t0 = Clock::now();
  r.reconstruct(frames, k, ws);
  double first = seconds_since(t0);
  if (first >= min_seconds) return static_cast<double>(frames.cols()) / first;
  double best = first, total = first;
  for (int calls = 1; (total < min_seconds || calls < 3) && calls < 10000; ++calls) {
    t0 = Clock::now();
    r.reconstruct(frames, k, ws);
    const double dt = seconds_since(t0);
    best = std::min(best, dt);
    total += dt;
  }
  return static_cast<double>(frames.cols()) / best;
}

Eigen::MatrixXd tile_columns(const Eigen::MatrixXd& m, int count) {
  Eigen::MatrixXd out(m.rows(), count);
  for (int j = 0; j < count; ++j) out.col(j) = m.col(j % m.cols());
  return out;
}

bool has_product_form(rc::Method m) { return m == rc::Method::kTikhonov || m == rc::Method::kLandweber; }

// The parameters that matter for the setting's method (the others are unused defaults).
bool same_setting(const MethodSetting& a, const MethodSetting& b) {
  if (a.method != b.method || a.secant_rows() != b.secant_rows()) return false;
  switch (a.method) {
    case rc::Method::kLbp: return true;
    case rc::Method::kTikhonov: return a.tikhonov_t == b.tikhonov_t;
    case rc::Method::kIlbp: return a.iterations == b.iterations && a.ilbp_gain == b.ilbp_gain;
    case rc::Method::kLandweber:
    case rc::Method::kProjectedLandweber: return a.iterations == b.iterations && a.relaxation == b.relaxation;
  }
  return false;
}

// The grid of one method, textbook (product = false) or product form.
void append_grid(const StudyOptions& o, rc::Method method, bool product, std::vector<MethodSetting>& out) {
  MethodSetting s;
  s.method = method;
  s.ilbp_gain = o.ilbp_gain;
  s.product_form = product;
  switch (method) {
    case rc::Method::kLbp: out.push_back(s); break;
    case rc::Method::kTikhonov:
      for (double t : o.tikhonov_t) {
        s.tikhonov_t = t;
        out.push_back(s);
      }
      break;
    case rc::Method::kIlbp:
      for (int n : o.iterations) {
        s.iterations = n;
        out.push_back(s);
      }
      break;
    case rc::Method::kLandweber:
    case rc::Method::kProjectedLandweber: {
      const auto& counts = product && !o.product_iterations.empty() ? o.product_iterations : o.iterations;
      for (double l : o.relaxations)
        for (int n : counts) {
          s.relaxation = l;
          s.iterations = n;
          out.push_back(s);
        }
      break;
    }
  }
}

// Every setting of the sweep, grouped by family in the order of StudyOptions::methods
// (each product-form family right after its textbook one).
std::vector<MethodSetting> build_settings(const StudyOptions& o) {
  std::vector<MethodSetting> out;
  for (auto method : o.methods) {
    append_grid(o, method, false, out);
    if (o.product_forms && has_product_form(method)) append_grid(o, method, true, out);
  }
  if (o.product_forms) {
    // The product default and the same parameters in textbook form, so that the report
    // compares them directly even when the grid skips their parameter values.
    MethodSetting twin = product_default_setting();
    twin.product_form = false;
    for (const MethodSetting& extra : {product_default_setting(), twin}) {
      if (std::find(o.methods.begin(), o.methods.end(), extra.method) == o.methods.end()) continue;
      if (std::any_of(out.begin(), out.end(), [&](const MethodSetting& s) { return same_setting(s, extra); })) continue;
      // After the last setting of its family, keeping the family blocks contiguous.
      auto last = std::find_if(out.rbegin(), out.rend(), [&](const MethodSetting& s) { return s.family() == extra.family(); });
      out.insert(last.base(), extra);
    }
  }
  return out;
}

// First value of a "key : value" line of /proc/cpuinfo ("" if absent).
std::string cpuinfo_value(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const auto pos = line.find(':');
      if (pos == std::string::npos) continue;
      const auto start = line.find_first_not_of(" \t", pos + 1);
      return start == std::string::npos ? "" : line.substr(start);
    }
  return "";
}

std::string simd_flags() {
  const std::string flags = " " + cpuinfo_value("flags") + " ";
  std::string out;
  for (const char* f : {"sse4_2", "avx", "avx2", "fma", "avx512f"})
    if (flags.find(std::string(" ") + f + " ") != std::string::npos) out += (out.empty() ? "" : " ") + std::string(f);
  return out.empty() ? "unknown" : out;
}

std::string compiler_description() {
  std::string s;
#if defined(__clang__)
  s = "clang " __clang_version__;
#elif defined(__GNUC__)
  s = "gcc " __VERSION__;
#else
  s = "unknown compiler";
#endif
#if defined(__AVX512F__)
  s += ", build targets AVX-512";
#elif defined(__AVX2__)
  s += ", build targets AVX2";
#elif defined(__AVX__)
  s += ", build targets AVX";
#else
  s += ", build targets SSE2 only (no -march)";
#endif
#if defined(NDEBUG)
  s += ", NDEBUG";
#endif
  return s;
}

StudyEnvironment collect_environment() {
  StudyEnvironment e;
  e.cpu_model = cpuinfo_value("model name");
  if (e.cpu_model.empty()) e.cpu_model = "unknown";
  e.simd_flags = simd_flags();
  e.compiler = compiler_description();
  e.hardware_threads = static_cast<int>(std::thread::hardware_concurrency());
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  e.date_utc = buf;
  e.toolkit_version = kVersion;
  return e;
}

// Everything the sweeps need for one case.
struct CaseData {
  CaseInfo info;
  geometry::Sensor sensor;
  Eigen::MatrixXd s;         // masked normalised sensitivity as stored (tangent rows), M x N
  Eigen::MatrixXd s_secant;  // the same with secant row scaling (product forms)
  // The matrix a setting reconstructs with.
  const Eigen::MatrixXd& s_for(const MethodSetting& st) const { return st.secant_rows() ? s_secant : s; }
  Eigen::MatrixXd c_clean;  // FD capacitances, M x P [F]
  FdReference reference;
  std::vector<Eigen::VectorXd> truth;  // masked X per phantom
  std::vector<Eigen::MatrixXd> cn;     // per noise level: M x (P * R), column j*R + r
  std::vector<int> realisations;       // R per noise level
};

}  // namespace

bool MethodSetting::secant_rows() const { return product_form && has_product_form(method); }

std::string MethodSetting::family() const { return rc::to_string(method) + (secant_rows() ? "+prior" : ""); }

std::string MethodSetting::label() const {
  const std::string suffix = secant_rows() ? " +prior" : "";
  switch (method) {
    case rc::Method::kLbp: return "lbp";
    case rc::Method::kTikhonov: return "tikhonov t=" + number(tikhonov_t) + suffix;
    case rc::Method::kIlbp: return "ilbp N=" + std::to_string(iterations);
    case rc::Method::kLandweber:
      return "landweber N=" + std::to_string(iterations) + " L=" + number(relaxation) + suffix;
    case rc::Method::kProjectedLandweber:
      return "projected-landweber N=" + std::to_string(iterations) + " L=" + number(relaxation);
  }
  return rc::to_string(method);
}

double MethodSetting::parameter() const {
  switch (method) {
    case rc::Method::kLbp: return 0.0;
    case rc::Method::kTikhonov: return tikhonov_t;
    default: return iterations;
  }
}

rc::ReconstructionOptions MethodSetting::options() const {
  rc::ReconstructionOptions o;
  o.method = method;
  o.iterations = iterations;
  o.relaxation = relaxation;
  o.relaxation_mode = rc::ParameterMode::kRelative;
  o.tikhonov_t = tikhonov_t;
  o.tikhonov_mode = rc::ParameterMode::kRelative;
  o.ilbp_gain = ilbp_gain;
  o.ilbp_gain_mode = rc::ParameterMode::kRelative;
  // The secant half of the product form is in the matrix (CaseData::s_for), not here.
  o.prior = secant_rows() ? rc::StartImage::kLbp : rc::StartImage::kZero;
  return o;
}

MethodSetting product_default_setting() {
  const pipeline::ReconstructRunOptions run;
  const auto& o = run.reconstruction;
  const bool prior = o.prior == rc::StartImage::kLbp, secant = run.row_scaling == pipeline::RowScaling::kSecant;
  // The study has relative parameters and couples prior and row scaling; anything else
  // would need a new study dimension, so fail loudly rather than measure something else.
  if (o.relaxation_mode != rc::ParameterMode::kRelative || o.tikhonov_mode != rc::ParameterMode::kRelative ||
      o.ilbp_gain_mode != rc::ParameterMode::kRelative || prior != secant || (prior && !has_product_form(o.method)))
    throw Error("product_default_setting: the ect reconstruct defaults (method " + rc::to_string(o.method) +
                ", prior " + rc::to_string(o.prior) + ", row scaling " + pipeline::to_string(run.row_scaling) +
                ") have no method-study form");
  MethodSetting s;
  s.method = o.method;
  s.iterations = o.iterations;
  s.relaxation = o.relaxation;
  s.tikhonov_t = o.tikhonov_t;
  s.ilbp_gain = o.ilbp_gain;
  s.product_form = prior;
  return s;
}

void StudyOptions::validate() const {
  const std::string w = "StudyOptions";
  require(!cases.empty(), w, "cases", cases.size(), "at least one case");
  for (const auto& c : cases) {
    require(!c.name.empty(), w, "cases[].name", "''", "non-empty");
    require(std::isfinite(c.particle_permittivity) && c.particle_permittivity >= 0, w,
            "cases[" + c.name + "].particle_permittivity", c.particle_permittivity, "finite and >= 0");
  }
  std::set<std::string> names;
  for (const auto& c : cases) require(names.insert(c.name).second, w, "cases[].name", c.name, "unique");
  require(!phantoms.empty(), w, "phantoms", phantoms.size(), "at least one phantom");
  require(!noise_levels.empty(), w, "noise_levels", noise_levels.size(), "at least one level");
  for (double v : noise_levels) require(std::isfinite(v) && v >= 0 && v < 1, w, "noise_levels[]", v, "0 <= level < 1");
  require(noise_realisations >= 1 && noise_realisations <= 1000, w, "noise_realisations", noise_realisations,
          "1..1000");
  for (double v : {data_spacing_pixels, sensitivity_spacing_pixels, linear_spacing_pixels})
    require(std::isfinite(v) && v > 0.01 && v <= 4, w, "*_spacing_pixels", v, "0.01 < spacing <= 4 pixel sizes");
  require(!methods.empty(), w, "methods", methods.size(), "at least one method");
  require(!iterations.empty(), w, "iterations", iterations.size(), "at least one iteration count");
  for (int n : iterations) require(n >= 1 && n <= 1000000, w, "iterations[]", n, "1..1000000");
  require(!relaxations.empty(), w, "relaxations", relaxations.size(), "at least one relaxation");
  for (double v : relaxations) require(std::isfinite(v) && v > 0 && v < 1, w, "relaxations[]", v, "0 < L < 1 (relative)");
  require(!tikhonov_t.empty(), w, "tikhonov_t", tikhonov_t.size(), "at least one value");
  for (double v : tikhonov_t) require(std::isfinite(v) && v > 0, w, "tikhonov_t[]", v, "> 0 (relative)");
  require(std::isfinite(ilbp_gain) && ilbp_gain > 0 && ilbp_gain < 1, w, "ilbp_gain", ilbp_gain, "0 < g < 1 (relative)");
  require(std::isfinite(semiconvergence_relaxation) && semiconvergence_relaxation > 0 && semiconvergence_relaxation < 1,
          w, "semiconvergence_relaxation", semiconvergence_relaxation, "0 < L < 1 (relative)");
  require(std::isfinite(discrepancy_tau) && discrepancy_tau >= 1, w, "discrepancy_tau", discrepancy_tau, ">= 1");
  require(!thread_counts.empty(), w, "thread_counts", thread_counts.size(), "at least one");
  for (int t : thread_counts) require(t >= 1 && t <= 1024, w, "thread_counts[]", t, "1..1024");
  require(std::isfinite(timing_seconds) && timing_seconds >= 0, w, "timing_seconds", timing_seconds, ">= 0");
  require(timing_frames >= 1 && timing_frames <= 1000000, w, "timing_frames", timing_frames, "1..1000000");
  require(std::isfinite(pdf_bin_width) && pdf_bin_width > 0 && pdf_bin_width <= 1, w, "pdf_bin_width", pdf_bin_width,
          "0 < w <= 1");
  for (double k : linear_contrasts) require(std::isfinite(k) && k > 1 && k <= 1000, w, "linear_contrasts[]", k, "1 < K <= 1000");
  linear_setting.options().validate();
  // The linear-model sweep rescales the stored (tangent) S per contrast; a secant S would
  // be a different linear model, so only textbook settings are accepted there.
  require(!linear_setting.product_form, w, "linear_setting.product_form", "true", "false (textbook S only)");
  for (int n : product_iterations) require(n >= 1 && n <= 1000000, w, "product_iterations[]", n, "1..1000000");
}

std::vector<MethodSetting> study_settings(const StudyOptions& options) {
  options.validate();
  return build_settings(options);
}

StudyOptions full_study_options(const std::string& sensor_dir) {
  StudyOptions o;
  const std::string pvc = sensor_dir + "/pvc300-12e.toml", lab = sensor_dir + "/lab100-8e-guarded.toml";
  o.cases = {{"pvc300-lldpe", pvc, 0.0}, {"pvc300-glass", pvc, 6.0}, {"lab100-glass", lab, 0.0}};
  o.noise_realisations = 8;
  // More than one realisation of the seeded families.
  for (std::uint64_t seed : {2, 3}) {
    auto p = default_parameters(PhantomKind::kRandomSmooth);
    p.seed = seed;
    o.phantoms.emplace_back(PhantomKind::kRandomSmooth, p);
  }
  auto many = default_parameters(PhantomKind::kManyBubbles);
  many.seed = 2;
  o.phantoms.emplace_back(PhantomKind::kManyBubbles, many);
  return o;
}

StudyOptions quick_study_options(const std::string& sensor_dir) {
  StudyOptions o;
  const std::string pvc = sensor_dir + "/pvc300-12e.toml", lab = sensor_dir + "/lab100-8e-guarded.toml";
  o.cases = {{"pvc300-lldpe", pvc, 0.0}, {"pvc300-glass", pvc, 6.0}, {"lab100-glass", lab, 0.0}};
  const auto suite = standard_suite();
  o.phantoms.clear();
  for (const auto& p : suite)
    if (p.name() == "central-bubble" || p.name() == "two-bubbles" || p.name() == "stratified-0.50" ||
        p.name() == "core-annulus")
      o.phantoms.push_back(p);
  o.noise_realisations = 2;
  o.timing_frames = 128;
  o.data_spacing_pixels = 0.55;         // ~5.2 mm on pvc300-12e
  o.sensitivity_spacing_pixels = 0.65;  // ~6.1 mm
  o.linear_spacing_pixels = 0.65;
  o.iterations = {1, 3, 10, 30, 100, 300, 1000};
  o.relaxations = {0.5};
  o.tikhonov_t = {1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0};
  o.timing_seconds = 0.05;
  o.linear_contrasts = {1.25, 1.75, 4.0, 10.0};
  return o;
}

std::vector<std::string> phantom_labels(const std::vector<Phantom>& phantoms) {
  std::vector<std::string> out;
  std::map<std::string, int> seen;
  for (const auto& p : phantoms) {
    const int k = ++seen[p.name()];
    out.push_back(k == 1 ? p.name() : p.name() + "#" + std::to_string(k));
  }
  return out;
}

namespace {

long best_matching(const StudyResult& r, const std::string& case_name, double noise, bool truncated,
                   const std::function<bool(const MethodSetting&)>& keep) {
  long best = -1;
  auto error = [&](const MethodPoint& p) { return truncated ? p.truncated_error : p.relative_error; };
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const auto& p = r.points[i];
    if (p.case_name != case_name || p.noise != noise || !keep(p.setting)) continue;
    if (!std::isfinite(error(p))) continue;
    if (best < 0 || error(p) < error(r.points[static_cast<std::size_t>(best)])) best = static_cast<long>(i);
  }
  return best;
}

}  // namespace

long StudyResult::best_point(const std::string& case_name, double noise, const rc::Method* method,
                             bool truncated) const {
  return best_matching(*this, case_name, noise, truncated,
                       [&](const MethodSetting& s) { return !method || s.method == *method; });
}

long StudyResult::best_point_of_family(const std::string& case_name, double noise, const std::string& family,
                                       bool truncated) const {
  return best_matching(*this, case_name, noise, truncated, [&](const MethodSetting& s) { return s.family() == family; });
}

long StudyResult::find_point(const std::string& case_name, double noise, const MethodSetting& setting) const {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].case_name == case_name && points[i].noise == noise && same_setting(points[i].setting, setting))
      return static_cast<long>(i);
  return -1;
}

std::vector<std::string> StudyResult::families() const {
  std::vector<std::string> out;
  for (const auto& p : points)
    if (std::find(out.begin(), out.end(), p.setting.family()) == out.end()) out.push_back(p.setting.family());
  return out;
}

double histogram_l1_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double w) {
  require(std::isfinite(w) && w > 0, "histogram_l1_distance", "bin_width", w, "finite and > 0");
  std::map<long long, double> h;
  auto add = [&](const Eigen::VectorXd& v, double sign) {
    long n = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i) n += std::isfinite(v[i]) ? 1 : 0;
    if (n == 0) return;
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (std::isfinite(v[i])) h[static_cast<long long>(std::floor(v[i] / w))] += sign / static_cast<double>(n);
  };
  add(a, 1.0);
  add(b, -1.0);
  double d = 0.0;
  for (const auto& [bin, v] : h) d += std::abs(v);
  return d;
}

std::vector<std::size_t> pareto_front(const std::vector<double>& speed, const std::vector<double>& error) {
  require(speed.size() == error.size(), "pareto_front", "speed size", speed.size(),
          "== error size = " + std::to_string(error.size()));
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < speed.size(); ++i)
    if (std::isfinite(speed[i]) && std::isfinite(error[i])) idx.push_back(i);
  // Fastest first (ties: most accurate first); a point is on the front if it is more
  // accurate than every faster-or-equal point before it.
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return speed[a] != speed[b] ? speed[a] > speed[b] : error[a] < error[b];
  });
  std::vector<std::size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i : idx)
    if (error[i] < best) {
      front.push_back(i);
      best = error[i];
    }
  return front;
}

StudyResult run_method_study(const StudyOptions& options, const StudyProgress& progress) {
  options.validate();
  const auto t_start = Clock::now();
  StudyResult result;
  result.options = options;
  result.environment = collect_environment();
  const auto settings = build_settings(options);
  std::vector<std::string> setting_families;
  for (const auto& st : settings)
    if (std::find(setting_families.begin(), setting_families.end(), st.family()) == setting_families.end())
      setting_families.push_back(st.family());
  const auto labels = phantom_labels(options.phantoms);
  const int np = static_cast<int>(options.phantoms.size());
  const std::size_t nc = options.cases.size();
  // Progress: the cases share 85%, the linear sweep the rest.
  auto report = [&](double f, const std::string& stage) {
    if (progress) progress(std::clamp(f, 0.0, 1.0), stage);
  };

  for (std::size_t ci = 0; ci < nc; ++ci) {
    const StudyCase& sc = options.cases[ci];
    const double base = 0.85 * static_cast<double>(ci) / static_cast<double>(nc);
    const double span = 0.85 / static_cast<double>(nc);
    CaseData cd;
    cd.sensor = load_case_sensor(sc);
    const geometry::PixelGrid grid(cd.sensor);
    result.grid_n = grid.n();
    CaseInfo& info = cd.info;
    info.name = sc.name;
    info.sensor_name = cd.sensor.name;
    info.sensor_file = sc.sensor_file;
    info.electrodes = cd.sensor.electrode_count;
    info.pairs = cd.sensor.pair_count();
    info.pixels = grid.mask_count();
    info.eps_low = cd.sensor.empty_permittivity;
    info.eps_high = cd.sensor.full_permittivity();
    info.packing_fraction = cd.sensor.packing_fraction;
    info.pixel_size_m = grid.pixel_size();

    // Sensitivity matrix on its own mesh.
    report(base, sc.name + ": sensitivity matrix");
    {
      const auto mesh = mesh_for(cd.sensor, options.sensitivity_spacing_pixels);
      const auto t0 = Clock::now();
      const forward::ForwardSolver solver(cd.sensor, mesh);
      const auto s = sensitivity::build_sensitivity(solver);
      info.sensitivity_seconds = seconds_since(t0);
      info.sensitivity_spacing_m = mesh.spacing_m;
      info.sensitivity_nodes = solver.mesh().node_count();
      cd.s = pipeline::masked_sensitivity(s);
      // Only when swept: it throws for a sensor with a non-positive row sum, which must not
      // stop a textbook-only study.
      if (std::any_of(settings.begin(), settings.end(), [](const MethodSetting& st) { return st.secant_rows(); }))
        cd.s_secant = pipeline::masked_sensitivity(s, pipeline::RowScaling::kSecant);
    }
    // FD data on the data mesh.
    report(base + 0.1 * span, sc.name + ": FD phantom solves");
    const auto data_mesh = mesh_for(cd.sensor, options.data_spacing_pixels);
    const forward::ForwardSolver data_solver(cd.sensor, data_mesh);
    {
      const auto t0 = Clock::now();
      cd.reference = fd_reference(data_solver, info.eps_low, info.eps_high);
      cd.c_clean = fd_capacitances_batch(data_solver, options.phantoms, info.eps_low, info.eps_high);
      info.data_seconds = seconds_since(t0);
      info.data_solves = np + 2;
      info.data_spacing_m = data_mesh.spacing_m;
      info.data_nodes = data_solver.mesh().node_count();
    }
    for (const auto& ph : options.phantoms) cd.truth.push_back(truth_masked(ph, grid));
    for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
      const double level = options.noise_levels[ni];
      const int r = level > 0 ? options.noise_realisations : 1;
      Eigen::MatrixXd c(cd.c_clean.rows(), static_cast<Eigen::Index>(np) * r);
      for (int j = 0; j < np; ++j)
        for (int k = 0; k < r; ++k) c.col(j * r + k) = cd.c_clean.col(j);
      const std::uint64_t seed = options.seed + 1000003ULL * (ci + 1) + 7919ULL * (ni + 1);
      c = add_noise(c, cd.reference.c_low, cd.reference.c_high, level, seed);
      cd.cn.push_back(normalised_capacitance(c, cd.reference.c_low, cd.reference.c_high));
      cd.realisations.push_back(r);
    }
    // Timing block: the noisiest level's frames, tiled.
    const Eigen::MatrixXd& timing_source = cd.cn.back();

    // Parameter sweeps.
    std::map<std::string, std::vector<double>> fps_cache;  // cost key -> frames/s per thread count
    const std::size_t first_point = result.points.size();
    for (std::size_t si = 0; si < settings.size(); ++si) {
      const MethodSetting& st = settings[si];
      report(base + span * (0.15 + 0.6 * static_cast<double>(si) / static_cast<double>(settings.size())),
             sc.name + ": " + st.label());
      const auto t0 = Clock::now();
      const rc::Reconstructor rec(cd.s_for(st), st.options());
      const double setup = seconds_since(t0);
      if (!st.secant_rows() && info.sigma_max == 0) {  // of the stored S (the cases table)
        info.sigma_max = rec.sigma_max();
        const auto& sv = rec.singular_values();
        info.sigma_min = sv[sv.size() - 1];
        info.condition_number = rec.condition_number();
      }
      // Frames per second depend on the method and (iterative ones) the update count only:
      // a product-form setting is still one compiled matrix, so it shares the textbook timing.
      const std::string key = rc::to_string(st.method) + (iterative(st.method) ? "/" + std::to_string(st.iterations) : "");
      auto it = fps_cache.find(key);
      if (it == fps_cache.end()) {
        // At least one 64-frame block per thread, so that every thread count has work.
        const int max_threads = *std::max_element(options.thread_counts.begin(), options.thread_counts.end());
        const int wanted = iterative(st.method) ? options.timing_frames / 2 : options.timing_frames;
        const int frames = std::max(wanted, 64 * max_threads);
        const Eigen::MatrixXd block = tile_columns(timing_source, frames);
        std::vector<double> fps;
        for (int threads : options.thread_counts) {
          auto o = st.options();
          o.threads = threads;
          const rc::Reconstructor timed(cd.s_for(st), o);
          fps.push_back(frames_per_second(timed, block, options.timing_seconds));
        }
        it = fps_cache.emplace(key, fps).first;
      }
      for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
        const Eigen::MatrixXd& cn = cd.cn[ni];
        const int r = cd.realisations[ni];
        Eigen::MatrixXd k;
        const auto sum = rec.reconstruct(cn, k);
        MethodPoint p;
        p.case_name = sc.name;
        p.noise = options.noise_levels[ni];
        p.setting = st;
        p.frames = static_cast<int>(cn.cols());
        p.frames_per_second = it->second;
        p.setup_seconds = setup;
        p.noise_gain = rec.noise_gain();
        p.iterations_mean = sum.iterations_mean;
        p.diverged = sum.diverged;
        p.out_of_range_pixels = (k.array() < 0.0).count() + (k.array() > 1.0).count();
        double se = 0, st_ = 0, sc_ = 0, sp = 0, sh = 0, emax = 0;
        int finite = 0;
        std::vector<PhantomPoint> per(static_cast<std::size_t>(np));
        for (int j = 0; j < np; ++j) {
          auto& pp = per[static_cast<std::size_t>(j)];
          pp.point = result.points.size();
          pp.phantom = labels[static_cast<std::size_t>(j)];
          for (int q = 0; q < r; ++q) {
            const auto m = measure_frame(k.col(j * r + q), cd.truth[static_cast<std::size_t>(j)], grid,
                                         info.packing_fraction, options.pdf_bin_width);
            pp.relative_error += m.relative_error / r;
            pp.truncated_error += m.truncated_error / r;
            pp.correlation += m.correlation / r;
            pp.mean_porosity_error += m.mean_porosity_error / r;
            pp.pdf_l1 += m.pdf_l1 / r;
            if (std::isfinite(m.relative_error)) {
              se += m.relative_error;
              st_ += m.truncated_error;
              sc_ += m.correlation;
              sp += m.mean_porosity_error;
              sh += m.pdf_l1;
              emax = std::max(emax, m.relative_error);
              ++finite;
            }
          }
        }
        const bool all_finite = finite == p.frames;
        p.relative_error = all_finite ? se / finite : kNaN;
        p.relative_error_max = all_finite ? emax : kNaN;
        p.truncated_error = all_finite ? st_ / finite : kNaN;
        p.correlation = all_finite ? sc_ / finite : kNaN;
        p.mean_porosity_error = all_finite ? sp / finite : kNaN;
        p.pdf_l1 = all_finite ? sh / finite : kNaN;
        result.points.push_back(p);
        result.phantom_points.insert(result.phantom_points.end(), per.begin(), per.end());
      }
    }
    // Pareto fronts per noise level (1-thread frames/s).
    for (double level : options.noise_levels) {
      std::vector<std::size_t> idx;
      std::vector<double> speed, error, truncated;
      for (std::size_t i = first_point; i < result.points.size(); ++i)
        if (result.points[i].noise == level) {
          idx.push_back(i);
          speed.push_back(result.points[i].frames_per_second.front());
          error.push_back(result.points[i].relative_error);
          truncated.push_back(result.points[i].truncated_error);
        }
      for (std::size_t f : pareto_front(speed, error)) result.points[idx[f]].pareto = true;
      for (std::size_t f : pareto_front(speed, truncated)) result.points[idx[f]].pareto_truncated = true;
    }

    // Discrepancy principle against the best fixed count (noise > 0, iterative methods),
    // textbook forms only (DiscrepancyPoint): product-form points are skipped.
    report(base + 0.78 * span, sc.name + ": discrepancy principle");
    if (options.discrepancy) {
      const int n_max = *std::max_element(options.iterations.begin(), options.iterations.end());
      for (auto method : options.methods) {
        if (method == rc::Method::kLbp || method == rc::Method::kTikhonov) continue;
        for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
          const double level = options.noise_levels[ni];
          if (level <= 0) continue;
          DiscrepancyPoint d;
          d.case_name = sc.name;
          d.noise = level;
          d.method = method;
          d.minimum_error = std::numeric_limits<double>::infinity();
          int last_n = 0;
          for (std::size_t i = first_point; i < result.points.size(); ++i) {
            const auto& p = result.points[i];
            if (p.noise != level || p.setting.method != method || p.setting.product_form) continue;
            if (method != rc::Method::kIlbp && p.setting.relaxation != options.semiconvergence_relaxation) continue;
            if (p.relative_error < d.minimum_error) {
              d.minimum_error = p.relative_error;
              d.optimal_iterations = p.setting.iterations;
            }
            if (p.setting.iterations >= last_n) {
              last_n = p.setting.iterations;
              d.final_error = p.relative_error;
            }
          }
          if (d.optimal_iterations == 0) continue;  // relaxation not in the sweep
          MethodSetting st;
          st.method = method;
          st.iterations = n_max;
          st.relaxation = options.semiconvergence_relaxation;
          st.ilbp_gain = options.ilbp_gain;
          auto o = st.options();
          o.stopping = rc::StoppingRule::kDiscrepancy;
          o.noise_level = level;
          o.discrepancy_tau = options.discrepancy_tau;
          const rc::Reconstructor rec(cd.s, o);
          Eigen::MatrixXd k;
          const auto sum = rec.reconstruct(cd.cn[ni], k);
          d.iterations_mean = sum.iterations_mean;
          d.iterations_min = sum.iterations_min;
          d.iterations_max = sum.iterations_max;
          const int r = cd.realisations[ni];
          double e = 0;
          for (Eigen::Index f = 0; f < k.cols(); ++f)
            e += measure_frame(k.col(f), cd.truth[static_cast<std::size_t>(f / r)], grid, info.packing_fraction,
                               options.pdf_bin_width)
                     .relative_error;
          d.error = e / static_cast<double>(k.cols());
          result.discrepancy.push_back(d);
        }
      }
    }

    // Figure 3.10 grid: truth and the most accurate setting of every family (textbook and
    // product forms are separate rows), first realisation.
    report(base + 0.82 * span, sc.name + ": image grid");
    for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
      const double level = options.noise_levels[ni];
      const int r = cd.realisations[ni];
      Eigen::MatrixXd first(cd.cn[ni].rows(), np);
      for (int j = 0; j < np; ++j) first.col(j) = cd.cn[ni].col(j * r);
      for (int j = 0; j < np; ++j) {
        GridPanel g;
        g.case_name = sc.name;
        g.noise = level;
        g.row = "truth";
        g.truth = true;
        g.phantom = labels[static_cast<std::size_t>(j)];
        g.image = truth_on_grid(options.phantoms[static_cast<std::size_t>(j)], grid);
        g.relative_error = 0;
        g.correlation = 1;
        result.grid.push_back(g);
      }
      for (const auto& family : setting_families) {
        const long b = result.best_point_of_family(sc.name, level, family);
        if (b < 0) continue;
        const MethodSetting st = result.points[static_cast<std::size_t>(b)].setting;
        const rc::Method method = st.method;
        const rc::Reconstructor rec(cd.s_for(st), st.options());
        Eigen::MatrixXd k;
        rec.reconstruct(first, k);
        for (int j = 0; j < np; ++j) {
          GridPanel g;
          g.case_name = sc.name;
          g.noise = level;
          g.row = st.label();
          g.method = method;
          g.phantom = labels[static_cast<std::size_t>(j)];
          g.image = Eigen::VectorXd::Constant(grid.pixel_count(), kNaN);
          const auto& px = grid.masked_pixels();
          for (int q = 0; q < grid.mask_count(); ++q) g.image[px[static_cast<std::size_t>(q)]] = k(q, j);
          const auto m = measure_frame(k.col(j), cd.truth[static_cast<std::size_t>(j)], grid, info.packing_fraction,
                                       options.pdf_bin_width);
          g.relative_error = m.relative_error;
          g.truncated_error = m.truncated_error;
          g.correlation = m.correlation;
          result.grid.push_back(g);
        }
      }
    }

    // Concentration models on noise-free reconstructions (concentration_method is any of
    // its settings, textbook or product form; the fallback may pick a product form too).
    if (options.concentration_study) {
      report(base + 0.86 * span, sc.name + ": concentration models");
      const auto method = options.concentration_method;
      const long b = result.best_point(sc.name, 0.0, &method);
      const long b_any = b >= 0 ? b : result.best_point(sc.name, options.noise_levels.front());
      if (b_any >= 0) {
        const MethodSetting st = result.points[static_cast<std::size_t>(b_any)].setting;
        const rc::Reconstructor rec(cd.s_for(st), st.options());
        struct Item {
          int phantom;
          std::string rule;
        };
        std::vector<Item> items;
        std::vector<Eigen::VectorXd> cols;
        // Sharp phantoms: the clean FD data already computed.
        for (int j = 0; j < np; ++j)
          if (options.phantoms[static_cast<std::size_t>(j)].two_phase()) {
            items.push_back({j, "sharp"});
            cols.push_back(cd.c_clean.col(j));
          }
        for (const auto& [rule, rule_name] : kMixingRuleNames) {
          std::vector<Phantom> partial;
          std::vector<int> which;
          for (int j = 0; j < np; ++j)
            if (!options.phantoms[static_cast<std::size_t>(j)].two_phase()) {
              partial.push_back(options.phantoms[static_cast<std::size_t>(j)]);
              which.push_back(j);
            }
          if (partial.empty()) break;
          const Eigen::MatrixXd c = fd_capacitances_batch(data_solver, partial, info.eps_low, info.eps_high, rule);
          info.data_solves += static_cast<long>(partial.size());
          for (std::size_t q = 0; q < partial.size(); ++q) {
            items.push_back({which[q], std::string(rule_name)});
            cols.push_back(c.col(static_cast<Eigen::Index>(q)));
          }
        }
        Eigen::MatrixXd c(cd.c_clean.rows(), static_cast<Eigen::Index>(cols.size()));
        for (std::size_t q = 0; q < cols.size(); ++q) c.col(static_cast<Eigen::Index>(q)) = cols[q];
        const Eigen::MatrixXd cn = normalised_capacitance(c, cd.reference.c_low, cd.reference.c_high);
        Eigen::MatrixXd k;
        rec.reconstruct(cn, k);
        const double km1 = (info.eps_high - info.eps_low) / info.eps_low;
        for (const auto& [model, model_name] : concentration::kConcentrationModelNames) {
          concentration::ConcentrationOptions co;
          co.model = model;
          co.packing_fraction = info.packing_fraction;
          co.k_high = info.eps_high;
          co.k_low = info.eps_low;
          co.range_policy = concentration::RangePolicy::kExtrapolate;
          // Keep the pole -1/g of the inverse outside the extrapolation range (g L <= 1/2).
          const double g = concentration::moebius_parameter(model, km1);
          co.extrapolation_limit = g > 1.0 ? 0.5 / g : 0.5;
          const concentration::ConcentrationConverter conv(co);
          for (std::size_t q = 0; q < items.size(); ++q) {
            Eigen::MatrixXd por = k.col(static_cast<Eigen::Index>(q));
            const auto s = conv.convert(por, concentration::ConcentrationQuantity::kPorosity);
            const Eigen::ArrayXd truth = 1.0 - info.packing_fraction * cd.truth[static_cast<std::size_t>(items[q].phantom)].array();
            ConcentrationPoint cp;
            cp.case_name = sc.name;
            cp.phantom = labels[static_cast<std::size_t>(items[q].phantom)];
            cp.data_rule = items[q].rule;
            cp.model = model;
            cp.mean_porosity_error = por.mean() - truth.mean();
            cp.rms_porosity_error = std::sqrt((por.col(0).array() - truth).square().mean());
            cp.out_of_range = s.clamped();
            result.concentration.push_back(cp);
          }
        }
      }
    }
    result.cases.push_back(info);
  }

  // Linear model against the full solver, one sweep per distinct sensor file. Textbook S
  // only (validate() refuses a product-form linear_setting): the sweep rescales the
  // stored rows per contrast, which is the model being tested.
  std::vector<std::string> files;
  for (const auto& c : options.cases)
    if (std::find(files.begin(), files.end(), c.sensor_file) == files.end()) files.push_back(c.sensor_file);
  for (std::size_t fi = 0; fi < files.size() && !options.linear_contrasts.empty(); ++fi) {
    const auto sensor = geometry::load_sensor(files[fi]);
    report(0.85 + 0.15 * static_cast<double>(fi) / static_cast<double>(files.size()), sensor.name + ": linear model sweep");
    const geometry::PixelGrid grid(sensor);
    const forward::ForwardSolver solver(sensor, mesh_for(sensor, options.linear_spacing_pixels));
    const auto s_ref = sensitivity::build_sensitivity(solver);
    const Eigen::MatrixXd s_fixed = pipeline::masked_sensitivity(s_ref);
    // Normalisation of row m is (eps_f - eps_e) / (C_f,m - C_e,m) (sensitivity_matrix.hpp): a row scale.
    const double eps_e = sensor.empty_permittivity;
    const Eigen::ArrayXd ref_scale = (sensor.full_permittivity() - eps_e) / (s_ref.pair_full - s_ref.pair_empty).array();
    Eigen::MatrixXd truth(grid.mask_count(), np);
    for (int j = 0; j < np; ++j) truth.col(j) = truth_masked(options.phantoms[static_cast<std::size_t>(j)], grid);
    for (double contrast : options.linear_contrasts) {
      const double eps_h = contrast * eps_e;
      const auto ref = fd_reference(solver, eps_e, eps_h);
      const Eigen::MatrixXd c = fd_capacitances_batch(solver, options.phantoms, eps_e, eps_h);
      const Eigen::MatrixXd cn_fd = normalised_capacitance(c, ref.c_low, ref.c_high);
      const Eigen::ArrayXd scale = (eps_h - eps_e) / (ref.c_high - ref.c_low).array();
      const Eigen::MatrixXd s_own = ((scale / ref_scale).matrix().asDiagonal() * s_fixed);
      const Eigen::MatrixXd cn_lin = s_own * truth;
      const Eigen::MatrixXd cn_fixed = s_fixed * truth;
      const rc::Reconstructor rec(s_own, options.linear_setting.options());
      Eigen::MatrixXd k_fd, k_lin;
      rec.reconstruct(cn_fd, k_fd);
      rec.reconstruct(cn_lin, k_lin);
      for (int j = 0; j < np; ++j) {
        LinearityPoint lp;
        lp.sensor_name = sensor.name;
        lp.contrast = contrast;
        lp.phantom = labels[static_cast<std::size_t>(j)];
        const Eigen::VectorXd d = cn_lin.col(j) - cn_fd.col(j);
        lp.rms_error = std::sqrt(d.squaredNorm() / static_cast<double>(d.size()));
        lp.max_error = d.cwiseAbs().maxCoeff();
        const Eigen::VectorXd df = cn_fixed.col(j) - cn_fd.col(j);
        lp.rms_error_fixed = std::sqrt(df.squaredNorm() / static_cast<double>(df.size()));
        lp.image_error_fd = compare_images(k_fd.col(j), truth.col(j), grid).relative_error;
        lp.image_error_linear = compare_images(k_lin.col(j), truth.col(j), grid).relative_error;
        result.linearity.push_back(lp);
      }
    }
  }
  report(1.0, "done");
  result.total_seconds = seconds_since(t_start);
  return result;
}

}  // namespace ect::sim
