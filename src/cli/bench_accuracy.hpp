#pragma once
// `hulltrack bench --accuracy`: the accuracy suite (accuracy/suite.hpp) from the command
// line; cmd_bench.cpp parses the flags and hands them here.
#include <string>

#include "cli/options.hpp"

namespace hulltrack::cli {

struct AccuracyArgs {
  bool quick = false, quiet = false;
  std::string json, markdown, plot, device, solver = "force", data, motions, write_motions;
  int scenes = 0;  // 0: the suite's default for quick or full
  PipelineFlags pipeline;
};
// Runs the suite and writes its outputs; throws hulltrack::Error for bad arguments.
void runAccuracyBench(const AccuracyArgs& args);

}  // namespace hulltrack::cli
