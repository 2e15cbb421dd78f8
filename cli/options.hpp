#pragma once
// Binding of command-line options to fields of the library's Options structs, so that
// a default is typed once (in the library) and `--help` shows it. A command default-
// constructs the library Options and binds each option to a field; the option's shown
// default is the field's value at binding time. Every binding is recorded (command,
// option, field name, default); `ect --options-json` prints them together with every
// other option of every subcommand (a walk of the CLI11 App tree), and
// tests/cli/test_cli_defaults.cpp compares each bound default with the library's and
// requires every unbound option to be in its explicit list of CLI-only options.
//
// Values are checked as they are parsed: a choice must be one of the names of the library's
// enum table (shown in --help), and a bounded number must lie in its range (positive(),
// at_least(), within() below). Either failure is a usage error (exit code 2), reported in the
// option's own name and unit ("--spacing-mm -1 must be > 0 mm"); the library's Options still
// validate themselves (exit code 1) for what only they can judge.
#include <CLI/CLI.hpp>
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "ect/pipeline/reconstruct_run.hpp"

namespace ect::cli {

// Text of a default: numbers in the shortest form that reads back to the same value
// (0.05, 2.3, 1e-05), bool as true/false, lists comma separated.
std::string number_text(double v);
std::string list_text(const std::vector<std::string>& v);
template <class T>
std::string default_text(const T& v) {
  if constexpr (std::is_same_v<T, bool>)
    return v ? "true" : "false";
  else if constexpr (std::is_integral_v<T>)
    return std::to_string(v);
  else if constexpr (std::is_floating_point_v<T>)
    return number_text(static_cast<double>(v));
  else if constexpr (std::is_same_v<T, std::string>)
    return v;
  else if constexpr (std::is_same_v<T, std::vector<std::string>>)
    return list_text(v);
  else {
    std::vector<std::string> items;  // a list of numbers
    for (const auto& x : v) items.push_back(default_text(x));
    return list_text(items);
  }
}

// Checks made while parsing (usage errors, exit code 2). The message names the option, the
// value as given and the bound in the option's unit: "--spacing-mm -1 must be > 0 mm".
// `unit` is the option's unit as written after a number ("mm", "bar", "" for none).
// The value must be one of `names` (shown in --help as {a|b|c}).
CLI::Option* one_of(CLI::Option* o, const std::vector<std::string>& names);
// > lo
CLI::Option* above(CLI::Option* o, double lo, const std::string& unit = "");
// > 0
inline CLI::Option* positive(CLI::Option* o, const std::string& unit = "") { return above(o, 0.0, unit); }
// >= lo
CLI::Option* at_least(CLI::Option* o, double lo, const std::string& unit = "");
// lo <= value <= hi; with `open_high`, value < hi.
CLI::Option* within(CLI::Option* o, double lo, double hi, const std::string& unit = "", bool open_high = false);
// An odd integer >= 1 (median windows).
CLI::Option* odd_positive(CLI::Option* o);
// The message main() prints for a parse error: CLI11 prefixes a check's message with the
// option's name ("--x: --x 2 must be ..."); the repetition is dropped.
std::string parse_error_text(const CLI::ParseError& e);

enum class BindingKind {
  kValue,    // --name VALUE sets the field
  kFlag,     // --name sets a field whose library default is false to true
  kFlagOff,  // --name sets a field whose library default is true to false (e.g. --no-drift-correction)
};
std::string to_string(BindingKind k);

struct Binding {
  const CLI::App* command = nullptr;
  const CLI::Option* option = nullptr;
  std::string field;         // e.g. "pipeline::ReconstructRunOptions.reconstruction.iterations"
  std::string default_text;  // the field's value when bound, in the option's units
  double unit = 1.0;         // field value = option value * unit (e.g. 1e5: bar -> Pa)
  BindingKind kind = BindingKind::kValue;
};
// Every binding made so far, in binding order.
std::vector<Binding>& bindings();
// The binding of `option`, or null for a CLI-only option (file paths, --json, ...).
const Binding* find_binding(const CLI::Option* option);

// Binds options of one subcommand to the fields of one Options struct. `type` names the
// struct ("pipeline::ReconstructRunOptions"); field names are given relative to it.
class Binder {
 public:
  Binder(CLI::App* command, std::string type) : command_(command), type_(std::move(type)) {}

  // Numbers, strings and lists of them, stored directly in the field.
  template <class T>
  CLI::Option* value(const std::string& names, T& field, const std::string& field_name, const std::string& help) {
    CLI::Option* o = command_->add_option(names, field, help);
    return record(o, field_name, default_text(field), 1.0, BindingKind::kValue);
  }

  // A number given in other units: field = option value * unit (1e-3 for mm -> m);
  // the default shown is field / unit to 12 significant digits.
  CLI::Option* scaled(const std::string& names, double& field, double unit, const std::string& field_name,
                      const std::string& help);
  // A list of numbers in other units (comma separated or repeated): each field entry =
  // option value * unit (1e5: bar -> Pa); the default shown is each entry / unit.
  CLI::Option* scaled_list(const std::string& names, std::vector<double>& field, double unit,
                           const std::string& field_name, const std::string& help);

  // An enum with its library name table (ect/core/enum_names.hpp): the option takes one of
  // the table's names (listed in --help; any other is a usage error) and sets the field.
  template <class E, std::size_t N>
  CLI::Option* choice(const std::string& names, E& field, const std::array<std::pair<E, std::string_view>, N>& table,
                      const std::string& field_name, const std::string& help) {
    std::vector<std::string> allowed;
    for (const auto& [e, name] : table) allowed.emplace_back(name);
    CLI::Option* o = command_->add_option_function<std::string>(
        names,
        [&field, &table](const std::string& s) {
          for (const auto& [e, name] : table)
            if (name == s) field = e;
        },
        help);
    o->type_name("TEXT");
    one_of(o, allowed);
    return record(o, field_name, to_string(field), 1.0, BindingKind::kValue);
  }

  // Any other field type, with its own parser and printer.
  template <class T>
  CLI::Option* custom(const std::string& names, T& field, std::function<T(const std::string&)> parse,
                      std::function<std::string(const T&)> print, const std::string& field_name,
                      const std::string& help) {
    CLI::Option* o = command_->add_option_function<std::string>(
        names, [&field, parse](const std::string& s) { field = parse(s); }, help);
    o->type_name("TEXT");
    return record(o, field_name, print(field), 1.0, BindingKind::kValue);
  }

  // An optional number: unset (the default, shown as "") leaves the choice to the library.
  CLI::Option* optional(const std::string& names, std::optional<double>& field, const std::string& field_name,
                        const std::string& help);

  // --name sets `field` (library default false) to true.
  CLI::Option* flag(const std::string& names, bool& field, const std::string& field_name, const std::string& help);
  // --name sets `field` (library default true) to false.
  CLI::Option* flag_off(const std::string& names, bool& field, const std::string& field_name,
                        const std::string& help);

 private:
  CLI::Option* record(CLI::Option* o, const std::string& field_name, std::string text, double unit, BindingKind kind);
  CLI::App* command_;
  std::string type_;
};

// The options of pipeline::RunPreparationOptions (median, packing fraction, drift check),
// shared by `ect validate` and `ect reconstruct`; `prefix` is the path of the struct in
// the binder's type ("" or "preparation.").
void bind_preparation(Binder& binder, const std::string& prefix, pipeline::RunPreparationOptions& options);

// JSON description of every option of every subcommand of `app` (recursively): name,
// positional, required, flag, the default --help shows and, for bound options, the
// field, its default, unit and kind. Printed by `ect --options-json`.
std::string options_json(const CLI::App& app);

}  // namespace ect::cli
