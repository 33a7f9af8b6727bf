// The single `sail` executable: one subcommand per product capability.
#include <iostream>

#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/common/process.h"

int main(int argc, char** argv) {
  sail::TuneAllocator();
  CLI::App app{
      "sail-sim: run imitation-learned robot policies faster than their demonstrations, and "
      "rehearse them on a simulated robot with real-world latencies."};
  app.require_subcommand(1);
  sail::cli::RegisterModelCommand(app);
  sail::cli::RegisterServerCommand(app);
  sail::cli::RegisterClientCommand(app);
  sail::cli::RegisterRenderCommand(app);
  sail::cli::RegisterDemoCommands(app);
  sail::cli::RegisterLabelCommand(app);
  sail::cli::RegisterTrainCommand(app);
  sail::cli::RegisterProbeCommand(app);
  sail::cli::RegisterPackCommand(app);
  sail::cli::RegisterRolloutCommand(app);
  sail::cli::RegisterEvalCommands(app);
  sail::cli::RegisterSweepCommand(app);
  sail::cli::RegisterMonitorCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const sail::Error& e) {
    std::cerr << "sail: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
