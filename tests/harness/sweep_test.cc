// Sensitivity sweeps (sim/harness/include/sparksim/harness/sweep.h): exact keypoints are exact in
// every cell, depth error grows with the square of range under constant pixel noise, and the sweep
// is deterministic over thread counts.
#include "sparksim/harness/sweep.h"

#include "sparksim/harness/ablation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "test_input_error.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SPARKSIM_SOURCE_DIR;

std::string WriteSweep(const std::string& name, const std::string& body) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_sweep_test." + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / (name + ".yaml");
  std::ofstream(path) << "scene: " << kSource
                      << "/scenes/yas_marina_straight.yaml\ncamera: " << kSource
                      << "/assets/cameras/eav24_front_left.yaml\n"
                      << body;
  return path.string();
}

SweepOptions Options(int threads = 0) {
  SweepOptions o;
  o.asset = kSource + "/assets/eav24/eav24.glb";
  o.threads = threads;
  return o;
}

TEST(Sweep, ZeroNoiseIsExactInEveryCell) {
  const SweepConfig c = LoadSweep(
      WriteSweep("zero",
                 "range_m: {from: 5, to: 120, step: 5}\nheading_deg: {from: 0, to: 345, step: 15}\n"
                 "lateral_m: [2.0]\nnoise_px: [0]\nrepeats: 1\n"));
  const SweepResult r = RunSweep(c, Options());
  ASSERT_EQ(r.cells.size(), 24u * 24u);
  int detected = 0;
  for (const SweepCell& cell : r.cells) {
    if (cell.visible_keypoints >= 4) {
      EXPECT_EQ(cell.detected, 1) << cell.range_m << " m " << cell.heading_deg << " deg";
    }
    if (cell.detected == 0) continue;
    ++detected;
    EXPECT_LT(cell.translation_p90, 0.01) << cell.range_m << " m " << cell.heading_deg << " deg";
    EXPECT_LT(cell.depth_p90, 0.01);
    EXPECT_LT(cell.yaw_p90_deg, 0.06);  // 1 mrad
  }
  EXPECT_GT(detected, 400);
}

// The rolling-shutter study's mechanics on exact keypoints: with the opponent moving with the
// ego and no turn, SPARK as published is exact at any readout; a turn of 0.5 rad/s under a 30 ms
// readout moves its poses sideways in proportion to range, and the row-time-aware PnP (the
// camera's rotation) takes that back to a few millimetres; no readout, no error.
TEST(Sweep, RollingShutterErrorsAndTheRowTimeAwarePnp) {
  const SweepConfig c = LoadSweep(WriteSweep(
      "motion", "range_m: [20, 80]\nheading_deg: [0]\nlateral_m: [2.0]\nrepeats: 1\n"
                "ego_speed_mps: [70]\nego_yaw_rate_deg_s: [0, 28.6479]\nreadout_ms: [0, 30]\n"
                "pnp_row_time: [off, rotation]\n"));
  const SweepResult r = RunSweep(c, Options());
  ASSERT_TRUE(r.motion);
  ASSERT_EQ(r.cells.size(), 2u * 2u * 2u * 2u);
  std::map<std::tuple<double, double, double, int>, double> errors;
  for (const SweepCell& cell : r.cells) {
    ASSERT_EQ(cell.detected, 1);
    errors[{cell.range_m, cell.ego_yaw_rate_deg_s, cell.readout_ms,
            static_cast<int>(cell.pnp_row_time)}] = cell.translation_median;
  }
  const auto error = [&](double range, double yaw_rate, double readout, int mode) {
    return errors.at({range, yaw_rate, readout, mode});
  };
  const int off = 0, rotation = 1;
  for (double range : {20.0, 80.0}) {
    EXPECT_LT(error(range, 0.0, 30.0, off), 1e-6);     // no relative motion
    EXPECT_LT(error(range, 28.6479, 0.0, off), 1e-6);  // a global shutter
    // What is left: the turning ego's velocity swings 7.5 mrad off the opponent's over 15 ms.
    EXPECT_LT(error(range, 28.6479, 30.0, rotation), 0.01);
  }
  EXPECT_GT(error(80.0, 28.6479, 30.0, off), 0.2);
  EXPECT_GT(error(80.0, 28.6479, 30.0, off), 2.5 * error(20.0, 28.6479, 30.0, off));
  const std::string csv = SweepCsv(r);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), SweepCsvHeader(true));
  EXPECT_NE(csv.find(",70,28.6479,0,30,rotation\n"), std::string::npos);
}

TEST(Sweep, DepthErrorGrowsWithTheSquareOfRange) {
  const SweepConfig c = LoadSweep(
      WriteSweep("noise",
                 "range_m: {from: 20, to: 120, step: 10}\nheading_deg: [40, 140, 220, 320]\n"
                 "lateral_m: [2.0]\nnoise_px: [1.0]\nrepeats: 60\nseed: 3\n"));
  const SweepResult r = RunSweep(c, Options());
  // Least squares of log(median depth error) on log(range), over the cells' median per range.
  std::map<double, std::vector<double>> by_range;
  for (const SweepCell& cell : r.cells) {
    ASSERT_GT(cell.detected, 30) << cell.range_m << " m " << cell.heading_deg << " deg";
    by_range[cell.range_m].push_back(cell.depth_median);
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (auto& [range, errors] : by_range) {
    std::sort(errors.begin(), errors.end());
    const double e = 0.5 * (errors[errors.size() / 2] + errors[(errors.size() - 1) / 2]);
    const double x = std::log(range), y = std::log(e);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  RecordProperty("depth_error_exponent", std::to_string(slope));
  std::printf("depth error ~ range^%.3f over 20-120 m (1 px noise)\n", slope);
  EXPECT_GT(slope, 1.6);
  EXPECT_LT(slope, 2.4);
}

TEST(Sweep, SameCellsWhateverTheThreadCount) {
  const SweepConfig c =
      LoadSweep(WriteSweep("threads",
                           "range_m: [10, 60, 110]\nheading_deg: [0, 90, 200]\nlateral_m: [-3, 2]\n"
                           "detector: paper_like\nt_vis: [0, 0.5]\npnp: [sqpnp, ransac]\n"
                           "focal_error: [0, 0.02]\nrepeats: 3\n"));
  const std::string one = SweepCsv(RunSweep(c, Options(1)));
  const std::string two = SweepCsv(RunSweep(c, Options(2)));
  EXPECT_EQ(one, two);
  EXPECT_EQ(std::count(one.begin(), one.end(), '\n'), 1 + 3 * 3 * 2 * 2 * 2 * 2);
}

TEST(Sweep, BadKeysNameFileLineAndKey) {
  const std::string bad = WriteSweep("bad", "range_m: [10]\nheadings_deg: [0]\n");
  ExpectInputError([&] { LoadSweep(bad); }, bad, 4, "headings_deg");
  const std::string step = WriteSweep("step", "range_m: {from: 5, to: 10, step: 0}\n");
  ExpectInputError([&] { LoadSweep(step); }, step, 3, "range_m.step");
  const std::string method = WriteSweep("method", "pnp: [sqpnp, dlt]\n");
  ExpectInputError([&] { LoadSweep(method); }, method, 3, "pnp", "dlt");
}

TEST(Sweep, TheShippedNetworkOnRenderedCells) {
  // Side views at 10 and 15 m: the network finds the car and PnP lifts it within the
  // sweep file's figures (docs/results.md: about 1 m at these ranges).
  const SweepConfig c = LoadSweep(WriteSweep(
      "network", "detector: onnx:" + kSource +
                     "/assets/models/spark_tiny.onnx\nrange_m: [10, 15]\nheading_deg: [90]\n"
                     "repeats: 1\nedge_spp: 4\n"));
  EXPECT_EQ(c.network_options.input_width, 512);  // from the model's sidecar
  EXPECT_EQ(c.network_options.input_height, 288);
  const SweepResult r = RunSweep(c, Options());
  ASSERT_EQ(r.cells.size(), 2u);
  for (const SweepCell& cell : r.cells) {
    SCOPED_TRACE(cell.range_m);
    EXPECT_EQ(cell.detected, 1);
    EXPECT_LT(cell.translation_median, 2.5);
    EXPECT_LT(cell.yaw_median_deg, 15.0);
  }
  // The network makes its own errors: an oracle's noise axis is refused.
  const std::string noise =
      WriteSweep("network_noise",
                 "detector: onnx:" + kSource + "/assets/models/spark_tiny.onnx\nnoise_px: [1]\n");
  ExpectInputError([&] { LoadSweep(noise); }, noise, 4, "noise_px", "network");
}

TEST(Ablation, RowNamesAreUniquePlainDirectoryNames) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_sweep_test." + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& rows) {
    const std::string path = (dir / (name + ".yaml")).string();
    std::ofstream(path) << "frames: {random: " << kSource
                        << "/scenarios/random_default.yaml, count: 2}\nrows:\n"
                        << rows;
    return path;
  };
  const std::string twice = write("twice", "  - name: a\n  - name: a\n");
  ExpectInputError(
      [&] { RunAblation(twice, (dir / "out").string(), kSource + "/assets/eav24/eav24.glb", 1); },
      twice, 4, "rows[1].name", "twice");
  const std::string escape = write("escape", "  - name: ../x\n");
  ExpectInputError(
      [&] { RunAblation(escape, (dir / "out").string(), kSource + "/assets/eav24/eav24.glb", 1); },
      escape, 3, "rows[0].name");
  EXPECT_FALSE(fs::exists(dir / "out"));  // refused before anything was written
}

}  // namespace
}  // namespace sparksim
