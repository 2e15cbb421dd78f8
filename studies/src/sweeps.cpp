// Parameter sweeps of one case: reconstruction of every frame with every setting,
// frame measures, timing and the Pareto fronts (study_internal.hpp).
#include <algorithm>
#include <cmath>
#include <map>

#include "ect/metrics/metrics.hpp"
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace rc = reconstruct;
namespace {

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

}  // namespace

FrameMeasures measure_frame(const Eigen::VectorXd& k, const Eigen::VectorXd& truth, double alpha, double bin_width) {
  FrameMeasures out;
  if (!k.allFinite()) return out;
  out.relative_error = metrics::relative_image_error(k, truth);
  out.correlation = metrics::correlation(k, truth);
  out.truncated_error = metrics::relative_image_error(k.cwiseMax(0.0).cwiseMin(1.0), truth);
  // Parallel model (X = K_EN), values outside [0, 1] kept: the porosity the image implies.
  const Eigen::VectorXd por_k = (1.0 - alpha * k.array()).matrix();
  const Eigen::VectorXd por_t = (1.0 - alpha * truth.array()).matrix();
  out.mean_porosity_error = std::abs(por_k.mean() - por_t.mean());
  const auto pdfs = metrics::sample_pdfs(por_k, por_t, bin_width);
  out.pdf_l1 = metrics::pdf_l1(pdfs.p, pdfs.q);
  return out;
}

void sweep_case(const StudyOptions& options, const std::vector<MethodSetting>& settings, CaseData& cd,
                StudyResult& result, const StageReport& report) {
  CaseInfo& info = cd.info;
  const auto labels = phantom_labels(options.phantoms);
  const int np = static_cast<int>(options.phantoms.size());
  // Timing block: the noisiest level's frames, tiled.
  const Eigen::MatrixXd& timing_source = cd.cn.back();

  // Parameter sweeps.
  std::map<std::string, std::vector<double>> fps_cache;  // cost key -> frames/s per thread count
  const std::size_t first_point = result.points.size();
  for (std::size_t si = 0; si < settings.size(); ++si) {
    const MethodSetting& st = settings[si];
    report(0.15 + 0.6 * static_cast<double>(si) / static_cast<double>(settings.size()), info.name + ": " + st.label());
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
      p.case_name = info.name;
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
          const auto m = measure_frame(k.col(j * r + q), cd.truth[static_cast<std::size_t>(j)], info.packing_fraction,
                                       options.pdf_bin_width);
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
}

}  // namespace ect::studies::internal
