// `hulltrack eval`: compares tracked joint centres with the ground truth (paper Table 1).
#include <fmt/core.h>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"

namespace hulltrack::cli {

void addEvalCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "eval", "Compare a tracked joint file with the ground truth: table, eval.json, plots");
  struct Args {
    std::string result, truth, out, plot_joint = "right_shoulder", plot_axis = "y";
    double lost_threshold = 0.10;
    bool motion_only = false, no_plots = false, force = false;
  };
  auto a = std::make_shared<Args>();
  // (Checked when read, after CLI11 has refused unknown flags.)
  cmd->add_option("RESULT", a->result, "Tracked joint file (.json or .csv)")->required();
  cmd->add_option("--truth", a->truth,
                  "Ground truth: a dataset directory, its manifest.json, or a joint file")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--out", a->out,
                  "Directory for eval.json and the plots, new or empty (default: eval beside "
                  "RESULT)");
  cmd->add_flag("--force", a->force,
                "Replace the outputs of an earlier hulltrack command in a non-empty --out");
  cmd->add_option("--plot-joint", a->plot_joint, "Joint of the coordinate plot")
      ->capture_default_str();
  cmd->add_option("--plot-axis", a->plot_axis, "Axis of the coordinate plot")
      ->capture_default_str()
      ->check(CLI::IsMember({"x", "y", "z"}));
  cmd->add_option("--lost-threshold", a->lost_threshold,
                  "A frame is lost when its mean joint error exceeds this (m)")
      ->check(above(0))
      ->capture_default_str();
  cmd->add_flag("--motion-only", a->motion_only,
                "Leave out the initialisation pose and blend frames of the truth");
  cmd->add_flag("--no-plots", a->no_plots, "Write eval.json only");
  cmd->callback([a] {
    int joint = -1;
    for (int j = 0; j < kJointCount; ++j)
      if (kJointNames[j] == a->plot_joint) joint = j;
    if (joint < 0) throw Error("--plot-joint '" + a->plot_joint + "' is not a joint name");
    OutputDir output(a->out.empty()
                         ? (std::filesystem::path(a->result).parent_path() / "eval").string()
                         : a->out,
                     a->force, "eval");
    const JointTrack result = readJointFile(a->result);
    const JointTrack truth = readTruth(a->truth);
    EvaluationOptions options;
    options.lost_threshold_m = a->lost_threshold;
    options.motion_only = a->motion_only;
    Evaluation e;
    try {
      e = evaluateJoints(result, truth, options);
    } catch (const Error& error) {
      throw Error(a->result + " against " + a->truth + ": " + error.what());
    }
    fmt::print("{}", formatEvaluationTable(e));
    const std::filesystem::path& out = output.dir();
    writeEvaluationJson(e, out / "eval.json");
    std::vector<std::string> files = {"eval.json"};
    if (!a->no_plots)
      for (const auto& f : writeEvaluationPlots(e, result, truth, static_cast<Joint>(joint),
                                                a->plot_axis[0] - 'x', out))
        files.push_back(f.filename().string());
    output.commit();
    for (const std::string& f : files)
      fmt::print("wrote {}\n", (std::filesystem::path(output.name()) / f).string());
  });
}

}  // namespace hulltrack::cli
