#include "sparksim/core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sparksim/core/error.h"

namespace sparksim {
namespace {

ProgressCount Count(std::int64_t done, std::int64_t total, double elapsed_s,
                    std::int64_t resumed = 0) {
  ProgressCount c;
  c.label = "dataset";
  c.done = done;
  c.total = total;
  c.resumed = resumed;
  c.elapsed_s = elapsed_s;
  return c;
}

std::size_t Occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// The lines of a log (text between newlines).
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A reporter on a string with a clock the test sets.
struct Harness {
  explicit Harness(ProgressDisplay display, double redraw_s = 0.25, double log_every_s = 30.0) {
    ProgressOptions o;
    o.display = display;
    o.redraw_s = redraw_s;
    o.log_every_s = log_every_s;
    progress.emplace(o, out, [this] { return now; });
  }
  std::ostringstream out;
  double now = 100.0;  // an arbitrary origin: the line counts from Begin
  std::optional<Progress> progress;
};

TEST(ProgressArithmetic, RateAndEtaCountOnlyTheUnitsThisRunMade) {
  // 50 of 100 done after 15 s, 20 of them by an earlier run: 30 made in 15 s is 2 a second,
  // and 50 left take 25 s. Counting the resumed ones would say 3.33 a second and 15 s.
  const ProgressCount c = Count(50, 100, 15.0, 20);
  EXPECT_DOUBLE_EQ(ProgressRate(c), 2.0);
  EXPECT_DOUBLE_EQ(ProgressEtaSeconds(c), 25.0);
  EXPECT_EQ(ProgressLine(c, false),
            "dataset 50/100 frames 50% (20 resumed), 2.00 frames/s, 15s elapsed, ETA 25s");
  EXPECT_EQ(ProgressLine(Count(100, 100, 40.0, 20), true),
            "dataset 100/100 frames (20 resumed) in 40s, 2.00 frames/s");
}

TEST(ProgressArithmetic, KnownLines) {
  // 1234 in 232 s: 5.3190 a second; 8766 left: 8766 * 232 / 1234 = 1648.06 s = 27m28s.
  EXPECT_NEAR(ProgressEtaSeconds(Count(1234, 10000, 232.0)), 1648.0648, 1e-3);
  EXPECT_EQ(ProgressLine(Count(1234, 10000, 232.0), false),
            "dataset 1234/10000 frames 12%, 5.32 frames/s, 3m52s elapsed, ETA 27m28s");
  // Below one a second, seconds per unit: 2 in 25 s is 12.5 s each, 8 left take 100 s.
  EXPECT_EQ(ProgressLine(Count(2, 10, 25.0), false),
            "dataset 2/10 frames 20%, 12.5 s/frame, 25s elapsed, ETA 1m40s");
  // Fast: three digits, no decimals past 100.
  EXPECT_EQ(ProgressLine(Count(4321, 9000, 10.0), false),
            "dataset 4321/9000 frames 48%, 432 frames/s, 10s elapsed, ETA 11s");
  // The percentage is floored: 100% only once everything is done.
  EXPECT_EQ(ProgressLine(Count(199, 200, 199.0), false),
            "dataset 199/200 frames 99%, 1.00 frames/s, 3m19s elapsed, ETA 1s");
  ProgressCount cells = Count(3, 12, 6.0);
  cells.label = "sweep";
  cells.unit = "cell";
  EXPECT_EQ(ProgressLine(cells, false), "sweep 3/12 cells 25%, 2.00 s/cell, 6s elapsed, ETA 18s");
  EXPECT_EQ(ProgressLine(Count(12, 12, 3725.0), true),
            "dataset 12/12 frames in 1h02m, 310 s/frame");
}

TEST(ProgressArithmetic, NoRateNorEtaBeforeTheFirstUnit) {
  EXPECT_EQ(ProgressRate(Count(0, 10, 3.0)), 0.0);
  EXPECT_LT(ProgressEtaSeconds(Count(0, 10, 3.0)), 0.0);
  EXPECT_LT(ProgressEtaSeconds(Count(40, 100, 3.0, 40)), 0.0);  // only resumed ones so far
  EXPECT_EQ(ProgressLine(Count(0, 10, 3.0), false), "dataset 0/10 frames 0%, 3s elapsed");
  EXPECT_EQ(ProgressLine(Count(40, 100, 3.0, 40), false),
            "dataset 40/100 frames 40% (40 resumed), 3s elapsed");
  // Everything resumed: done in no time, with no rate to show.
  EXPECT_EQ(ProgressLine(Count(10, 10, 0.0, 10), true), "dataset 10/10 frames (10 resumed) in 0s");
}

TEST(ProgressArithmetic, Durations) {
  EXPECT_EQ(FormatProgressDuration(0.0), "0s");
  EXPECT_EQ(FormatProgressDuration(59.4), "59s");
  EXPECT_EQ(FormatProgressDuration(59.6), "1m00s");
  EXPECT_EQ(FormatProgressDuration(187.0), "3m07s");
  EXPECT_EQ(FormatProgressDuration(3599.4), "59m59s");
  EXPECT_EQ(FormatProgressDuration(3600.0), "1h00m");
  EXPECT_EQ(FormatProgressDuration(7530.0), "2h05m");
  EXPECT_EQ(FormatProgressDuration(100.0 * 3600.0 + 60.0), "100h01m");
  EXPECT_EQ(FormatProgressDuration(-1.0), "--");
}

TEST(ProgressTerminal, RedrawsInPlaceAtMostOnceARedrawInterval) {
  Harness h(ProgressDisplay::kTerminal, /*redraw_s=*/0.3);
  h.progress->Begin("dataset", 100);
  EXPECT_EQ(h.out.str(), "\rdataset 0/100 frames 0%, 0s elapsed\x1b[K");  // at once
  // A unit every 0.125 s: a redraw once 0.3 s have passed since the last one.
  for (int i = 1; i <= 10; ++i) {
    h.now = 100.0 + 0.125 * i;
    h.progress->Add();
  }
  // Drawn at 0 s, then at units 3, 6 and 9 (0.375, 0.75 and 1.125 s).
  EXPECT_EQ(Occurrences(h.out.str(), "\r"), 4u);
  EXPECT_EQ(Occurrences(h.out.str(), "\x1b[K"), 4u);
  EXPECT_NE(h.out.str().find("\rdataset 3/100 frames 3%, 8.00 frames/s, 0s elapsed, ETA 12s"),
            std::string::npos);
  EXPECT_NE(h.out.str().find("\rdataset 6/100 frames 6%"), std::string::npos);
  EXPECT_NE(h.out.str().find("\rdataset 9/100 frames 9%"), std::string::npos);
  EXPECT_EQ(h.out.str().find("dataset 4/100"), std::string::npos);
  EXPECT_EQ(h.out.str().find('\n'), std::string::npos);  // one line, redrawn
  h.now = 102.0;
  h.progress->End();
  const std::string out = h.out.str();
  EXPECT_EQ(out.substr(out.rfind('\r')), "\rdataset 10/100 frames in 2s, 5.00 frames/s\x1b[K\n");
  EXPECT_EQ(Occurrences(out, "\n"), 1u);
  h.progress->End();  // once
  EXPECT_EQ(h.out.str(), out);
}

TEST(ProgressTerminal, LinesAreCutToTheTerminalWidth) {
  ProgressOptions o;
  o.display = ProgressDisplay::kTerminal;
  o.width = 20;
  std::ostringstream out;
  Progress p(o, out, [] { return 0.0; });
  p.Begin("dataset", 100);
  EXPECT_EQ(out.str(), "\rdataset 0/100 frame\x1b[K");  // 19 columns: no wrap at the edge
}

TEST(ProgressTerminal, NotesGoAboveTheLine) {
  Harness h(ProgressDisplay::kTerminal);
  h.progress->Begin("render", 2);
  h.now = 101.0;
  h.progress->Add();
  h.progress->Note("frame 0: 96x54 -> out/000000");
  EXPECT_EQ(h.out.str(),
            "\rrender 0/2 frames 0%, 0s elapsed\x1b[K"
            "\rrender 1/2 frames 50%, 1.00 frames/s, 1s elapsed, ETA 1s\x1b[K"
            "\r\x1b[Kframe 0: 96x54 -> out/000000\n"
            "\rrender 1/2 frames 50%, 1.00 frames/s, 1s elapsed, ETA 1s\x1b[K");
}

TEST(ProgressTerminal, AnAbandonedTaskKeepsItsLastLine) {
  Harness h(ProgressDisplay::kTerminal);
  try {
    ProgressTask task(&*h.progress, "dataset", 10);
    h.now = 101.0;
    task.Add();
    throw std::runtime_error("a frame failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(h.out.str(),
            "\rdataset 0/10 frames 0%, 0s elapsed\x1b[K"
            "\rdataset 1/10 frames 10%, 1.00 frames/s, 1s elapsed, ETA 9s\x1b[K\n");
  h.progress->End();  // nothing under way
  EXPECT_EQ(Occurrences(h.out.str(), "\n"), 1u);
}

TEST(ProgressLog, APlainLineEveryIntervalAndAtTheEnd) {
  Harness h(ProgressDisplay::kLog);
  h.progress->Begin("dataset", 1000, 100);
  EXPECT_EQ(h.out.str(), "");  // no line until the first interval has passed
  const auto add_at = [&](double t, int n) {
    h.now = 100.0 + t;
    h.progress->Add(n);
  };
  add_at(10, 100);
  add_at(29.9, 100);
  EXPECT_EQ(h.out.str(), "");
  add_at(31, 100);  // due since 30 s
  add_at(40, 100);
  add_at(60, 100);  // 29 s after the last line
  add_at(62, 100);  // due
  add_at(70, 100);
  h.now = 175.0;
  h.progress->End();
  const std::vector<std::string> lines = Lines(h.out.str());
  ASSERT_EQ(lines.size(), 3u) << h.out.str();
  // 300 made in 31 s: 9.68 a second; 600 left: 62 s.
  EXPECT_EQ(lines[0],
            "dataset 400/1000 frames 40% (100 resumed), 9.68 frames/s, 31s elapsed, ETA 1m02s");
  EXPECT_EQ(lines[1],
            "dataset 700/1000 frames 70% (100 resumed), 9.68 frames/s, 1m02s elapsed, ETA 31s");
  EXPECT_EQ(lines[2], "dataset 800/1000 frames (100 resumed) in 1m15s, 9.33 frames/s");
  EXPECT_EQ(h.out.str().find('\r'), std::string::npos);
  EXPECT_EQ(h.out.str().find('\x1b'), std::string::npos);
}

TEST(ProgressLog, IntervalFromOptionsAndNotesAsTheyCome) {
  Harness h(ProgressDisplay::kLog, 0.25, 2.0);
  h.progress->Begin("render", 3);
  h.now = 101.0;
  h.progress->Add();
  h.progress->Note("frame 0 written");
  h.now = 102.4;
  h.progress->Add();
  h.progress->Note("frame 1 written");
  h.now = 103.0;
  h.progress->Add();
  h.progress->End();
  EXPECT_EQ(h.out.str(),
            "frame 0 written\n"
            "render 2/3 frames 66%, 1.20 s/frame, 2s elapsed, ETA 1s\n"
            "frame 1 written\n"
            "render 3/3 frames in 3s, 1.00 frames/s\n");
}

TEST(ProgressOff, OnlyNotesAreWritten) {
  Harness h(ProgressDisplay::kOff);
  h.progress->Begin("dataset", 10);
  h.now = 200.0;
  h.progress->Add(10);
  h.progress->Note("a note");
  h.progress->End();
  EXPECT_EQ(h.out.str(), "a note\n");
}

TEST(Progress, ContextLabelsEveryTaskAndBeginEndsTheTaskUnderWay) {
  Harness h(ProgressDisplay::kLog);
  h.progress->SetContext("run approach_120m");
  h.progress->Begin("dataset", 4);
  h.now = 102.0;
  h.progress->Add(4);
  h.progress->Begin("detect", 4);
  h.now = 103.0;
  h.progress->Add(4);
  h.progress->End();
  EXPECT_EQ(h.out.str(),
            "run approach_120m: dataset 4/4 frames in 2s, 2.00 frames/s\n"
            "run approach_120m: detect 4/4 frames in 1s, 4.00 frames/s\n");
}

TEST(Progress, CountsFromManyThreads) {
  ProgressOptions o;
  o.display = ProgressDisplay::kTerminal;
  o.redraw_s = 1e-3;
  std::ostringstream out;
  std::atomic<long> ticks{0};
  Progress p(o, out, [&ticks] { return 1e-4 * static_cast<double>(ticks++); });
  p.Begin("dataset", 80000, 5);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&p] {
      for (int i = 0; i < 9999; ++i) p.Add();
    });
  }
  for (std::thread& t : threads) t.join();
  p.Add(80000 - 5 - 8 * 9999);
  p.End();
  const std::string text = out.str();
  EXPECT_GT(Occurrences(text, "\r"), 2u);  // drawn while counting
  const std::string last = text.substr(text.rfind('\r'));
  EXPECT_EQ(last.rfind("\rdataset 80000/80000 frames (5 resumed) in ", 0), 0u) << last;
  // Every line drawn in between counts no more than was done (monotonic, within the total).
  std::int64_t previous = 5;
  for (std::size_t at = text.find("\rdataset "); at != std::string::npos;
       at = text.find("\rdataset ", at + 1)) {
    const std::int64_t done = std::stoll(text.substr(at + 9));
    EXPECT_GE(done, previous);
    EXPECT_LE(done, 80000);
    previous = done;
  }
}

TEST(ProgressTask, NullProgressIsSilentAndEndIsOnce) {
  {
    ProgressTask nothing(nullptr, "dataset", 10);
    nothing.Add(3);
  }
  Harness h(ProgressDisplay::kLog);
  {
    ProgressTask task(&*h.progress, "detect", 2);
    task.Add(2);
    task.End();
    EXPECT_EQ(Lines(h.out.str()).size(), 1u);
  }
  EXPECT_EQ(Lines(h.out.str()).size(), 1u);
}

TEST(ProgressOptions, Check) {
  ProgressOptions o;
  EXPECT_NO_THROW(o.Check());
  o.log_every_s = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.redraw_s = -1.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(ProgressOptions, FromTheTerminalAndTheEnvironment) {
  using D = ProgressDisplay;
  EXPECT_EQ(ResolveProgressOptions(false, true, nullptr, nullptr).display, D::kTerminal);
  EXPECT_EQ(ResolveProgressOptions(false, false, nullptr, nullptr).display, D::kLog);
  EXPECT_EQ(ResolveProgressOptions(false, false, "", nullptr).display, D::kLog);
  EXPECT_EQ(ResolveProgressOptions(false, true, "auto", nullptr).display, D::kTerminal);
  EXPECT_EQ(ResolveProgressOptions(true, true, nullptr, nullptr).display, D::kOff);
  EXPECT_EQ(ResolveProgressOptions(true, false, "log", nullptr).display, D::kOff);  // --quiet wins
  EXPECT_EQ(ResolveProgressOptions(false, true, "off", nullptr).display, D::kOff);
  EXPECT_EQ(ResolveProgressOptions(false, true, "log", nullptr).display, D::kLog);
  EXPECT_EQ(ResolveProgressOptions(false, false, "terminal", nullptr).display, D::kTerminal);
  EXPECT_EQ(ResolveProgressOptions(false, false, nullptr, nullptr).log_every_s, 30.0);
  EXPECT_EQ(ResolveProgressOptions(false, false, nullptr, "5").log_every_s, 5.0);
  EXPECT_EQ(ResolveProgressOptions(false, false, nullptr, "0.5").log_every_s, 0.5);
  try {
    ResolveProgressOptions(false, false, "tty", nullptr);
    FAIL() << "accepted SPARKSIM_PROGRESS=tty";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "SPARKSIM_PROGRESS");
    EXPECT_NE(std::string(e.what()).find("'tty'"), std::string::npos);
  }
  for (const char* bad : {"0", "-1", "abc", "5s", "inf", "nan"}) {
    try {
      ResolveProgressOptions(false, false, nullptr, bad);
      FAIL() << "accepted SPARKSIM_PROGRESS_EVERY=" << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), "SPARKSIM_PROGRESS_EVERY");
    }
  }
}

}  // namespace
}  // namespace sparksim
