// sparksim: the SPARK simulation harness command line. See `sparksim --help` and the CLI
// contract in DESIGN.md: exit 0 on success, 1 when a check or expectation fails, 2 on bad
// input (with file, line and key) or an output that cannot be written (naming the path); a
// run stopped by SIGINT or SIGTERM removes its temporary files and dies of the signal.
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "sparksim/core/error.h"
#include "sparksim/core/interrupt.h"
#include "sparksim/geometry/option_error.h"

int main(int argc, char** argv) {
  CLI::App app{"sparksim: synthetic data and simulation harness for SPARK 3D pose estimation"};
  app.require_subcommand(1);
  int exit_code = 0;
  sparksim::RegisterAssetCommands(app, exit_code);
  sparksim::RegisterRenderCommand(app, exit_code);
  sparksim::RegisterExportSceneCommand(app, exit_code);
  sparksim::RegisterDatasetCommand(app, exit_code);
  sparksim::RegisterDetectCommand(app, exit_code);
  sparksim::RegisterRunCommand(app, exit_code);
  sparksim::RegisterSweepCommand(app, exit_code);
  sparksim::RegisterEvalCommand(app, exit_code);
  sparksim::RegisterModelCommand(app, exit_code);
  sparksim::RegisterBenchCommand(app, exit_code);
  sparksim::InstallInterruptHandlers();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const sparksim::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const sparksim::OptionError& e) {
    std::cerr << "error: option '" << e.key() << "': " << e.message() << "\n";
    return 2;
  } catch (const sparksim::OutputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the system refuses (a file where a directory must be, /proc, no permission).
    std::cerr << "error: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 2;
  } catch (const sparksim::Interruption& e) {
    std::cerr
        << "interrupted: no partial file was left behind (a dataset run completes with --resume)\n";
    sparksim::DieOfSignal(e.signal());
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 3;
  }
  return exit_code;
}
