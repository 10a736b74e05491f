#include "sparksim/core/progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <ostream>
#include <stdexcept>

#include "sparksim/core/error.h"

namespace sparksim {
namespace {

constexpr const char* kClearToEnd = "\x1b[K";

// Three significant digits at most, no exponent: "531", "53.1", "5.31".
std::string ThreeDigits(double x) {
  char text[32];
  std::snprintf(text, sizeof text, x >= 100.0 ? "%.0f" : x >= 10.0 ? "%.1f" : "%.2f", x);
  return text;
}

// "5.31 frames/s", or below one a second "12.5 s/frame".
std::string FormatRate(double rate, const std::string& unit) {
  if (rate >= 1.0) return ThreeDigits(rate) + " " + unit + "s/s";
  return ThreeDigits(1.0 / rate) + " s/" + unit;
}

}  // namespace

void ProgressOptions::Check() const {
  if (!(redraw_s > 0.0)) throw std::invalid_argument("redraw_s: must be positive");
  if (!(log_every_s > 0.0)) throw std::invalid_argument("log_every_s: must be positive");
  if (width < 0) throw std::invalid_argument("width: must be >= 0");
}

double ProgressRate(const ProgressCount& c) {
  const std::int64_t made = c.done - c.resumed;
  if (made <= 0 || !(c.elapsed_s > 0.0)) return 0.0;
  return static_cast<double>(made) / c.elapsed_s;
}

double ProgressEtaSeconds(const ProgressCount& c) {
  const double rate = ProgressRate(c);
  if (rate <= 0.0) return -1.0;
  return static_cast<double>(std::max<std::int64_t>(c.total - c.done, 0)) / rate;
}

std::string FormatProgressDuration(double seconds) {
  if (seconds < 0.0 || !std::isfinite(seconds)) return "--";
  const long long t = std::llround(seconds);
  char text[48];
  if (t < 60) {
    std::snprintf(text, sizeof text, "%llds", t);
  } else if (t < 3600) {
    std::snprintf(text, sizeof text, "%lldm%02llds", t / 60, t % 60);
  } else {
    std::snprintf(text, sizeof text, "%lldh%02lldm", t / 3600, t % 3600 / 60);
  }
  return text;
}

std::string ProgressLine(const ProgressCount& c, bool finished) {
  std::string line =
      c.label + " " + std::to_string(c.done) + "/" + std::to_string(c.total) + " " + c.unit + "s";
  if (!finished) {
    const std::int64_t percent = c.total > 0 ? c.done * 100 / c.total : 100;
    line += ' ' + std::to_string(percent) + '%';
  }
  if (c.resumed > 0) line += " (" + std::to_string(c.resumed).append(" resumed)");
  const double rate = ProgressRate(c);
  if (finished) {
    line += " in " + FormatProgressDuration(c.elapsed_s);
    if (rate > 0.0) line += ", " + FormatRate(rate, c.unit);
    return line;
  }
  if (rate > 0.0) line += ", " + FormatRate(rate, c.unit);
  line += ", " + FormatProgressDuration(c.elapsed_s) + " elapsed";
  if (rate > 0.0) line += ", ETA " + FormatProgressDuration(ProgressEtaSeconds(c));
  return line;
}

double SteadyClockSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Progress::Progress(const ProgressOptions& options, std::ostream& out, ProgressClock clock)
    : options_(options), out_(out), clock_(std::move(clock)) {
  options_.Check();
}

Progress::~Progress() { Abandon(); }

void Progress::SetContext(std::string context) { context_ = std::move(context); }

ProgressCount Progress::CountAt(double now) const {
  ProgressCount c;
  c.label = label_;
  c.unit = unit_;
  c.total = total_;
  c.done = done_.load();
  c.resumed = resumed_;
  c.elapsed_s = now - begin_s_;
  return c;
}

void Progress::Draw(double now, bool finished) {
  std::string text = ProgressLine(CountAt(now), finished);
  if (options_.display == ProgressDisplay::kLog) {
    out_ << text << '\n' << std::flush;
    return;
  }
  // A line as wide as the terminal would wrap, and "\r" would then redraw only its last row.
  if (options_.width > 0 && text.size() >= static_cast<std::size_t>(options_.width)) {
    text.resize(static_cast<std::size_t>(options_.width - 1));
  }
  out_ << '\r' << text << kClearToEnd;
  if (finished) out_ << '\n';
  out_ << std::flush;
  drawn_ = !finished;
}

void Progress::Begin(const std::string& task, std::int64_t total, std::int64_t resumed,
                     const std::string& unit) {
  End();
  const std::lock_guard lock(mutex_);
  label_ = context_.empty() ? task : context_ + ": " + task;
  unit_ = unit;
  total_ = total;
  resumed_ = resumed;
  done_ = resumed;
  begin_s_ = clock_();
  running_ = true;
  if (options_.display == ProgressDisplay::kTerminal) {
    Draw(begin_s_, false);
    next_due_s_ = begin_s_ + options_.redraw_s;
  } else {
    next_due_s_ = begin_s_ + options_.log_every_s;
  }
}

void Progress::Add(std::int64_t n) {
  done_.fetch_add(n);
  if (options_.display == ProgressDisplay::kOff) return;
  const double now = clock_();
  if (now < next_due_s_.load()) return;
  // A worker that finds the line being drawn goes on with its work: the next one draws.
  const std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !running_ || now < next_due_s_.load()) return;
  Draw(now, false);
  next_due_s_ = now + (options_.display == ProgressDisplay::kTerminal ? options_.redraw_s
                                                                      : options_.log_every_s);
}

void Progress::End() {
  const std::lock_guard lock(mutex_);
  if (!running_) return;
  running_ = false;
  if (options_.display != ProgressDisplay::kOff) Draw(clock_(), true);
}

void Progress::Abandon() {
  const std::lock_guard lock(mutex_);
  running_ = false;
  if (drawn_) out_ << '\n' << std::flush;
  drawn_ = false;
}

void Progress::Note(std::string_view line) {
  const std::lock_guard lock(mutex_);
  if (drawn_) out_ << '\r' << kClearToEnd;
  out_ << line << '\n';
  drawn_ = false;
  if (running_ && options_.display == ProgressDisplay::kTerminal) Draw(clock_(), false);
  out_ << std::flush;
}

ProgressTask::ProgressTask(Progress* progress, const std::string& task, std::int64_t total,
                           std::int64_t resumed, const std::string& unit)
    : progress_(progress), exceptions_(std::uncaught_exceptions()) {
  if (progress_) progress_->Begin(task, total, resumed, unit);
}

ProgressTask::~ProgressTask() {
  if (!progress_) return;
  if (std::uncaught_exceptions() > exceptions_) {
    progress_->Abandon();
  } else {
    progress_->End();
  }
}

void ProgressTask::End() {
  if (progress_) progress_->End();
  progress_ = nullptr;
}

ProgressOptions ResolveProgressOptions(bool quiet, bool stderr_is_terminal, const char* display_env,
                                       const char* every_env) {
  ProgressOptions o;
  if (quiet) return o;
  const std::string display = display_env ? display_env : "";
  if (display.empty() || display == "auto") {
    o.display = stderr_is_terminal ? ProgressDisplay::kTerminal : ProgressDisplay::kLog;
  } else if (display == "terminal") {
    o.display = ProgressDisplay::kTerminal;
  } else if (display == "log") {
    o.display = ProgressDisplay::kLog;
  } else if (display == "off") {
    o.display = ProgressDisplay::kOff;
  } else {
    throw InputError("environment", 0, "SPARKSIM_PROGRESS",
                     "must be auto, terminal, log or off, got '" + display + "'");
  }
  if (every_env && *every_env) {
    char* end = nullptr;
    const double every = std::strtod(every_env, &end);
    CheckInput(*end == '\0' && std::isfinite(every) && every > 0.0, "environment", 0,
               "SPARKSIM_PROGRESS_EVERY",
               std::string("must be a number of seconds > 0, got '") + every_env + "'");
    o.log_every_s = every;
  }
  return o;
}

ProgressOptions StderrProgressOptions(bool quiet) {
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  ProgressOptions o = ResolveProgressOptions(quiet, terminal, std::getenv("SPARKSIM_PROGRESS"),
                                             std::getenv("SPARKSIM_PROGRESS_EVERY"));
  winsize size{};
  if (terminal && ::ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0) o.width = size.ws_col;
  return o;
}

}  // namespace sparksim
