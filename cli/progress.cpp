#include "progress.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ect/core/enum_names.hpp"

namespace ect::cli {
namespace {
constexpr std::array<std::pair<ProgressMode, std::string_view>, 4> kModeNames{{
    {ProgressMode::kAuto, "auto"},
    {ProgressMode::kBar, "bar"},
    {ProgressMode::kJson, "json"},
    {ProgressMode::kNone, "none"},
}};
}  // namespace

std::string to_string(ProgressMode m) { return enum_to_string(kModeNames, m); }
ProgressMode progress_mode_from_string(const std::string& s) { return enum_from_string(kModeNames, s, "--progress"); }

ProgressMode resolve_progress_mode(ProgressMode requested, bool quiet, bool stderr_is_terminal) {
  if (quiet) return ProgressMode::kNone;
  if (requested == ProgressMode::kAuto) return stderr_is_terminal ? ProgressMode::kBar : ProgressMode::kNone;
  return requested;
}

void add_progress_options(CLI::App* command, ProgressArgs& args) {
  command
      ->add_option_function<std::string>(
          "--progress", [&args](const std::string& s) { args.mode = progress_mode_from_string(s); },
          "Progress on stderr: auto (the default: a bar on a terminal, nothing otherwise) | bar | json (one JSON "
          "line per update: stage, fraction, elapsed_s, eta_s) | none")
      ->type_name("TEXT");  // CLI-only: no library default to show (tests/cli/test_cli_defaults.cpp)
  command->add_flag("--quiet", args.quiet, "No progress on stderr (whatever --progress says)");
}

double estimate_time_left(double fraction, double elapsed_s) {
  if (!(fraction > 0)) return std::nan("");
  if (fraction >= 1) return 0.0;
  return elapsed_s * (1 - fraction) / fraction;
}

std::string duration_text(double seconds) {
  if (!std::isfinite(seconds)) return "--";
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%ld s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

std::string progress_bar_line(const ProgressState& st, int width) {
  constexpr int kBarCells = 20;
  const double f = std::clamp(st.fraction, 0.0, 1.0);
  const int filled = static_cast<int>(std::floor(f * kBarCells + 1e-9));
  const std::string bar = std::string(filled, '#') + std::string(kBarCells - filled, ' ');
  char pct[16];
  std::snprintf(pct, sizeof pct, "[%3.0f%%] ", std::floor(100 * f));  // floor: 100 % only when done
  const std::string tail = " |" + bar + "| " + duration_text(st.elapsed_s) + ", " + duration_text(st.eta_s) + " left";
  // The stage is cut so that the line fits `width` (a terminal wraps a longer line and
  // "\r" then redraws only its last row).
  const int room = std::max(0, width - static_cast<int>(std::string(pct).size() + tail.size()));
  std::string stage = st.stage.substr(0, static_cast<std::size_t>(room));
  stage.resize(static_cast<std::size_t>(room), ' ');
  std::string line = "\r" + std::string(pct) + stage + tail;
  if (static_cast<int>(line.size()) - 1 < width) line.append(static_cast<std::size_t>(width) - (line.size() - 1), ' ');
  return line;
}

std::string progress_json_line(const ProgressState& st) {
  nlohmann::ordered_json j;
  j["stage"] = st.stage;
  j["fraction"] = st.fraction;
  j["elapsed_s"] = st.elapsed_s;
  j["eta_s"] = std::isfinite(st.eta_s) ? nlohmann::ordered_json(st.eta_s) : nlohmann::ordered_json(nullptr);
  return j.dump();
}

ProgressReporter::ProgressReporter(ProgressMode mode, Writer write, Clock clock)
    : mode_(mode == ProgressMode::kAuto ? ProgressMode::kNone : mode),
      write_(std::move(write)),
      clock_(std::move(clock)) {
  start_ = clock_();
}

ProgressReporter::ProgressReporter(const ProgressArgs& args)
    : ProgressReporter(
          resolve_progress_mode(args.mode, args.quiet, ::isatty(STDERR_FILENO) == 1),
          [](const std::string& text) {
            std::fputs(text.c_str(), stderr);
            std::fflush(stderr);
          },
          [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }) {}

ProgressReporter::~ProgressReporter() { clear(); }

void ProgressReporter::update(double fraction, std::string_view stage) {
  if (mode_ == ProgressMode::kNone) return;
  const std::lock_guard lock(mutex_);
  if (finished_) return;
  const double now = clock_();
  if (std::isfinite(fraction)) fraction_ = std::max(fraction_, std::clamp(fraction, 0.0, 1.0));
  const bool new_stage = !emitted_any_ || stage != stage_;
  stage_ = std::string(stage);
  // A new stage is always shown (a wrapper sees every stage), as is the first fraction 1.
  if (new_stage || (fraction_ >= 1 && !emitted_final_) || now - last_emit_ >= kMinInterval) emit_locked(now);
}

void ProgressReporter::emit_locked(double now) {
  ProgressState st{stage_, fraction_, now - start_, estimate_time_left(fraction_, now - start_)};
  if (mode_ == ProgressMode::kJson) {
    write_(progress_json_line(st) + "\n");
  } else {
    write_(progress_bar_line(st));
    bar_drawn_ = true;
  }
  last_emit_ = now;
  emitted_any_ = true;
  if (fraction_ >= 1) emitted_final_ = true;
}

void ProgressReporter::finish() {
  if (mode_ == ProgressMode::kNone) return;
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    if (mode_ == ProgressMode::kJson && !(emitted_final_ && stage_ == "done")) {
      fraction_ = 1.0;
      stage_ = "done";
      emit_locked(clock_());
    }
    finished_ = true;
  }
  clear();
}

void ProgressReporter::clear() {
  if (mode_ != ProgressMode::kBar) return;
  const std::lock_guard lock(mutex_);
  if (!bar_drawn_) return;
  write_("\r" + std::string(79, ' ') + "\r");
  bar_drawn_ = false;
  last_emit_ = -1e300;  // the next update redraws at once
}

}  // namespace ect::cli
