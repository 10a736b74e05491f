// `sparksim eval --gt DIR --det DIR --out DIR`: scores KITTI-format detections from any
// pipeline against KITTI-format ground truth (sparksim/detector/evaluation.h). Every
// `NAME.txt` of --gt is a frame; --det/NAME.txt holds its detections (16 columns, the score
// last; a missing file: no detections). A --det/NAME.txt without a ground-truth frame is an
// error (a wrong directory or a renamed frame would otherwise score as if nothing were amiss).
// Classes as the KITTI devkit treats them for cars (names compared case-insensitively): `Car`
// lines are the ground truth and the detections; `Van` ground truths may be matched by a
// detection without a TP or an FP in KITTI AP (the neighbouring class) and `DontCare` regions
// excuse the unmatched detections on them; nuScenes AP, ATE and AOE count `Car` alone; other
// types are left out.
// Writes OUT/metrics.json (overall and per bin) and OUT/metrics.md, and prints the overall
// line.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "eval_report.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/detector/evaluation.h"
#include "sparksim/detector/kitti_io.h"
#include "sparksim/harness/scenario_run.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

struct EvalArgs {
  std::string gt, det, out;
};

std::vector<KittiObject> ReadKitti(const fs::path& path) {
  try {
    return ParseKittiLabelText(ReadFile(path.string()));
  } catch (const KittiParseError& e) {
    throw InputError(path.string(), e.line, e.field, e.what());
  }
}

// The names (stems) of the NAME.txt files of `dir`, sorted.
std::vector<fs::path> TextFiles(const std::string& dir) {
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".txt") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

bool TypeIs(const KittiObject& o, const char* name) { return KittiTypeIs(o.type, name); }

void RunEval(const EvalArgs& a) {
  CheckInput(fs::is_directory(a.gt), a.gt, 0, "--gt", "not a directory");
  CheckInput(fs::is_directory(a.det), a.det, 0, "--det", "not a directory");
  const std::vector<fs::path> files = TextFiles(a.gt);
  CheckInput(!files.empty(), a.gt, 0, "--gt", "holds no KITTI label files (NAME.txt)");
  std::vector<std::string> orphans;
  for (const fs::path& det : TextFiles(a.det)) {
    if (!fs::exists(fs::path(a.gt) / det.filename())) orphans.push_back(det.filename().string());
  }
  if (!orphans.empty()) {
    std::string names;
    for (std::size_t i = 0; i < orphans.size() && i < 3; ++i) names += (i ? ", " : "") + orphans[i];
    if (orphans.size() > 3) names += ", ...";
    throw InputError(a.det, 0, "--det",
                     std::to_string(orphans.size()) + " detection file(s) have no ground-truth "
                     "frame in " + a.gt + ": " + names);
  }
  std::vector<EvalFrame> frames;
  int detection_files = 0;
  for (const fs::path& gt : files) {
    EvalFrame f;
    f.name = gt.stem().string();
    for (const KittiObject& o : ReadKitti(gt)) {
      if (TypeIs(o, "Car")) {
        f.ground_truth.push_back(EvalGroundTruthFromKitti(o));
      } else if (TypeIs(o, "Van")) {
        f.kitti_neighbours.push_back(EvalGroundTruthFromKitti(o));
      } else if (TypeIs(o, "DontCare")) {
        f.kitti_dont_care.push_back(o.bbox);
      }
    }
    const fs::path det = fs::path(a.det) / gt.filename();
    if (fs::exists(det)) {
      ++detection_files;
      for (const KittiObject& o : ReadKitti(det)) {
        CheckInput(o.score.has_value(), det.string(), o.line, "score",
                   "detections need the 16th column (score)");
        if (TypeIs(o, "Car")) f.detections.push_back(EvalDetectionFromKitti(o));
      }
    }
    frames.push_back(std::move(f));
  }
  WriteEvalReport(frames, "every Car line of the label files (Van and DontCare as the devkit)",
                  a.out, {{"frames_with_detection_files", detection_files}}, "",
                  {"visible_keypoints"});  // unknown in KITTI files
}

}  // namespace

void RegisterEvalCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score KITTI-format detections: KITTI BEV AP R40, nuScenes AP, ATE, AOE, bins");
  cmd->add_option("--gt", a->gt, "Ground-truth label_2 directory (NAME.txt)")->required();
  cmd->add_option("--det", a->det, "Detections directory (NAME.txt with scores)")->required();
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->callback([a, &exit_code] {
    RunEval(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
