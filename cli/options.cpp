#include "options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace ect::cli {

std::string number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string list_text(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ",") + s;
  return out;
}

namespace {
// The value of a numeric option as text, or nullopt if it is not a number.
std::optional<double> number_of(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

// A bound as written: integers in full (1000000, not 1e+06).
std::string bound_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  return number_text(v);
}

std::string with_unit(double v, const std::string& unit) { return bound_text(v) + (unit.empty() ? "" : " " + unit); }

// A check of one value: `ok` judges the number, `bound` is the text after "must be".
CLI::Option* number_check(CLI::Option* o, std::function<bool(double)> ok, std::string bound) {
  const std::string name = o->get_name();
  o->check(CLI::Validator(
      [name, ok, bound](std::string& s) -> std::string {
        const auto v = number_of(s);
        if (!v) return name + " '" + s + "' is not a number";
        if (std::isnan(*v) || !ok(*v)) return name + " " + s + " must be " + bound;
        return "";
      },
      bound));
  return o;
}
}  // namespace

CLI::Option* one_of(CLI::Option* o, const std::vector<std::string>& names) {
  const std::string name = o->get_name();
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : "|") + n;
  o->check(CLI::Validator(
      [name, names, list](std::string& s) -> std::string {
        for (const auto& n : names)
          if (n == s) return "";
        return name + " '" + s + "' is not one of " + list;
      },
      "{" + list + "}"));
  return o;
}

CLI::Option* above(CLI::Option* o, double lo, const std::string& unit) {
  return number_check(o, [lo](double v) { return v > lo; }, "> " + with_unit(lo, unit));
}

CLI::Option* at_least(CLI::Option* o, double lo, const std::string& unit) {
  return number_check(o, [lo](double v) { return v >= lo; }, ">= " + with_unit(lo, unit));
}

CLI::Option* within(CLI::Option* o, double lo, double hi, const std::string& unit, bool open_high) {
  return number_check(
      o, [lo, hi, open_high](double v) { return v >= lo && (open_high ? v < hi : v <= hi); },
      "in [" + bound_text(lo) + ", " + bound_text(hi) + (open_high ? ")" : "]") + (unit.empty() ? "" : " " + unit));
}

CLI::Option* odd_positive(CLI::Option* o) {
  return number_check(
      o, [](double v) { return v >= 1 && v == std::floor(v) && std::fmod(v, 2.0) == 1.0; }, "an odd integer >= 1");
}

std::string parse_error_text(const CLI::ParseError& e) {
  std::string msg = e.what();
  const auto colon = msg.find(": ");
  if (colon != std::string::npos && colon > 0) {
    const std::string name = msg.substr(0, colon);
    if (msg.compare(colon + 2, name.size() + 1, name + " ") == 0) msg = msg.substr(colon + 2);
  }
  return msg;
}

std::string to_string(BindingKind k) {
  switch (k) {
    case BindingKind::kValue: return "value";
    case BindingKind::kFlag: return "flag";
    case BindingKind::kFlagOff: return "flag-off";
  }
  return "?";
}

std::vector<Binding>& bindings() {
  static std::vector<Binding> all;
  return all;
}

const Binding* find_binding(const CLI::Option* option) {
  for (const auto& b : bindings())
    if (b.option == option) return &b;
  return nullptr;
}

CLI::Option* Binder::record(CLI::Option* o, const std::string& field_name, std::string text, double unit,
                            BindingKind kind) {
  if (kind == BindingKind::kValue) o->default_str(text);  // what --help shows
  bindings().push_back({command_, o, type_ + "." + field_name, std::move(text), unit, kind});
  return o;
}

CLI::Option* Binder::scaled(const std::string& names, double& field, double unit, const std::string& field_name,
                            const std::string& help) {
  CLI::Option* o = command_->add_option_function<double>(
      names, [&field, unit](double v) { field = v * unit; }, help);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", field / unit);  // 2.3, not 2.2999999999999998
  return record(o, field_name, buf, unit, BindingKind::kValue);
}

CLI::Option* Binder::scaled_list(const std::string& names, std::vector<double>& field, double unit,
                                 const std::string& field_name, const std::string& help) {
  CLI::Option* o = command_->add_option_function<std::vector<double>>(
      names,
      [&field, unit](const std::vector<double>& v) {
        field.clear();
        for (double x : v) field.push_back(x * unit);
      },
      help);
  o->delimiter(',');
  std::vector<std::string> items;
  for (double x : field) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12g", x / unit);
    items.push_back(buf);
  }
  return record(o, field_name, list_text(items), unit, BindingKind::kValue);
}

CLI::Option* Binder::optional(const std::string& names, std::optional<double>& field, const std::string& field_name,
                              const std::string& help) {
  CLI::Option* o = command_->add_option_function<double>(names, [&field](double v) { field = v; }, help);
  return record(o, field_name, field ? number_text(*field) : std::string(), 1.0, BindingKind::kValue);
}

CLI::Option* Binder::flag(const std::string& names, bool& field, const std::string& field_name,
                          const std::string& help) {
  CLI::Option* o = command_->add_flag_callback(names, [&field] { field = true; }, help);
  return record(o, field_name, default_text(field), 1.0, BindingKind::kFlag);
}

CLI::Option* Binder::flag_off(const std::string& names, bool& field, const std::string& field_name,
                              const std::string& help) {
  CLI::Option* o = command_->add_flag_callback(names, [&field] { field = false; }, help);
  return record(o, field_name, default_text(field), 1.0, BindingKind::kFlagOff);
}

void bind_preparation(Binder& b, const std::string& prefix, pipeline::RunPreparationOptions& o) {
  positive(b.value("--threshold", o.validation.threshold, prefix + "validation.threshold",
          "Drift check: largest allowed change of the packed bed between start and end (normalised units)"));
  b.choice("--criterion", o.validation.criterion, calibration::kValidationCriterionNames,
           prefix + "validation.criterion", "Drift-check criterion: plane-mean (thesis) | pair-max");
  odd_positive(b.value("--median", o.median_window, prefix + "median_window",
          "Temporal median over N frames before the drift check and imaging (odd; 1 = off; thesis: 5)"));
  b.choice("--median-mode", o.median_mode, calibration::kMedianModeNames, prefix + "median_mode",
           "decimate (100 -> 20 Hz for N = 5) | sliding");
  within(b.value("--packing", o.packing_fraction, prefix + "packing_fraction",
                 "Packing solids fraction alpha (0 = from the sensor file)"),
         0.0, 1.0);
  positive(b.value("--start-offset-limit", o.validation.start_offset_limit, prefix + "validation.start_offset_limit",
          "Calibration check: largest |packed-start bed - 1| of any pair, normalised with the calibration as given "
          "(a stuck channel, another sensor's calibration; inf = not judged)"));
  positive(b.value("--saturation-span", o.saturation.span_margin, prefix + "saturation.span_margin",
          "Saturated: a pair reading this many calibration spans (C_H - C_L) below C_L or above C_H "
          "(normalised outside [-k, 1+k]; inf = off)"));
  b.scaled("--saturation-low-pf", o.saturation.low_f, 1e-12, prefix + "saturation.low_f",
           "Saturated: a reading at or below this [pF] (the instrument's range; -inf = none)");
  b.scaled("--saturation-high-pf", o.saturation.high_f, 1e-12, prefix + "saturation.high_f",
           "Saturated: a reading at or above this [pF] (the instrument's range; inf = none)");
}

namespace {
void describe(const CLI::App& app, const std::string& path, nlohmann::json& out) {
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string sub_path = path.empty() ? sub->get_name() : path + " " + sub->get_name();
    nlohmann::json c;
    c["command"] = sub_path;
    c["options"] = nlohmann::json::array();
    for (const CLI::Option* o : sub->get_options()) {
      if (o == sub->get_help_ptr() || o == sub->get_help_all_ptr()) continue;
      nlohmann::json j;
      j["name"] = o->get_name();
      j["positional"] = !o->nonpositional();
      j["required"] = o->get_required();
      j["flag"] = o->get_type_size() == 0;
      j["default"] = o->get_default_str();
      if (const Binding* b = find_binding(o)) {
        j["field"] = b->field;
        j["field_default"] = b->default_text;
        j["unit"] = b->unit;
        j["kind"] = to_string(b->kind);
      }
      c["options"].push_back(std::move(j));
    }
    out.push_back(std::move(c));
    describe(*sub, sub_path, out);
  }
}
}  // namespace

std::string options_json(const CLI::App& app) {
  nlohmann::json commands = nlohmann::json::array();
  describe(app, "", commands);
  return commands.dump(1);
}

}  // namespace ect::cli
