// Method settings of the study: labels, reconstruction options, the product default
// and the sweep grid (method_study.hpp).
#include <algorithm>

#include "ect/core/error.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/studies/method_study.hpp"
#include "study_internal.hpp"

namespace ect::studies {
namespace rc = reconstruct;

namespace internal {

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

namespace {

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

}  // namespace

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

}  // namespace internal

using internal::has_product_form;

namespace {
std::string number(double v) { return detail::to_text(v); }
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

std::vector<MethodSetting> study_settings(const StudyOptions& options) {
  options.validate();
  return internal::build_settings(options);
}

}  // namespace ect::studies
