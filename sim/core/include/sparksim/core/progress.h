// Progress of a long run on stderr: units (frames) counted from parallel loops, with the rate
// and the time left.
//
// Two displays, chosen by the command (StderrProgressOptions):
//   terminal  stderr is a terminal: one line, redrawn in place ("\r", the text, "\x1b[K" to
//             clear what is left of the old one) at most once every `redraw_s` (0.25 s: four
//             times a second), ended with a newline when the task ends;
//   log       stderr is a file or a pipe (a cluster job's log): a plain line every
//             `log_every_s` (30 s), and one when the task ends; never a carriage return.
// The line, while running and at the end:
//   dataset 1234/10000 frames 12%, 5.32 frames/s, 3m52s elapsed, ETA 27m28s
//   dataset 10000/10000 frames in 31m22s, 5.31 frames/s
// Units an earlier run completed (a resumed dataset) count as done but not towards the rate:
//   dataset 5234/10000 frames 52% (4000 resumed), 5.32 frames/s, 3m52s elapsed, ETA 14m56s
// The rate is the units this run made over the time since the task began (set-up before
// Begin excluded), below 1 a second shown as seconds per unit ("12.5 s/frame"); the ETA is
// the units left over that rate. A line is drawn only when a unit completes (there is no
// thread of its own), so a unit that takes longer than the interval delays it.
//
// Progress goes to its stream only: it never touches an output file or stdout, and what the
// loops compute does not depend on it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <mutex>
#include <string>
#include <string_view>

namespace sparksim {

enum class ProgressDisplay { kOff, kTerminal, kLog };

struct ProgressOptions {
  ProgressDisplay display = ProgressDisplay::kOff;
  double redraw_s = 0.25;     // terminal: the least time between two redraws
  double log_every_s = 30.0;  // log: the least time between two lines
  int width = 0;              // terminal: lines cut to width - 1 columns; 0: never cut

  // std::invalid_argument naming the field ("log_every_s: must be positive").
  void Check() const;
};

// What a progress line shows.
struct ProgressCount {
  std::string label;           // "dataset", "run approach_120m: detect"
  std::string unit = "frame";  // singular; the plural adds an "s"
  std::int64_t total = 0;      // units of the task, resumed ones included
  std::int64_t done = 0;       // units done, resumed ones included
  std::int64_t resumed = 0;    // done before this run
  double elapsed_s = 0.0;      // since the task began
};

// Units made by this run per second; 0 before the first one.
double ProgressRate(const ProgressCount& c);
// Seconds left at that rate; negative when unknown (nothing made yet).
double ProgressEtaSeconds(const ProgressCount& c);
// "42s", "3m07s", "2h05m" (rounded to the second); "--" for a negative time.
std::string FormatProgressDuration(double seconds);
// The running line, or with `finished` the closing one (formats above).
std::string ProgressLine(const ProgressCount& c, bool finished);

// Seconds on a monotonic clock.
using ProgressClock = std::function<double()>;
double SteadyClockSeconds();

// One reporter per command; one task at a time. Add() may be called from any thread while a
// task runs; the other calls from the thread that owns the reporter.
class Progress {
 public:
  explicit Progress(const ProgressOptions& options, std::ostream& out,
                    ProgressClock clock = SteadyClockSeconds);
  // A task still under way is abandoned (Abandon).
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Put before every task's label ("run approach_120m" -> "run approach_120m: detect ...").
  void SetContext(std::string context);
  const std::string& context() const { return context_; }

  // Starts a task of `total` units, `resumed` of them done by an earlier run. A terminal shows
  // its line at once. Ends the task under way, if any.
  void Begin(const std::string& task, std::int64_t total, std::int64_t resumed = 0,
             const std::string& unit = "frame");
  // `n` more units done. Thread-safe; draws when a line is due.
  void Add(std::int64_t n = 1);
  // The closing line (terminal: in place, then a newline).
  void End();
  // The task stopped short (an error): a terminal keeps the line as last drawn and gets its
  // newline; a log gets nothing more.
  void Abandon();
  // A line of its own (a command's per-frame message): above a terminal's progress line,
  // which is redrawn below it; written whatever the display, kOff included.
  void Note(std::string_view line);

 private:
  void Draw(double now, bool finished);  // under mutex_
  ProgressCount CountAt(double now) const;

  const ProgressOptions options_;
  std::ostream& out_;
  const ProgressClock clock_;
  std::string context_;
  std::mutex mutex_;
  bool running_ = false;
  bool drawn_ = false;  // terminal: a line is on screen without its newline
  std::string label_, unit_;
  std::int64_t total_ = 0, resumed_ = 0;
  double begin_s_ = 0.0;
  std::atomic<std::int64_t> done_{0};
  std::atomic<double> next_due_s_{0.0};
};

// A task of a Progress for the scope of a loop; null progress: nothing. Ends the task when it
// goes out of scope, or abandons it when an exception does.
class ProgressTask {
 public:
  ProgressTask(Progress* progress, const std::string& task, std::int64_t total,
               std::int64_t resumed = 0, const std::string& unit = "frame");
  ~ProgressTask();
  ProgressTask(const ProgressTask&) = delete;
  ProgressTask& operator=(const ProgressTask&) = delete;

  void Add(std::int64_t n = 1) const {
    if (progress_) progress_->Add(n);
  }
  // Ends the task now (the work after the loop is not the task's); once.
  void End();

 private:
  Progress* progress_;
  int exceptions_;  // std::uncaught_exceptions() at construction
};

// The display of a command's progress on stderr: kOff when `quiet`; else the environment's
// SPARKSIM_PROGRESS, one of `auto` (unset or empty: the same), `terminal`, `log`, `off`, where
// auto is a terminal's line when `stderr_is_terminal` and log lines otherwise;
// SPARKSIM_PROGRESS_EVERY (seconds, > 0) replaces log_every_s. `display_env` and `every_env`
// are the variables' values, null when unset. Throws InputError naming the variable.
ProgressOptions ResolveProgressOptions(bool quiet, bool stderr_is_terminal, const char* display_env,
                                       const char* every_env);
// ResolveProgressOptions for this process: isatty(stderr), the environment, and on a terminal
// its width.
ProgressOptions StderrProgressOptions(bool quiet);

}  // namespace sparksim
