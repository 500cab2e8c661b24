#pragma once
// `hulltrack bench --accuracy`: the accuracy suite (accuracy/suite.hpp) from the command
// line; cmd_bench.cpp parses the flags and hands them here.
#include <CLI/CLI.hpp>
#include <string>

#include "cli/options.hpp"

namespace hulltrack::cli {

struct AccuracyArgs {
  bool run = false;  // --accuracy
  bool quick = false, quiet = false, faults = false;
  std::string json, markdown, plot, device, solver = "force", data, motions, only, write_motions;
  int scenes = 0;  // 0: the suite's default for quick or full
  PipelineFlags pipeline;
};
// Adds --accuracy and the flags only it takes (each refused without it) to `bench`;
// returns the --accuracy flag, so that bench can refuse its throughput-only flags with it.
// --quick, --json, --quiet, --device and the pipeline flags are bench's own, shared.
CLI::Option* addAccuracyFlags(CLI::App& bench, AccuracyArgs& args);
// Runs the suite and writes its outputs; throws hulltrack::Error for bad arguments.
void runAccuracyBench(const AccuracyArgs& args);

}  // namespace hulltrack::cli
