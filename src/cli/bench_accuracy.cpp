// `hulltrack bench --accuracy`: runs the accuracy suite and prints and writes its tables.
#include "cli/bench_accuracy.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "accuracy/suite.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack::cli {

CLI::Option* addAccuracyFlags(CLI::App& cmd, AccuracyArgs& acc) {
  CLI::Option* accuracy =
      cmd.add_flag("--accuracy", acc.run,
                   "Instead of throughput, the accuracy suite: a designed cover of synthetic "
                   "scenes (motions x headings x positions x statures x imagery x voxel "
                   "sizes x 4- and 8-camera rings) tracked and compared with their truth");
  auto only = [&](CLI::Option* o) { o->needs(accuracy); };
  only(cmd.add_option("--solver", acc.solver,
                      "--accuracy: tracker solver, force (force dynamics over the whole "
                      "body), lm (Levenberg-Marquardt) or paper (the paper's force dynamics "
                      "as written)")
           ->capture_default_str());
  only(cmd.add_option("--markdown", acc.markdown,
                      "--accuracy: also write the tables as Markdown to this file"));
  only(cmd.add_option("--plot", acc.plot,
                      "--accuracy: the error distribution PNG (default: beside --json, else "
                      "accuracy_errors.png)"));
  only(cmd.add_option("--scenes", acc.scenes,
                      "--accuracy: run the first N scenes of the design (default 112, 12 with "
                      "--quick); every prefix of the design is itself balanced")
           ->check(CLI::Range(1, 10000)));
  only(cmd.add_option("--motions", acc.motions,
                      "--accuracy: only these motions (comma-separated names, as the suite's "
                      "table prints them)"));
  only(cmd.add_option("--only", acc.only,
                      "--accuracy: only these scenes of the design (comma-separated numbers, "
                      "the table's # column), to rerun one"));
  only(cmd.add_flag("--faults", acc.faults,
                    "--accuracy: inject faults into every scene (a blank frame, a frame of noise, "
                    "one camera's frame from another time) to measure how tracking survives them"));
  only(cmd.add_option("--data", acc.data,
                      "--accuracy: the shared data directory with mocap/ and utrecht4/ "
                      "(default $HULLTRACK_DATA, else ../shared/data)"));
  only(cmd.add_option("--write-motions", acc.write_motions,
                      "--accuracy: also write the composed motions as BVH files (metres) into "
                      "this directory"));
  return accuracy;
}

namespace {
// The non-empty items of a comma-separated list.
std::vector<std::string> commaItems(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream items(list);
  std::string item;
  while (std::getline(items, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}
}  // namespace

void runAccuracyBench(const AccuracyArgs& a) {
  accuracy::AccuracyOptions options;
  options.quick = a.quick;
  options.scenes = a.scenes;
  options.faults = a.faults;
  // The data: --data, else $HULLTRACK_DATA, else ../shared/data beside the project.
  if (!a.data.empty()) {
    options.data = a.data;
    if (!std::filesystem::is_directory(options.data))
      throw Error("--data '" + a.data + "': not a directory");
  } else if (const char* env = std::getenv("HULLTRACK_DATA"); env && env[0]) {
    options.data = env;
  } else {
    options.data = "../shared/data";
  }
  options.motions = commaItems(a.motions);
  for (const std::string& item : commaItems(a.only)) {
    std::size_t used = 0;
    int n = -1;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || n < 0)
      throw Error("--only '" + a.only + "': '" + item + "' is not a scene number");
    options.only.push_back(n);
  }
  options.pipeline.tracker.solver = parseSolver(a.solver);
  applyPipelineFlags(a.pipeline, options.pipeline);
  options.gpu = GpuContext::create({a.device, false});
  if (!a.quiet) options.log = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
  // Outputs are checked before the suite runs, so that a bad path does not cost a run.
  auto writable = [](const std::string& path, const char* flag) {
    if (path.empty()) return;
    std::ofstream probe(path, std::ios::app);
    if (!probe) throw Error(std::string(flag) + " '" + path + "': cannot be written");
  };
  writable(a.json, "--json");
  writable(a.markdown, "--markdown");
  std::string plot = a.plot;
  if (plot.empty())
    plot = a.json.empty() ? std::string("accuracy_errors.png")
                          : std::filesystem::path(a.json).replace_extension(".png").string();

  if (!a.write_motions.empty()) {
    // The composed motions as BVH files (metres), to look at or to stage with synth.
    std::filesystem::create_directories(a.write_motions);
    for (const accuracy::SuiteMotion& m : accuracy::composedMotions()) {
      const std::filesystem::path file = std::filesystem::path(a.write_motions) / (m.name + ".bvh");
      writeBvh(m.bvh, file);
      fmt::print("wrote {}\n", file.string());
    }
  }
  const accuracy::AccuracyReport report = accuracy::runAccuracySuite(options);
  fmt::print("{}", accuracy::formatAccuracyTable(report));
  accuracy::writeAccuracyPlot(report, plot);
  fmt::print("wrote {}\n", plot);
  if (!a.json.empty()) {
    nlohmann::json j = accuracy::accuracyJson(report);
    recordPipelineFlags(a.pipeline, j);
    std::ofstream(a.json) << j.dump(2) << "\n";
    fmt::print("wrote {}\n", a.json);
  }
  if (!a.markdown.empty()) {
    std::ofstream(a.markdown) << accuracy::accuracyMarkdown(report);
    fmt::print("wrote {}\n", a.markdown);
  }
}

}  // namespace hulltrack::cli
