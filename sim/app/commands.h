// Subcommands of the `sparksim` binary. Each Register* adds one subcommand (with its
// options) to the app and installs its callback; the callback returns the exit code
// through `exit_code` (0 ok, 1 a check or expectation failed; bad input throws InputError,
// which main turns into exit code 2).
#pragma once

#include <CLI/CLI.hpp>

namespace sparksim {

void RegisterAssetCommands(CLI::App& app, int& exit_code);
void RegisterRenderCommand(CLI::App& app, int& exit_code);
void RegisterExportSceneCommand(CLI::App& app, int& exit_code);
void RegisterBenchCommand(CLI::App& app, int& exit_code);
void RegisterDatasetCommand(CLI::App& app, int& exit_code);
void RegisterDetectCommand(CLI::App& app, int& exit_code);
void RegisterRunCommand(CLI::App& app, int& exit_code);
void RegisterSweepCommand(CLI::App& app, int& exit_code);
void RegisterEvalCommand(CLI::App& app, int& exit_code);
void RegisterModelCommand(CLI::App& app, int& exit_code);

}  // namespace sparksim
