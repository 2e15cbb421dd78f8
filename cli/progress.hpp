#pragma once
// Progress of long commands on stderr, in one place for every subcommand (sensitivity,
// synth, reconstruct, analyze, bench). The library reports progress through callbacks
// (fraction done in [0, 1] and a stage name) and never prints; this reporter turns the
// callbacks into one of three outputs, chosen with --progress and --quiet:
//   * bar:  one line redrawn in place ("\r[ 42%] factorisation  |####      |  3 s, 4 s left"),
//           erased when the command finishes (only sensible on a terminal);
//   * json: one JSON object per line, {"stage", "fraction", "elapsed_s", "eta_s"}, for wrappers;
//           the last line of a successful run has fraction 1 and stage "done";
//   * none: nothing.
// --progress auto (the default) is bar when stderr is a terminal and none otherwise (a pipe
// or a file gets no progress); --quiet is none whatever --progress says.
// Updates are throttled: a new stage is always shown, other updates at most every
// kMinInterval seconds, so a callback may be called as often as the library likes.
// Time left (eta_s) is the linear extrapolation elapsed * (1 - f) / f of the overall
// fraction f; unknown (JSON null, "--" on the bar) while f = 0.
#include <functional>
#include <mutex>
#include <string>
#include <string_view>

namespace CLI {
class App;
}

namespace ect::cli {

enum class ProgressMode { kAuto, kBar, kJson, kNone };
std::string to_string(ProgressMode m);
// Throws OptionError naming --progress and the allowed names for an unknown name.
ProgressMode progress_mode_from_string(const std::string& s);

// The output drawn: kBar, kJson or kNone (never kAuto).
ProgressMode resolve_progress_mode(ProgressMode requested, bool quiet, bool stderr_is_terminal);

// The options every long command shares.
struct ProgressArgs {
  ProgressMode mode = ProgressMode::kAuto;
  bool quiet = false;
};
// Adds --progress auto|bar|json|none and --quiet to a subcommand.
void add_progress_options(CLI::App* command, ProgressArgs& args);

struct ProgressState {
  std::string stage;
  double fraction = 0.0;   // overall, in [0, 1]
  double elapsed_s = 0.0;  // since the reporter was made
  double eta_s = 0.0;      // time left [s]; NaN = unknown
};
// elapsed * (1 - f) / f; NaN for f <= 0, 0 for f >= 1.
double estimate_time_left(double fraction, double elapsed_s);
// "12 s", "3:05" (min:s), "1:02:03" (h:min:s); "--" for NaN.
std::string duration_text(double seconds);
// The bar line, starting with "\r" and padded with spaces to `width` characters (so a
// shorter line erases a longer one); no newline.
std::string progress_bar_line(const ProgressState& s, int width = 79);
// One JSON object with the keys stage, fraction, elapsed_s, eta_s (null when unknown); no newline.
std::string progress_json_line(const ProgressState& s);

class ProgressReporter {
 public:
  static constexpr double kMinInterval = 0.1;  // seconds between two updates of one stage
  using Writer = std::function<void(const std::string&)>;
  using Clock = std::function<double()>;  // seconds since any fixed origin
  // `mode` kAuto is taken as kNone (resolve it first).
  ProgressReporter(ProgressMode mode, Writer write, Clock clock);
  // stderr, the steady clock, the mode resolved from the options and isatty(stderr).
  explicit ProgressReporter(const ProgressArgs& args);
  // Erases the bar (a run that ends by an error prints no final json line).
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  // Thread-safe. The fraction is clamped to [0, 1] and never goes back (an earlier, larger
  // fraction stays).
  void update(double fraction, std::string_view stage);
  // A successful end: json prints the final line (fraction 1, stage "done") unless printed;
  // the bar is erased. Further updates are ignored.
  void finish();
  // Erases the bar now (before a summary or a message is printed); later updates redraw it.
  void clear();
  ProgressMode mode() const { return mode_; }

 private:
  void emit_locked(double now);
  ProgressMode mode_;
  Writer write_;
  Clock clock_;
  std::mutex mutex_;
  double start_ = 0.0;
  double last_emit_ = -1e300;
  double fraction_ = 0.0;
  std::string stage_;
  bool emitted_any_ = false;
  bool emitted_final_ = false;
  bool bar_drawn_ = false;
  bool finished_ = false;
};

}  // namespace ect::cli
