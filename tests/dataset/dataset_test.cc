// Dataset generation end to end (sim/dataset/include/sparksim/dataset/dataset.h): a small random
// dataset in all three formats, validated file by file against its labels.json; thread-count
// determinism; the refusal rules.
#include "sparksim/dataset/dataset.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/frame_dir.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/kitti_format.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/io/yolo_format.h"
#include "sparksim/scene/random_frames.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SPARKSIM_SOURCE_DIR;
const std::string kConfig = kSource + "/scenarios/random_default.yaml";
const std::string kAsset = kSource + "/assets/eav24/eav24.glb";

std::string ScratchDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_dataset_test." + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  return dir.string();
}

const RandomFrames& Source() {
  static const std::unique_ptr<RandomFrames> source = [] {
    return LoadRandomFrames(kConfig, RandomFramesLoadOptions::ForCar(LoadCarAsset(kAsset).dims));
  }();
  return *source;
}

DatasetOptions SmallOptions(const std::string& out, std::int64_t frames) {
  DatasetOptions o;
  o.out = out;
  o.num_frames = frames;
  o.seed = 5;
  o.formats = ParseDatasetFormats("yolo,kitti,coco");
  o.resolution_scale = 0.2;  // 384 x 216: cheap, and every label path still runs
  return o;
}

// Every regular file below `dir`, relative path -> contents.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string path = fs::relative(e.path(), dir).string();
    if (path.rfind(".sparksim", 0) == 0) continue;  // the run's state, not the dataset
    if (e.is_regular_file()) files[path] = ReadFile(e.path());
  }
  return files;
}

// The validator: every YOLO label file parses back, has one row per car in view, values in
// range, and matches labels.json to 1e-6 (normalised); the images exist at the camera's size;
// COCO and KITTI hold the same cars; the manifest lists every frame.
TEST(Dataset, EveryFormatMatchesLabelsJson) {
  const std::string out = ScratchDir("formats");
  const DatasetOptions o = SmallOptions(out, 24);
  const DatasetRunStats stats = RunDataset(Source(), kConfig, kAsset, o);
  EXPECT_EQ(stats.frames_written, 24);
  EXPECT_TRUE(stats.finalized);

  std::int64_t cars_in_view = 0, keypoints_checked = 0;
  std::map<std::string, int> split_cars;
  for (std::int64_t k = 0; k < o.num_frames; ++k) {
    const std::string name = FrameName(k, o.num_frames);
    const FrameLabels labels = FrameLabelsFromJson(ReadFile(out + "/gt/" + name + ".json"));
    ASSERT_EQ(labels.frame, k);
    ASSERT_FALSE(labels.split.empty());
    const int w = labels.camera.width, h = labels.camera.height;
    EXPECT_EQ(w, 384);
    EXPECT_EQ(h, 216);
    const Image<std::uint8_t> image =
        ReadImageU8(out + "/images/" + labels.split + "/" + name + ".jpg");
    EXPECT_EQ(image.width, w);
    EXPECT_EQ(image.height, h);

    const std::vector<YoloLabel> rows =
        ParseYoloLabelText(ReadFile(out + "/labels/" + labels.split + "/" + name + ".txt"));
    std::vector<const CarLabel*> in_view;
    for (const CarLabel& c : labels.cars) {
      if (c.in_view) in_view.push_back(&c);
    }
    ASSERT_EQ(rows.size(), in_view.size()) << name;
    cars_in_view += static_cast<std::int64_t>(in_view.size());
    split_cars[labels.split] += static_cast<int>(in_view.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const YoloLabel& r = rows[i];
      const CarLabel& c = *in_view[i];
      EXPECT_EQ(r.class_id, 0);
      EXPECT_NEAR(r.cx, 0.5 * (c.box2d[0] + c.box2d[2] + 1.0) / w, 1e-6);
      EXPECT_NEAR(r.cy, 0.5 * (c.box2d[1] + c.box2d[3] + 1.0) / h, 1e-6);
      EXPECT_NEAR(r.w, (c.box2d[2] - c.box2d[0]) / w, 1e-6);
      EXPECT_NEAR(r.h, (c.box2d[3] - c.box2d[1]) / h, 1e-6);
      for (double v : {r.cx, r.cy, r.w, r.h}) {
        EXPECT_GE(v, 0.0);
        EXPECT_LE(v, 1.0);
      }
      for (int j = 0; j < kNumKeypoints; ++j) {
        const YoloKeypoint& p = r.keypoints[j];
        const KeypointLabel& kp = c.keypoints[j];
        EXPECT_EQ(p.v, kp.vis);
        if (kp.vis == kOutside) {
          EXPECT_EQ(p.x, 0.0);
          EXPECT_EQ(p.y, 0.0);
        } else {
          EXPECT_NEAR(p.x, (kp.uv.x() + 0.5) / w, 1e-6);
          EXPECT_NEAR(p.y, (kp.uv.y() + 0.5) / h, 1e-6);
          EXPECT_GE(p.x, 0.0);
          EXPECT_LE(p.x, 1.0);
          ++keypoints_checked;
        }
      }
    }

    // KITTI: the rectified camera's labels, one line per car in that view.
    const FrameLabels kitti = FrameLabelsFromJson(ReadFile(out + "/kitti/gt/" + name + ".json"));
    EXPECT_TRUE(kitti.camera.dist.empty() ||
                std::all_of(kitti.camera.dist.begin(), kitti.camera.dist.end(),
                            [](double d) { return d == 0.0; }));
    int kitti_in_view = 0;
    for (const CarLabel& c : kitti.cars) kitti_in_view += c.in_view ? 1 : 0;
    EXPECT_EQ(ParseKittiLabelText(ReadFile(out + "/kitti/label_2/" + name + ".txt")).size(),
              static_cast<std::size_t>(kitti_in_view));
    EXPECT_TRUE(fs::exists(out + "/kitti/image_2/" + name + ".png"));
    EXPECT_TRUE(fs::exists(out + "/kitti/calib/" + name + ".txt"));
  }
  EXPECT_GT(cars_in_view, 24);
  EXPECT_GT(keypoints_checked, 24 * 9);

  // COCO: one annotation per car in view, per split.
  for (const auto& [split, n] : split_cars) {
    const nlohmann::json coco =
        nlohmann::json::parse(ReadFile(out + "/annotations/keypoints_" + split + ".json"));
    EXPECT_EQ(coco.at("annotations").size(), static_cast<std::size_t>(n)) << split;
    EXPECT_EQ(coco.at("categories").at(0).at("keypoints").size(), 9u);
    for (const auto& image : coco.at("images")) {
      EXPECT_TRUE(fs::exists(out + "/" + image.at("file_name").get<std::string>()));
    }
  }
  // Manifest and data.yaml.
  const nlohmann::json manifest = nlohmann::json::parse(ReadFile(out + "/manifest.json"));
  EXPECT_EQ(manifest.at("frames").size(), 24u);
  EXPECT_EQ(manifest.at("config").at("seed"), 5);
  const std::string yaml = ReadFile(out + "/data.yaml");
  EXPECT_NE(yaml.find("kpt_shape: [9, 3]"), std::string::npos);
  EXPECT_NE(yaml.find("flip_idx: [1, 0, 3, 2, 4, 6, 5, 8, 7]"), std::string::npos);
  EXPECT_NE(yaml.find("path: \"" + fs::absolute(out).lexically_normal().string() + "\""),
            std::string::npos);
}

TEST(Dataset, ByteIdenticalForOneAndTwoThreads) {
  std::map<std::string, std::string> trees[2];
  for (int threads : {1, 2}) {
    const std::string out = ScratchDir("threads" + std::to_string(threads));
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    DatasetOptions o = SmallOptions(out, 8);
    o.overlay = true;
    RunDataset(Source(), kConfig, kAsset, o);
    trees[threads - 1] = Tree(out);
    trees[threads - 1].erase("data.yaml");  // holds the (different) absolute path
  }
  ASSERT_EQ(trees[0].size(), trees[1].size());
  EXPECT_GT(trees[0].size(), 60u);
  for (const auto& [path, bytes] : trees[0]) {
    ASSERT_TRUE(trees[1].count(path)) << path;
    EXPECT_TRUE(trees[1].at(path) == bytes) << path << " differs between 1 and 2 threads";
  }
}

TEST(Dataset, LabelsOnlyWritesTheSameLabelsWithoutImages) {
  const std::string images = ScratchDir("with_images");
  const std::string labels_only = ScratchDir("labels_only");
  DatasetOptions o = SmallOptions(images, 6);
  RunDataset(Source(), kConfig, kAsset, o);
  o.out = labels_only;
  o.labels_only = true;
  RunDataset(Source(), kConfig, kAsset, o);
  EXPECT_FALSE(fs::exists(labels_only + "/images"));
  EXPECT_FALSE(fs::exists(labels_only + "/kitti/image_2"));
  for (std::int64_t k = 0; k < 6; ++k) {
    const std::string name = FrameName(k, 6);
    const FrameLabels a = FrameLabelsFromJson(ReadFile(images + "/gt/" + name + ".json"));
    const FrameLabels b = FrameLabelsFromJson(ReadFile(labels_only + "/gt/" + name + ".json"));
    ASSERT_EQ(a.cars.size(), b.cars.size());
    for (std::size_t i = 0; i < a.cars.size(); ++i) {
      EXPECT_EQ(a.cars[i].box2d, b.cars[i].box2d);
      for (int j = 0; j < kNumKeypoints; ++j) {
        EXPECT_EQ(a.cars[i].keypoints[j].uv, b.cars[i].keypoints[j].uv);
        EXPECT_EQ(a.cars[i].keypoints[j].vis, b.cars[i].keypoints[j].vis);
      }
    }
    // The YOLO rows come from the amodal box and keypoints only: identical files.
    EXPECT_EQ(ReadFile(images + "/labels/" + a.split + "/" + name + ".txt"),
              ReadFile(labels_only + "/labels/" + b.split + "/" + name + ".txt"));
  }
}

// --pack: the per-frame labels.json of consecutive frames, one per line of gt/PPPPPP.jsonl
// (the last pack shorter). Every line reads back to the same labels as the unpacked run's
// file, byte for byte once written indented; the format files and the COCO annotations are the
// same bytes; shards own whole packs and, merged, equal the unsharded packed run; a pack
// removed (a run killed before its completion mark) is redone by --resume; the frames are
// found and read back by the readers of `detect`.
TEST(Dataset, PackedLabelsEqualThePerFrameFiles) {
  constexpr std::int64_t kFrames = 23;
  const std::string plain = ScratchDir("pack_plain");
  const std::string packed = ScratchDir("pack_packed");
  DatasetOptions o = SmallOptions(plain, kFrames);
  o.labels_only = true;
  RunDataset(Source(), kConfig, kAsset, o);
  o.out = packed;
  o.pack = 5;
  RunDataset(Source(), kConfig, kAsset, o);

  const auto trees = std::make_pair(Tree(plain), Tree(packed));
  std::set<std::string> packs;
  for (const auto& [path, bytes] : trees.second) {
    if (path.rfind("gt/", 0) == 0) packs.insert(path);
  }
  EXPECT_EQ(packs, (std::set<std::string>{"gt/000000.jsonl", "gt/000005.jsonl", "gt/000010.jsonl",
                                          "gt/000015.jsonl", "gt/000020.jsonl"}));
  for (const char* dir : {"gt", "kitti/gt"}) {
    for (std::int64_t k = 0; k < kFrames; ++k) {
      const LabelsLocation at = FrameLabelsLocation(k, kFrames, o.pack, dir);
      EXPECT_EQ(at.line, k % 5 + 1);
      std::istringstream lines(trees.second.at(at.file));
      std::string line;
      for (int i = 0; i < at.line; ++i) std::getline(lines, line);
      const std::string file = std::string(dir) + "/" + FrameName(k, kFrames) + ".json";
      EXPECT_EQ(FrameLabelsToJson(FrameLabelsFromJson(line)), trees.first.at(file)) << file;
      EXPECT_EQ(line, FrameLabelsToJson(FrameLabelsFromJson(line), JsonLayout::kOneLine));
    }
  }
  // Everything but the labels files, dataset.json (its "pack") and the manifest (its file
  // names): the same bytes.
  std::size_t compared = 0;
  for (const auto& [path, bytes] : trees.first) {
    if (path.find("gt/") != std::string::npos || path == "dataset.json" ||
        path == "manifest.json" || path == "data.yaml") {
      continue;
    }
    ASSERT_TRUE(trees.second.count(path)) << path;
    EXPECT_TRUE(trees.second.at(path) == bytes) << path;
    ++compared;
  }
  EXPECT_GT(compared, 3 * kFrames);  // YOLO rows, KITTI labels and calibrations, COCO
  const nlohmann::json manifest = nlohmann::json::parse(trees.second.at("manifest.json"));
  EXPECT_EQ(manifest["frames"][7]["files"][0], "gt/000005.jsonl");
  EXPECT_EQ(manifest["frames"][7]["gt_line"], 3);
  // The manifest and the COCO files are written straight, in nlohmann's own layouts (numbers
  // aside: nlohmann prints about one double in 2500 with a longer, equally exact, text).
  const auto layout = [](const std::string& text) {
    return std::regex_replace(text, std::regex("-?[0-9][0-9.eE+-]*"), "#");
  };
  using Ordered = nlohmann::ordered_json;
  const std::string& manifest_text = trees.second.at("manifest.json");
  EXPECT_EQ(layout(Ordered::parse(manifest_text).dump(1) + "\n"), layout(manifest_text));
  const std::string& coco_text = trees.second.at("annotations/keypoints_train.json");
  EXPECT_EQ(layout(Ordered::parse(coco_text).dump()), layout(coco_text));

  // Shards of packs, merged, equal the unsharded run; then a lost pack is redone.
  const std::string sharded = ScratchDir("pack_sharded");
  o.out = sharded;
  for (int i = 0; i < 3; ++i) {
    o.shard = {i, 3};
    const DatasetRunStats stats = RunDataset(Source(), kConfig, kAsset, o);
    EXPECT_EQ(stats.frames_written, i == 0 ? 10 : (i == 1 ? 8 : 5));  // packs 0+3, 1+4, 2
  }
  MergeDataset(sharded);
  auto tree = Tree(sharded);
  tree.erase("data.yaml");
  auto expected = trees.second;
  expected.erase("data.yaml");
  EXPECT_TRUE(tree == expected);
  fs::remove(sharded + "/gt/000010.jsonl");
  try {
    MergeDataset(sharded);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), sharded);
    EXPECT_NE(std::string(e.what()).find("the pack at frame 10: gt/000010.jsonl: missing"),
              std::string::npos)
        << e.what();
  }
  o.shard = {};
  o.existing = ExistingOutput::kResume;
  const DatasetRunStats resumed = RunDataset(Source(), kConfig, kAsset, o);
  EXPECT_EQ(resumed.frames_written, 5);
  EXPECT_EQ(resumed.frames_skipped, kFrames - 5);
  tree = Tree(sharded);
  tree.erase("data.yaml");
  EXPECT_TRUE(tree == expected);

  // A changed pack is found by its record: named with its size against the recorded one.
  std::string text = ReadFile(sharded + "/gt/000005.jsonl");
  text.insert(text.find('\n') + 10, "#");
  WriteTextAtomically(sharded + "/gt/000005.jsonl", text);
  try {
    MergeDataset(sharded);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), sharded);
    EXPECT_NE(std::string(e.what()).find(
                  "the pack at frame 5: gt/000005.jsonl: " + std::to_string(text.size()) +
                  " bytes, recorded " + std::to_string(text.size() - 1)),
              std::string::npos)
        << e.what();
  }
}

// `detect`'s reader finds the frames of a packed dataset in order and reads each line.
TEST(Dataset, PackedFramesAreFoundAndRead) {
  const std::string packed = ScratchDir("pack_found");
  DatasetOptions o = SmallOptions(packed, 12);
  o.labels_only = true;
  o.formats = ParseDatasetFormats("yolo");
  o.pack = 4;
  RunDataset(Source(), kConfig, kAsset, o);
  const std::vector<FrameFiles> frames = FindFrames(packed);
  ASSERT_EQ(frames.size(), 12u);
  for (std::int64_t k = 0; k < 12; ++k) {
    EXPECT_EQ(frames[k].name, FrameName(k, 12));
    EXPECT_EQ(frames[k].labels_line, k % 4 + 1);
    EXPECT_EQ(ReadFrameLabels(frames[k]).frame, k);
  }
  EXPECT_EQ(ReadFrameLabels(frames[2]).frame, 2);  // out of order: the pack read again
}

// `detect` does not trust a pack that lost or gained a line, or was cut off.
TEST(Dataset, DamagedPacksAreErrorsForTheReader) {
  const std::string packed = ScratchDir("pack_damaged");
  DatasetOptions o = SmallOptions(packed, 8);
  o.labels_only = true;
  o.formats = ParseDatasetFormats("yolo");
  o.pack = 4;
  RunDataset(Source(), kConfig, kAsset, o);
  const std::string pack = packed + "/gt/000004.jsonl";
  const std::string text = ReadFile(pack);
  // A line missing: frame 5's place holds frame 6.
  const std::size_t second = text.find('\n') + 1, third = text.find('\n', second) + 1;
  WriteTextAtomically(pack, text.substr(0, second) + text.substr(third));
  std::vector<FrameFiles> frames = FindFrames(packed);
  try {
    for (const FrameFiles& f : frames) ReadFrameLabels(f);
    ADD_FAILURE() << "a pack with a line missing was read";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), pack);
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.key(), "frame");
  }
  // Cut off in its last line.
  WriteTextAtomically(pack, text.substr(0, text.size() - 20));
  try {
    FindFrames(packed);
    ADD_FAILURE() << "a torn pack was listed";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), pack);
    EXPECT_EQ(e.line(), 4);
  }
}

TEST(Dataset, FrameCountsAreBounded) {
  DatasetOptions o = SmallOptions(ScratchDir("bounded"), 1);
  o.num_frames = 1'000'000'000'000;
  try {
    o.Check();
    ADD_FAILURE() << "a trillion frames were accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "num_frames");
  }
}

// The random source, except that the frames in `failing` name no scene (an input error).
class FailingSource : public FrameSource {
 public:
  explicit FailingSource(std::set<std::int64_t> failing) : failing_(std::move(failing)) {}
  const std::vector<Scene>& scenes() const override { return Source().scenes(); }
  const CameraConfig& camera() const override { return Source().camera(); }
  std::int64_t num_frames() const override { return Source().num_frames(); }
  FramePlan Plan(std::int64_t frame, std::uint64_t seed) const override {
    FramePlan plan = Source().Plan(frame, seed);
    if (failing_.count(frame)) plan.scene = -1;
    return plan;
  }
  std::string ConfigJson() const override { return Source().ConfigJson(); }

 private:
  std::set<std::int64_t> failing_;
};

// A frame that fails stops the run with its error, while the units in flight beside it run to
// their end: every pack file left behind is whole (a loop cut short by the cancellation would
// write one with empty lines), and --resume then gives the uninterrupted run's files. Within
// a unit the first failing frame in frame order is the one reported, whichever thread met
// its error first.
TEST(Dataset, AFailedRunLeavesOnlyWholePacksAndNamesItsFirstBadFrame) {
  DatasetOptions o = SmallOptions(ScratchDir("fail_packed"), 600);
  o.labels_only = true;
  o.formats = ParseDatasetFormats("coco");
  o.pack = 50;
  try {
    RunDataset(FailingSource({62}), kConfig, kAsset, o);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 62 names no scene"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(o.out + "/manifest.json"));
  int packs = 0;
  for (const auto& [path, text] : Tree(o.out)) {
    if (path.rfind("gt/", 0) != 0 || path.find(".tmp.") != std::string::npos) continue;
    ++packs;
    const std::int64_t first = std::stoll(path.substr(3, 6));
    EXPECT_NE(first, 50) << "the failing frame's pack was written";
    std::istringstream lines(text);
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
      ASSERT_FALSE(line.empty()) << path << ": line " << n + 1 << " is empty";
      ASSERT_EQ(FrameLabelsFromJson(line).frame, first + n) << path;
      ++n;
    }
    EXPECT_EQ(n, 50) << path;
  }
  EXPECT_GE(packs, 1);  // the one before the failing one at least
  o.existing = ExistingOutput::kResume;
  RunDataset(Source(), kConfig, kAsset, o);
  DatasetOptions straight = o;
  straight.out = ScratchDir("fail_straight");
  straight.existing = ExistingOutput::kRefuse;
  RunDataset(Source(), kConfig, kAsset, straight);
  auto resumed = Tree(o.out), expected = Tree(straight.out);
  resumed.erase("data.yaml");
  expected.erase("data.yaml");
  EXPECT_TRUE(resumed == expected);

  // Unpacked: frames 10 and 40 of one unit of 64 fail (the second thread starts at 32, so it
  // usually meets its error first); frame 10 is named, every time.
  for (int run = 0; run < 5; ++run) {
    DatasetOptions u = SmallOptions(ScratchDir("fail_unpacked"), 64);
    u.labels_only = true;
    try {
      RunDataset(FailingSource({10, 40}), kConfig, kAsset, u);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("frame 10 names no scene"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Dataset, RefusesNonEmptyOrForeignDirectories) {
  const std::string out = ScratchDir("refuse");
  DatasetOptions o = SmallOptions(out, 2);
  o.labels_only = true;
  RunDataset(Source(), kConfig, kAsset, o);
  // Same configuration, no --resume: refused.
  EXPECT_THROW(RunDataset(Source(), kConfig, kAsset, o), InputError);
  // --resume with another seed: refused, naming dataset.json and the key.
  o.existing = ExistingOutput::kResume;
  o.seed = 6;
  try {
    RunDataset(Source(), kConfig, kAsset, o);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), out + "/dataset.json");
    EXPECT_EQ(e.key(), "seed");
  }
  // --resume with the same configuration: nothing to redo.
  o.seed = 5;
  const DatasetRunStats resumed = RunDataset(Source(), kConfig, kAsset, o);
  EXPECT_EQ(resumed.frames_written, 0);
  EXPECT_EQ(resumed.frames_skipped, 2);
  // --force with a file sparksim did not write: refused, naming it, and nothing deleted.
  o.existing = ExistingOutput::kForce;
  std::ofstream(out + "/stray.txt") << "x";
  try {
    RunDataset(Source(), kConfig, kAsset, o);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "--out");
    EXPECT_NE(std::string(e.what()).find("stray.txt"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::exists(out + "/stray.txt"));
  EXPECT_TRUE(fs::exists(out + "/gt/000001.json"));
  // --force on the dataset alone: starts again.
  fs::remove(out + "/stray.txt");
  EXPECT_EQ(RunDataset(Source(), kConfig, kAsset, o).frames_written, 2);
  // A directory holding something else: refused without --force.
  const std::string other = ScratchDir("other");
  fs::create_directories(other);
  std::ofstream(other + "/notes.txt") << "x";
  o.out = other;
  o.existing = ExistingOutput::kResume;
  EXPECT_THROW(RunDataset(Source(), kConfig, kAsset, o), InputError);
  // ... and with --force: a directory without dataset.json is never cleared.
  o.existing = ExistingOutput::kForce;
  EXPECT_THROW(RunDataset(Source(), kConfig, kAsset, o), InputError);
  EXPECT_TRUE(fs::exists(other + "/notes.txt"));
}

TEST(Dataset, ShardAndFormatParsing) {
  EXPECT_EQ(ParseShard("1/4").index, 1);
  EXPECT_EQ(ParseShard("1/4").count, 4);
  EXPECT_THROW(ParseShard("4/4"), std::invalid_argument);
  EXPECT_THROW(ParseShard("1/"), std::invalid_argument);
  EXPECT_THROW(ParseShard("a/2"), std::invalid_argument);
  const Shard s{1, 3};
  EXPECT_TRUE(s.Owns(4));
  EXPECT_FALSE(s.Owns(5));
  EXPECT_TRUE(s.Owns(10, 10));  // packs of 10: pack 1
  EXPECT_TRUE(s.Owns(19, 10));
  EXPECT_FALSE(s.Owns(20, 10));
  EXPECT_TRUE(s.Owns(49, 10));  // pack 4
  const DatasetFormats f = ParseDatasetFormats("kitti,yolo");
  EXPECT_EQ(f.names(), (std::vector<std::string>{"yolo", "kitti"}));  // registry order
  EXPECT_TRUE(f.Has("yolo") && f.Has("kitti") && !f.Has("coco"));
  EXPECT_THROW(ParseDatasetFormats("yolo,voc"), std::invalid_argument);
  EXPECT_EQ(FrameName(42, 100), "000042");
  EXPECT_EQ(FrameName(42, 10000001), "00000042");
}

}  // namespace
}  // namespace sparksim
