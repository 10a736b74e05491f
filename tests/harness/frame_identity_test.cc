// One frame, four commands: `sparksim render`, `dataset`, `run` and a network `sweep` cell
// make a frame through the same pipeline, so the same frame (scene, poses, frame number, seed,
// camera, render options) is the same image bytes from each of them.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "sparksim/asset/asset.h"
#include "sparksim/core/file_util.h"
#include "sparksim/harness/sweep.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

std::string Number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

void Write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

int Sparksim(const std::string& args, const fs::path& log) {
  const std::string command =
      std::string(SPARKSIM_BINARY) + " " + args + " >" + log.string() + " 2>&1";
  return std::system(command.c_str()) == 0 ? 0 : 1;
}

TEST(FrameIdentityTest, RenderDatasetRunAndSweepMakeTheSameImage) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_frame_identity." + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = Source("scenes/yas_marina_straight.yaml");
  const std::string asset = Source("assets/eav24/eav24.glb");
  // A small camera with distortion, mounted off the centre line.
  Write(dir / "camera.yaml",
        "width: 384\nheight: 216\nhfov_deg: 70\ndistortion: [-0.05, 0.01, 0.0005, -0.0003]\n"
        "vehicle_from_cam:\n  translation: [0.62, 0.16, 0.66]\n  pitch_deg: 1.5\n");
  // The sweep: one network cell, one repeat.
  Write(dir / "sweep.yaml", "scene: " + scene +
                                "\ncamera: camera.yaml\nego: {s: 100, d: 0.5}\nrange_m: [16]\n"
                                "heading_deg: [25]\nlateral_m: [1.5]\ndetector: onnx:" +
                                Source("assets/models/spark_tiny.onnx") +
                                "\nrepeats: 1\nseed: 3\nedge_spp: 9\n");
  const SweepConfig config = LoadSweep((dir / "sweep.yaml").string());
  const CarAsset car = LoadCarAsset(asset);
  const FramePlan cell = SweepCellPlan(config, car.dims, 0, 16.0, 25.0, 1.5);
  ASSERT_EQ(cell.cars.size(), 1u);
  const PlannedCar& opponent = cell.cars[0];
  // The same degrees become the same radians in the sweep, the CLI and the scenario parser.
  ASSERT_EQ(25.0 * std::numbers::pi / 180.0, opponent.pose.yaw);
  const std::string seed = std::to_string(SweepRepeatSeed(3, 0));
  // The scenario of that frame: frame 0 at t = 0.
  Write(dir / "scenario.yaml", "scene: " + scene +
                                   "\ncamera: camera.yaml\nrate_hz: 20\nduration_s: 0.05\n"
                                   "ego: {s: 100, d: 0.5}\nopponents:\n  - {s: " +
                                   Number(opponent.pose.s) + ", d: " + Number(opponent.pose.d) +
                                   ", yaw_deg: 25}\n");

  const std::string common = " --asset " + asset + " --edge-spp 9";
  ASSERT_EQ(Sparksim("render --scene " + scene + " --camera " + (dir / "camera.yaml").string() +
                         " --ego s=100,d=0.5 --car s=" + Number(opponent.pose.s) +
                         ",d=" + Number(opponent.pose.d) + ",yaw_deg=25 --frame 0 --seed " + seed +
                         " --format jpg" + common + " --out " + (dir / "render").string(),
                     dir / "render.log"),
            0)
      << ReadFile((dir / "render.log").string());
  ASSERT_EQ(
      Sparksim("dataset --scenario " + (dir / "scenario.yaml").string() + " --format yolo --seed " +
                   seed + common + " --out " + (dir / "dataset").string(),
               dir / "dataset.log"),
      0)
      << ReadFile((dir / "dataset.log").string());
  ASSERT_EQ(Sparksim("run " + (dir / "scenario.yaml").string() + " --seed " + seed + common +
                         " --out " + (dir / "run").string(),
                     dir / "run.log"),
            0)
      << ReadFile((dir / "run.log").string());
  ASSERT_EQ(
      Sparksim("sweep " + (dir / "sweep.yaml").string() + " --save-frames --no-plots --asset " +
                   asset + " --out " + (dir / "sweep").string(),
               dir / "sweep.log"),
      0)
      << ReadFile((dir / "sweep.log").string());

  const std::string rendered = ReadFile((dir / "render/rgb.jpg").string());
  EXPECT_GT(rendered.size(), 5000u);
  EXPECT_EQ(ReadFile((dir / "dataset/images/test/000000.jpg").string()), rendered);
  EXPECT_EQ(ReadFile((dir / "run/frames/images/test/000000.jpg").string()), rendered);
  EXPECT_EQ(ReadFile((dir / "sweep/frames/000000_r0/rgb.jpg").string()), rendered);
  // The labels too: render's and the sweep's are the same file; the dataset's adds the split.
  const std::string labels = ReadFile((dir / "render/labels.json").string());
  EXPECT_EQ(ReadFile((dir / "sweep/frames/000000_r0/labels.json").string()), labels);
  std::string gt = ReadFile((dir / "dataset/gt/000000.json").string());
  const std::string split = ",\n \"split\": \"test\"";
  ASSERT_NE(gt.find(split), std::string::npos);
  gt.erase(gt.find(split), split.size());
  EXPECT_EQ(gt, labels);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sparksim
