// `hulltrack`: the command-line front end. See README.md for every subcommand.
#include <fmt/core.h>

#include <opencv2/core/utils/logger.hpp>

#include "cli/commands.hpp"
#include "hulltrack/error.hpp"

namespace {

// "rig, devices, ..." of `app`'s subcommands.
std::string commandList(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

// The first word that is no option must name a command (and a command's own subcommand,
// for calibrate): an unknown one is named, with the list, before CLI11 sees it ("A
// subcommand is required" said neither). Returns false after printing the error.
bool commandsKnown(const CLI::App& root, int argc, char** argv) {
  const CLI::App* app = &root;
  for (int i = 1; i < argc && app->get_subcommands([](const CLI::App*) { return true; }).size();
       ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return true;  // an option: CLI11 judges the rest
    const CLI::App* next = nullptr;
    for (const CLI::App* sub : app->get_subcommands([](const CLI::App*) { return true; }))
      if (sub->get_name() == word) next = sub;
    if (!next) {
      const std::string where =
          app == &root ? std::string("hulltrack") : "hulltrack " + app->get_name();
      fmt::print(stderr, "error: '{}' is not a command of {}; the commands are: {}\n", word, where,
                 commandList(*app));
      return false;
    }
    app = next;
  }
  return true;
}

// The options of `app` whose long name starts with `given` without the dashes, or that
// are one letter away from it: "did you mean" for an unknown flag.
std::string suggestion(const CLI::App& app, const std::string& given) {
  const std::string bare = given.substr(given.find_first_not_of('-'));
  std::string found;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& name : o->get_lnames()) {
      const bool prefix = !bare.empty() && name.rfind(bare, 0) == 0;
      std::size_t diff =
          name.size() > bare.size() ? name.size() - bare.size() : bare.size() - name.size();
      for (std::size_t k = 0; k < std::min(name.size(), bare.size()); ++k)
        diff += name[k] != bare[k];
      if (prefix || diff <= 1) found += (found.empty() ? "" : " or ") + ("--" + name);
    }
  }
  return found.empty() ? "" : " (did you mean " + found + "?)";
}

}  // namespace

int main(int argc, char** argv) {
  // OpenCV's own log lines (a backend that cannot open a file, ...) would come before our
  // message about the same thing.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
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
  if (!commandsKnown(app, argc, argv)) return 1;
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit code (hulltrack run's 2 and 3)
  } catch (const CLI::ExtrasError& e) {
    // Arguments no option took: name each unknown flag, with the options it may mean.
    const CLI::App* command = &app;
    while (!command->get_subcommands().empty()) command = command->get_subcommands().front();
    std::string names = command == &app ? "hulltrack" : "hulltrack " + command->get_name();
    bool named = false;
    for (const std::string& extra : command->remaining()) {
      if (extra.empty() || extra[0] != '-') continue;
      fmt::print(stderr, "error: {} is not an option of {}{}; see {} --help\n", extra, names,
                 suggestion(*command, extra), names);
      named = true;
    }
    if (!named) fmt::print(stderr, "error: {}; see {} --help\n", e.what(), names);
    return 1;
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
