// `sparksim run S.yaml | DIR`: scenario regression (sparksim/scenario_run.h). Each scenario
// is labelled (rendered unless --labels-only), detected, scored and checked against its
// `expect:` block; with a directory, every scenario in it, each into OUT/<name>/, and
// OUT/summary.md; with --junit FILE, the checks as JUnit XML. Exit code 1 when any expectation
// fails.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "detector_args.h"
#include "option_flags.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/progress.h"
#include "sparksim/harness/metrics.h"
#include "sparksim/harness/scenario_run.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

struct RunArgs {
  std::string input;
  std::string out;
  bool labels_only = false;
  double resolution_scale = 1.0;
  int spp = 1;
  int edge_spp = 16;
  std::uint64_t seed = 0;
  int threads = 0;
  DetectorArgs detector;
  bool detector_given = false;
  std::string junit;  // --junit FILE
  bool quiet = false;
};

int RunCommand(const RunArgs& a) {
  ScenarioRunOptions o;
  o.asset = FindData(a.detector.asset);
  DetectorArgs detector = a.detector;
  if (!a.detector_given) detector.detector = "oracle:paper_like";  // unless the scenario says
  o.detector = DetectorOptionsFromArgs(detector);
  o.detector_from_scenario = !a.detector_given;
  o.labels_only = a.labels_only;
  o.resolution_scale = a.resolution_scale;
  o.render.spp = a.spp;
  o.render.edge_spp = a.edge_spp;
  o.seed = a.seed;
  o.threads = a.threads;
  ScenarioRunOptions check = o;
  check.out = a.out;
  try {
    check.Check();
  } catch (const OptionError& e) {
    ThrowAsFlag(e);
  }
  const bool many = fs::is_directory(a.input);
  const std::vector<std::string> files =
      many ? ScenarioFilesIn(a.input) : std::vector<std::string>{a.input};
  constexpr std::string_view kSummaryColumns[] = {"kitti_bev_ap_r40", "nuscenes_ap", "ate_m",
                                                  "aoe_rad"};
  std::string summary = "| scenario | frames | detector " + MetricColumns(kSummaryColumns) +
                        " result |\n|---|---|---|---|---|---|---|---|\n";
  int failed = 0;
  std::vector<ScenarioReport> reports;
  Progress progress(StderrProgressOptions(a.quiet), std::cerr);
  o.progress = &progress;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string& file = files[i];
    ScenarioRunOptions one = o;
    const std::string name = fs::path(file).stem().string();
    one.out = many ? (fs::path(a.out) / name).string() : a.out;
    progress.SetContext(many ? "run " + std::to_string(i + 1) + "/" + std::to_string(files.size()) +
                                   " " + name
                             : "run " + name);
    const ScenarioReport r = RunScenario(file, one);
    std::cout << ScenarioReportTable(r) << std::flush;
    failed += !r.passed;
    reports.push_back(r);
    summary += "| " + r.scenario + " | " + std::to_string(r.frames) + " | " + r.detector + " " +
               MetricCells({&r.overall, nullptr}, kSummaryColumns, /*line=*/true) + " " +
               (r.passed ? "pass" : "**FAIL**") + " |\n";
  }
  if (!a.junit.empty()) WriteTextAtomically(a.junit, ScenarioReportsJUnit(reports));
  if (many) {
    WriteTextAtomically((fs::path(a.out) / "summary.md").string(), summary);
    std::cout << files.size() - failed << " of " << files.size() << " scenarios passed; reports in "
              << a.out << "/<scenario>/report.md\n";
  } else {
    std::cout << "report: " << a.out << "/report.md\n";
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace

void RegisterRunCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Scenario regression: label/render, detect, evaluate, check the expect: block");
  cmd->add_option("scenario", a->input, "A scenario YAML, or a directory of them")->required();
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->add_option("--junit", a->junit,
                  "Also write the checks as JUnit XML to this file (one test case per check)");
  cmd->add_flag("--labels-only", a->labels_only,
                "No images (except for a network detector, which needs them)");
  cmd->add_option("--resolution-scale", a->resolution_scale, "Rendered frames: image scale")
      ->capture_default_str();
  cmd->add_option("--spp", a->spp, "Rendered frames: samples per pixel")->capture_default_str();
  cmd->add_option("--edge-spp", a->edge_spp, "Rendered frames: samples per pixel at edges")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed (oracle noise, anti-aliasing)")
      ->check(SeedValidator())
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  AddQuietFlag(*cmd, a->quiet);
  AddDetectorOptions(*cmd, a->detector);
  cmd->get_option("--detector")
      ->description(
          "oracle[:PRESET|:FILE.yaml] or onnx:MODEL.onnx (default: the scenario's "
          "expect.detector, else oracle:paper_like)");
  cmd->callback([a, cmd, &exit_code] {
    a->detector_given = cmd->count("--detector") > 0;
    exit_code = RunCommand(*a);
  });
}

}  // namespace sparksim
