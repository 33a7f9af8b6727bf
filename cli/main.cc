// The single `sail` executable: one subcommand per product capability.
#include <iostream>
#include <new>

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
  } catch (const std::bad_alloc&) {
    // A size read from an input that slipped past its bound check.
    std::cerr << "sail: error: out of memory (an input asked for more than this machine has; "
                 "please report which file and command)\n";
    return 1;
  } catch (const std::exception& e) {
    // Foreign exceptions (yaml-cpp, iostreams, c10, TorchScript) that no
    // input boundary turned into a sail::Error: still a message, never an
    // abort.
    std::cerr << "sail: error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "sail: error: an unknown exception ended the command\n";
    return 1;
  }
  return 0;
}
