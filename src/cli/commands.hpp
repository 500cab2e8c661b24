#pragma once
// Each subcommand of `hulltrack` lives in its own cmd_<name>.cpp and registers itself
// on the root app; main.cpp only calls these. A command's callback throws
// hulltrack::Error for bad input; main turns that into "error: ..." and exit code 1.
#include <CLI/CLI.hpp>

namespace hulltrack::cli {

void addRigCommand(CLI::App& app);          // cmd_rig.cpp: write the bench rig / rings
void addDevicesCommand(CLI::App& app);      // cmd_devices.cpp: list Vulkan devices
void addSilhouettesCommand(CLI::App& app);  // cmd_silhouettes.cpp: background masks per frame
void addHullCommand(CLI::App& app);         // cmd_hull.cpp: silhouettes + visual hull of a frame
void addSynthCommand(CLI::App& app);        // cmd_synth.cpp: render a BVH into a dataset
void addEvalCommand(CLI::App& app);         // cmd_eval.cpp: tracked joints vs ground truth
void addCalibrateCommand(CLI::App& app);    // cmd_calibrate.cpp: intrinsics, extrinsics, formats
void addRunCommand(CLI::App& app);    // cmd_run.cpp: the pipeline end to end; the built-in default
void addBenchCommand(CLI::App& app);  // cmd_bench.cpp: end-to-end throughput per voxel size

}  // namespace hulltrack::cli
