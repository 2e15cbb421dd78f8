#include "ect/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ect/core/error.hpp"

namespace ect::metrics {
namespace {

constexpr double kUnitMassTolerance = 1e-9;
constexpr long long kMaxSampleBins = 10'000'000;

void check_pair(const char* where, const Eigen::VectorXd& a, const Eigen::VectorXd& b, const char* what) {
  if (a.size() != b.size())
    throw DataError(std::string(where) + ": the " + what + "s have " + std::to_string(a.size()) + " and " +
                    std::to_string(b.size()) + " values (must be equal)");
  if (a.size() == 0) throw DataError(std::string(where) + ": empty " + what + "s");
}

void check_finite(const char* where, const Eigen::VectorXd& v, const char* name) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw DataError(std::string(where) + ": " + name + "[" + std::to_string(i) + "] = " + detail::to_text(v[i]) +
                      " is not finite");
}

void check_masses(const char* where, const Eigen::VectorXd& p, const Eigen::VectorXd& q, bool normalised) {
  check_pair(where, p, q, "PDF");
  for (const auto* v : {&p, &q}) {
    const char* name = v == &p ? "p" : "q";
    check_finite(where, *v, name);
    double sum = 0.0;
    for (Eigen::Index i = 0; i < v->size(); ++i) {
      if ((*v)[i] < 0.0)
        throw DataError(std::string(where) + ": " + name + "[" + std::to_string(i) + "] = " +
                        detail::to_text((*v)[i]) + " violates mass >= 0");
      sum += (*v)[i];
    }
    if (normalised && std::abs(sum - 1.0) > kUnitMassTolerance)
      throw DataError(std::string(where) + ": sum of " + name + " = " + detail::to_text(sum) +
                      " violates a normalised PDF (sum of masses 1 within 1e-9)");
  }
}

}  // namespace

double relative_image_error(const Eigen::VectorXd& image, const Eigen::VectorXd& truth) {
  const char* where = "relative_image_error";
  check_pair(where, image, truth, "image");
  check_finite(where, image, "image");
  check_finite(where, truth, "truth");
  const double mean = truth.mean();
  const double spread = (truth.array() - mean).matrix().norm();
  if (!(spread > 0.0)) throw DataError("relative_image_error: the truth is constant (||T - mean T|| = 0): undefined");
  return (image - truth).norm() / spread;
}

double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const char* where = "correlation";
  check_pair(where, a, b, "image");
  check_finite(where, a, "a");
  check_finite(where, b, "b");
  const Eigen::ArrayXd da = a.array() - a.mean(), db = b.array() - b.mean();
  const double denominator = std::sqrt(da.square().sum() * db.square().sum());
  if (!(denominator > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return (da * db).sum() / denominator;
}

double pdf_l1(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  check_masses("pdf_l1", p, q, false);
  // Plain ascending sum (no vectorised reduction): callers that sum bin by bin get the
  // same bits.
  double d = 0.0;
  for (Eigen::Index k = 0; k < p.size(); ++k) d += std::abs(p[k] - q[k]);
  return d;
}

double pdf_hellinger(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  check_masses("pdf_hellinger", p, q, true);
  double s = 0.0;
  for (Eigen::Index k = 0; k < p.size(); ++k) {
    const double d = std::sqrt(p[k]) - std::sqrt(q[k]);
    s += d * d;
  }
  // Rounding of the unit masses can lift the sum a hair above 2 for disjoint PDFs.
  return std::min(1.0, std::sqrt(0.5 * s));
}

double pdf_wasserstein1(const Eigen::VectorXd& p, const Eigen::VectorXd& q, double bin_width) {
  require(std::isfinite(bin_width) && bin_width > 0, "pdf_wasserstein1", "bin_width", bin_width, "finite and > 0");
  check_masses("pdf_wasserstein1", p, q, true);
  // The last cumulative difference is 1 - 1 (up to rounding) and spans no distance.
  double cp = 0.0, cq = 0.0, d = 0.0;
  for (Eigen::Index k = 0; k + 1 < p.size(); ++k) {
    cp += p[k];
    cq += q[k];
    d += std::abs(cp - cq);
  }
  return d * bin_width;
}

SamplePdfs sample_pdfs(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double bin_width) {
  require(std::isfinite(bin_width) && bin_width > 0, "sample_pdfs", "bin_width", bin_width, "finite and > 0");
  auto bin_of = [&](double v) { return std::floor(v / bin_width); };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto scan = [&](const Eigen::VectorXd& v) {
    long n = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (std::isfinite(v[i])) {
        const double k = bin_of(v[i]);
        lo = std::min(lo, k);
        hi = std::max(hi, k);
        ++n;
      }
    return n;
  };
  const long na = scan(a), nb = scan(b);
  if (na == 0 || nb == 0)
    throw DataError(std::string("sample_pdfs: sample ") + (na == 0 ? "a" : "b") + " has no finite value");
  if (hi - lo + 1 > static_cast<double>(kMaxSampleBins))
    throw DataError("sample_pdfs: the samples span bins " + detail::to_text(lo) + " to " + detail::to_text(hi) +
                    " of width " + detail::to_text(bin_width) + " (more than 10^7 bins)");
  SamplePdfs out;
  out.bin_width = bin_width;
  out.first_bin = static_cast<long long>(lo);
  const auto bins = static_cast<Eigen::Index>(hi - lo) + 1;
  out.p = Eigen::VectorXd::Zero(bins);
  out.q = Eigen::VectorXd::Zero(bins);
  auto fill = [&](const Eigen::VectorXd& v, long n, Eigen::VectorXd& mass) {
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (std::isfinite(v[i])) mass[static_cast<Eigen::Index>(bin_of(v[i]) - lo)] += 1.0;
    mass /= static_cast<double>(n);
  };
  fill(a, na, out.p);
  fill(b, nb, out.q);
  return out;
}

}  // namespace ect::metrics
