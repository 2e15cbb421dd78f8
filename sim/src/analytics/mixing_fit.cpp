#include "ect/sim/analytics/mixing_fit.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "ect/core/error.hpp"

namespace ect::sim::analytics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Model values with parameters p: exponential (A, gamma), oscillator (A, gamma, omega),
// Gompertz (b, c).
double model_value(FitModel m, const Eigen::VectorXd& p, double t) {
  switch (m) {
    case FitModel::kDampedExponential:
      return 1.0 - p[0] * std::exp(-p[1] * t);
    case FitModel::kDampedOscillator:
      return 1.0 - p[0] * std::exp(-p[1] * t) * std::cos(p[2] * t);
    case FitModel::kGompertz:
      return std::exp(p[0] * std::exp(-p[1] * t));
  }
  return kNaN;
}

// Analytic Jacobian row.
void jacobian_row(FitModel m, const Eigen::VectorXd& p, double t, Eigen::MatrixXd& j, long i) {
  auto row = j.row(i);
  switch (m) {
    case FitModel::kDampedExponential: {
      const double e = std::exp(-p[1] * t);
      row[0] = -e;
      row[1] = p[0] * t * e;
      break;
    }
    case FitModel::kDampedOscillator: {
      const double e = std::exp(-p[1] * t), c = std::cos(p[2] * t), s = std::sin(p[2] * t);
      row[0] = -e * c;
      row[1] = p[0] * t * e * c;
      row[2] = p[0] * e * t * s;
      break;
    }
    case FitModel::kGompertz: {
      const double e = std::exp(-p[1] * t);
      const double v = std::exp(p[0] * e);
      row[0] = v * e;
      row[1] = v * p[0] * e * (-t);
      break;
    }
  }
}

double sse(FitModel m, const Eigen::VectorXd& p, std::span<const double> t, std::span<const double> y) {
  double s = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double r = y[i] - model_value(m, p, t[i]);
    s += r * r;
  }
  return std::isfinite(s) ? s : std::numeric_limits<double>::infinity();
}

// Levenberg-Marquardt from p; returns iterations.
int levenberg_marquardt(FitModel m, Eigen::VectorXd& p, std::span<const double> t, std::span<const double> y) {
  const long n = static_cast<long>(t.size());
  const long k = p.size();
  double lambda = 1e-3;
  double cost = sse(m, p, t, y);
  Eigen::MatrixXd j(n, k);
  Eigen::VectorXd r(n);
  int it = 0;
  for (; it < 200; ++it) {
    for (long i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      r[i] = y[u] - model_value(m, p, t[u]);
      jacobian_row(m, p, t[u], j, i);
    }
    const Eigen::MatrixXd jtj = j.transpose() * j;
    const Eigen::VectorXd jtr = j.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 30; ++tries) {
      Eigen::MatrixXd a = jtj;
      for (long d = 0; d < k; ++d) a(d, d) += lambda * std::max(jtj(d, d), 1e-12);
      const Eigen::VectorXd step = a.ldlt().solve(jtr);
      const Eigen::VectorXd trial = p + step;
      const double c = sse(m, trial, t, y);
      if (c < cost) {
        const double rel = (cost - c) / std::max(cost, 1e-300);
        p = trial;
        cost = c;
        lambda = std::max(lambda / 3.0, 1e-12);
        improved = true;
        if (rel < 1e-15 || step.norm() < 1e-14 * (1.0 + p.norm())) return it + 1;
        break;
      }
      lambda *= 4.0;
    }
    if (!improved) break;
  }
  return it;
}

// Least-squares line y = a + s t: (a, s).
std::pair<double, double> line_fit(const std::vector<double>& t, const std::vector<double>& y) {
  const double n = static_cast<double>(t.size());
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t i = 0; i < t.size(); ++i) st += t[i], sy += y[i], stt += t[i] * t[i], sty += t[i] * y[i];
  const double den = n * stt - st * st;
  if (!(std::abs(den) > 0.0)) return {sy / n, 0.0};
  const double s = (n * sty - st * sy) / den;
  return {(sy - s * st) / n, s};
}
}  // namespace

double t95_exponential(double amplitude, double gamma) {
  if (!(gamma > 0.0) || !(amplitude > 0.0)) return kNaN;
  return -std::log(0.05 / amplitude) / gamma;
}

double t95_gompertz(double b, double c) {
  if (!(c > 0.0) || !(b < 0.0)) return kNaN;
  return std::log(std::log(0.95) / b) / (-c);
}

double evaluate(const MixingFit& f, double t) {
  Eigen::VectorXd p;
  if (f.model == FitModel::kGompertz)
    p = Eigen::Vector2d(f.b, f.c);
  else if (f.model == FitModel::kDampedOscillator)
    p = Eigen::Vector3d(f.amplitude, f.gamma, f.omega);
  else
    p = Eigen::Vector2d(f.amplitude, f.gamma);
  return model_value(f.model, p, t);
}

MixingFit fit_mixing(std::span<const double> t, std::span<const double> m, FitModel model) {
  const std::string at = "mixing fit (" + to_string(model) + ")";
  const std::size_t need = model == FitModel::kDampedOscillator ? 4 : 3;
  if (t.size() != m.size())
    throw DataError(at + ": " + std::to_string(t.size()) + " times but " + std::to_string(m.size()) + " values");
  if (t.size() < need)
    throw DataError(at + ": " + std::to_string(t.size()) + " points, needs >= " + std::to_string(need));
  for (std::size_t i = 0; i < t.size(); ++i)
    if (!std::isfinite(t[i]) || !std::isfinite(m[i]))
      throw DataError(at + ": point " + std::to_string(i) + " is not finite");
  const double t_span = std::max(t.back() - t.front(), 1e-12);
  MixingFit f;
  f.model = model;
  f.points = static_cast<long>(t.size());
  // Start values by linearisation.
  std::vector<double> lt, ly;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (model == FitModel::kGompertz) {
      if (m[i] > 0.0 && m[i] < 1.0) lt.push_back(t[i]), ly.push_back(std::log(-std::log(m[i])));
    } else if (m[i] < 1.0) {
      lt.push_back(t[i]), ly.push_back(std::log(1.0 - m[i]));
    }
  }
  double p0 = model == FitModel::kGompertz ? -3.0 : 1.0, p1 = 3.0 / t_span;
  if (lt.size() >= 2) {
    const auto [a, s] = line_fit(lt, ly);
    p0 = model == FitModel::kGompertz ? -std::exp(a) : std::exp(a);
    if (-s > 0.0) p1 = -s;
  }
  Eigen::VectorXd p;
  if (model == FitModel::kDampedOscillator) {
    Eigen::VectorXd e = Eigen::Vector2d(p0, p1);
    levenberg_marquardt(FitModel::kDampedExponential, e, t, m);
    double dt_min = t_span;
    for (std::size_t i = 1; i < t.size(); ++i) dt_min = std::min(dt_min, t[i] - t[i - 1]);
    const double w_max = std::numbers::pi / std::max(dt_min, 1e-12);
    double best = std::numeric_limits<double>::infinity();
    const int grid = 48;
    for (int g = 0; g <= grid; ++g) {
      Eigen::VectorXd q = Eigen::Vector3d(e[0], e[1], w_max * g / grid);
      const int iters = levenberg_marquardt(model, q, t, m);
      const double c = sse(model, q, t, m);
      if (c < best) best = c, p = q, f.iterations = iters;
    }
    if (p[2] < 0.0) p[2] = -p[2];  // cos is even
  } else {
    p = Eigen::Vector2d(p0, p1);
    f.iterations = levenberg_marquardt(model, p, t, m);
  }
  if (model == FitModel::kGompertz) {
    f.b = p[0], f.c = p[1];
    f.t95_s = t95_gompertz(f.b, f.c);
  } else {
    f.amplitude = p[0], f.gamma = p[1];
    if (model == FitModel::kDampedOscillator) f.omega = p[2];
    f.t95_s = t95_exponential(f.amplitude, f.gamma);
  }
  f.rms = std::sqrt(sse(model, p, t, m) / static_cast<double>(t.size()));
  return f;
}

}  // namespace ect::sim::analytics
