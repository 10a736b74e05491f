#include "sparksim/harness/ablation.h"

#include <cstdio>
#include <filesystem>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/progress.h"
#include "sparksim/core/yaml_reader.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/harness/detector_pipeline.h"
#include "sparksim/harness/metrics.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/scene/random_frames.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

struct Row {
  std::string name;
  DetectorPipelineOptions options;
  std::optional<std::array<double, 4>> paper;
};

std::string F(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

bool IsAblationFile(const std::string& path) {
  YamlFile file = YamlFile::Load(path);
  return file.Root().Has("rows");
}

AblationResult RunAblation(const std::string& path, const std::string& out,
                           const std::string& asset, int threads, Progress* progress) {
  YamlFile file = YamlFile::Load(path);
  YamlMap root = file.Root();
  AblationResult result;
  result.name = root.Get<std::string>("name", fs::path(path).stem().string());
  const YamlMap frames = root.Map("frames");
  const std::string random = ResolveRelativeTo(path, frames.Require<std::string>("random"));
  const int count = frames.Require<int>("count");
  frames.Check(count > 0, "count", "must be positive");
  const std::uint64_t seed = static_cast<std::uint64_t>(frames.Get<int>("seed", 1));
  const CarAsset car = LoadCarAsset(asset);
  std::vector<Row> rows;
  for (const YamlMap& r : root.MapList("rows")) {
    Row row;
    row.name = r.Require<std::string>("name");
    r.Check(!row.name.empty() && row.name.find_first_of("/\\") == std::string::npos &&
                row.name != "." && row.name != ".." && row.name != "frames",
            "name", "must be a plain directory name (not 'frames')");
    for (const Row& earlier : rows) {
      r.Check(earlier.name != row.name, "name", "'" + row.name + "' is given twice");
    }
    DetectorPipelineOptions& o = row.options;
    try {
      o.detector =
          ParseDetectorSpec(r.Get<std::string>("detector", "oracle:paper_like"), "detector");
      r.Check(o.detector.kind == DetectorSpec::Kind::kOracle, "detector",
              "ablations run labels only: an oracle detector");
      o.oracle = LoadOracleOptions(ResolveOraclePreset(o.detector.argument, path));
    } catch (const InputError& e) {
      if (e.line() > 0) throw;
      r.Fail("detector", e.what());
    }
    o.pnp.t_vis = r.Get<double>("t_vis", 0.5);
    r.Check(o.pnp.t_vis >= 0.0 && o.pnp.t_vis <= 1.0, "t_vis", "must be in [0, 1]");
    const std::string method = r.Get<std::string>("pnp", "sqpnp");
    const std::optional<PnpMethod> m = ParsePnpMethod(method);
    r.Check(m.has_value(), "pnp", "'" + method + "' is not sqpnp, epnp, iterative or ransac");
    o.pnp.method = *m;
    try {
      o.pnp.subset = ParseKeypointSubset(r.Get<std::string>("subset", "all"), "subset");
    } catch (const InputError& e) {
      r.Fail("subset", e.what());
    }
    o.car = CarModelFromAsset(car);
    if (const std::optional<YamlMap> p = r.OptionalMap("paper")) {
      row.paper =
          std::array<double, 4>{p->Require<double>("kitti_ap"), p->Require<double>("nuscenes_ap"),
                                p->Require<double>("ate_m"), p->Require<double>("aoe_rad")};
    }
    rows.push_back(row);
  }
  root.Check(!rows.empty(), "rows", "needs at least one row");
  file.Finish();

  const std::unique_ptr<RandomFrames> source =
      LoadRandomFrames(random, RandomFramesLoadOptions::ForCar(car.dims));
  DatasetOptions d;
  d.out = (fs::path(out) / "frames").string();
  d.num_frames = count;
  d.seed = seed;
  d.formats.Add("yolo");
  d.labels_only = true;
  d.existing = ExistingOutput::kForce;
  d.threads = threads;
  d.progress = progress;
  // Progress lines named after the ablation ("<name>: dataset ...") and its rows
  // ("<name> <row>: detect ...").
  const std::string context = progress ? progress->context() : "";
  const auto set_context = [&](const std::string& name) {
    if (progress) progress->SetContext(context.empty() ? name : context + " " + name);
  };
  set_context(result.name);
  RunDataset(*source, random, asset, d);
  result.frames = count;

  for (const Row& row : rows) {
    DetectRunOptions run;
    run.frames_dir = d.out;
    run.out = (fs::path(out) / row.name).string();
    run.threads = threads;
    run.force = true;
    run.keep_results = true;
    run.progress = progress;
    set_context(result.name + " " + row.name);
    const DetectRunResult r = DetectFrames(row.options, run);
    AblationRowResult out_row;
    out_row.name = row.name;
    out_row.detector = row.options.detector.Describe();
    out_row.metrics = Evaluate(EvalFramesOf(r));
    out_row.pnp_us_per_detection = r.pnp_us_per_detection();
    out_row.paper = row.paper;
    result.rows.push_back(out_row);
  }
  if (progress) progress->SetContext(context);
  WriteTextAtomically((fs::path(out) / "ablation.md").string(), AblationMarkdown(result));
  WriteTextAtomically((fs::path(out) / "ablation.csv").string(), AblationCsv(result));
  return result;
}

namespace {

// The ablation's metrics: the paper's four, then the detection rate. Paper values, where a row
// has them, go beside the first four.
constexpr std::string_view kAblationColumns[] = {"kitti_bev_ap_r40", "nuscenes_ap", "ate_m",
                                                 "aoe_rad", "detection_rate"};

}  // namespace

std::string AblationMarkdown(const AblationResult& r) {
  std::string md = "Ablation `" + r.name + "`: " + std::to_string(r.frames) +
                   " random frames (labels only). Paper values (SPARK, Table, real data) in "
                   "brackets.\n\n"
                   "| row " +
                   MetricColumns(kAblationColumns) +
                   " PnP us/det |\n|---|---|---|---|---|---|---|\n";
  for (const AblationRowResult& row : r.rows) {
    const BinScores scores{&row.metrics, nullptr};
    md += "| ";
    md += row.name;
    md += " |";
    for (std::size_t i = 0; i < std::size(kAblationColumns); ++i) {
      const Metric& metric = MetricNamed(kAblationColumns[i]);
      md += ' ';
      md += MetricText(metric, scores);
      if (row.paper && i < row.paper->size()) {
        md += " (";
        md += F(std::string(metric.format).c_str(), (*row.paper)[i]);
        md += ')';
      }
      md += " |";
    }
    md += ' ';
    md += F("%.1f", row.pnp_us_per_detection);
    md += " |\n";
  }
  return md;
}

std::string AblationCsv(const AblationResult& r) {
  std::string csv = "row,detector";
  for (std::string_view key : kAblationColumns) {
    csv += ',';
    csv += key;
  }
  csv += ",pnp_us_per_detection\n";
  for (const AblationRowResult& row : r.rows) {
    csv += row.name;
    csv += ',';
    csv += row.detector;
    for (std::string_view key : kAblationColumns) {
      csv += ',';
      csv += F("%.6g", MetricNamed(key).value({&row.metrics, nullptr}));
    }
    csv += ',';
    csv += F("%.6g", row.pnp_us_per_detection);
    csv += '\n';
  }
  return csv;
}

}  // namespace sparksim
