// `sparksim sweep SWEEP.yaml --out DIR`: a sensitivity sweep (sparksim/sweep.h): DIR/sweep.csv,
// then DIR/plots/*.png from tools/plot_sweep.py when Debian's python3-matplotlib is installed.
// A file with a `rows` key is an ablation (sparksim/ablation.h): DIR/ablation.md and .csv.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "option_flags.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/progress.h"
#include "sparksim/harness/ablation.h"
#include "sparksim/harness/sweep.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string config;
  std::string out;
  std::string asset = "assets/eav24/eav24.glb";
  int threads = 0;
  bool no_plots = false;
  bool save_frames = false;
  bool quiet = false;
};

// Single-quoted for /bin/sh.
std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void Plot(const std::string& csv, const std::string& plots) {
  const std::string script = FindData("tools/plot_sweep.py");
  if (!fs::exists(script) || !fs::exists("/usr/bin/python3") ||
      std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0) {
    std::cerr << "sweep: no plots (needs /usr/bin/python3 with matplotlib and " << script << ")\n";
    return;
  }
  const std::string command =
      "/usr/bin/python3 " + Quote(script) + " " + Quote(csv) + " --out " + Quote(plots);
  if (std::system(command.c_str()) != 0) std::cerr << "sweep: plotting failed: " << command << "\n";
}

void RunSweepCommand(const SweepArgs& a) {
  CheckInput(a.threads >= 0, "", 0, "--threads", "must be >= 0");
  Progress progress(StderrProgressOptions(a.quiet), std::cerr);
  const std::string asset = FindData(a.asset);
  if (IsAblationFile(a.config)) {
    const AblationResult r = RunAblation(a.config, a.out, asset, a.threads, &progress);
    std::cout << AblationMarkdown(r) << "-> " << a.out << "/ablation.md\n";
    return;
  }
  const SweepConfig config = LoadSweep(a.config);
  SweepOptions o;
  o.asset = asset;
  o.threads = a.threads;
  o.progress = &progress;
  if (a.save_frames) o.frames_dir = (fs::path(a.out) / "frames").string();
  const auto start = std::chrono::steady_clock::now();
  const SweepResult result = RunSweep(config, o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string csv = (fs::path(a.out) / "sweep.csv").string();
  WriteTextAtomically(csv, SweepCsv(result));
  std::cerr << "sweep " << config.name << ": " << result.cells.size() << " cells, "
            << result.pose_evaluations << " pose evaluations in " << seconds << " s -> " << csv
            << "\n";
  if (!a.no_plots) Plot(csv, (fs::path(a.out) / "plots").string());
}

}  // namespace

void RegisterSweepCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Pose errors over a grid of range, heading, noise, t_vis, PnP method, calibration");
  cmd->add_option("config", a->config,
                  "Sweep YAML (keys: sim/harness/include/sparksim/harness/sweep.h)")
      ->required();
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->add_option("--asset", a->asset, "Car asset")->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "Only sweep.csv");
  AddQuietFlag(*cmd, a->quiet);
  cmd->add_flag("--save-frames", a->save_frames,
                "With a network: each cell's rendered frames into OUT/frames/GGGGGG_rR/ "
                "(rgb.jpg, labels.json)");
  cmd->callback([a, &exit_code] {
    RunSweepCommand(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
