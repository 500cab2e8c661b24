// `hulltrack`: the command-line front end. See README.md for every subcommand.
#include <fmt/core.h>

#include "cli/commands.hpp"
#include "hulltrack/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "hulltrack: real-time markerless human motion capture from calibrated cameras.\n"
      "Silhouettes and the visual hull run as Vulkan compute shaders (Mesa lavapipe when\n"
      "there is no GPU); the articulated-body tracker runs on the CPU."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hulltrack 0.1.0");
  hulltrack::cli::addRigCommand(app);
  hulltrack::cli::addDevicesCommand(app);
  hulltrack::cli::addSilhouettesCommand(app);
  hulltrack::cli::addHullCommand(app);
  hulltrack::cli::addSynthCommand(app);
  hulltrack::cli::addEvalCommand(app);
  hulltrack::cli::addCalibrateCommand(app);
  hulltrack::cli::addRunCommand(app);
  hulltrack::cli::addBenchCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit code (hulltrack run's 2 and 3)
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help) and has a code of its own for each kind of
    // error; bad arguments are bad input, exit code 1, like every other (README).
    return app.exit(e) == 0 ? 0 : 1;
  } catch (const hulltrack::Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
