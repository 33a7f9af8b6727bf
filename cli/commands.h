// Each `sail` subcommand registers itself on the top-level CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace sail::cli {

void RegisterModelCommand(CLI::App& app);
void RegisterServerCommand(CLI::App& app);
void RegisterClientCommand(CLI::App& app);
void RegisterRenderCommand(CLI::App& app);
void RegisterDemoCommands(CLI::App& app);  // collect, dataset, replay
void RegisterTrainCommand(CLI::App& app);
void RegisterProbeCommand(CLI::App& app);
void RegisterPackCommand(CLI::App& app);
void RegisterSweepCommand(CLI::App& app);
void RegisterMonitorCommand(CLI::App& app);
void RegisterLabelCommand(CLI::App& app);
void RegisterEvalCommands(CLI::App& app);    // eval, demo
void RegisterRolloutCommand(CLI::App& app);  // rollout: a trained policy on seeds of its task

}  // namespace sail::cli
