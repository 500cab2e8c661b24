// Joint files and the ground-truth comparison.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// A walking-like truth: every joint on its own smooth path.
JointTrack makeTruth(int frames) {
  JointTrack t;
  t.fps = 30;
  t.extra_joint_names = {"Hips", "Head_End"};
  for (int f = 0; f < frames; ++f) {
    JointFrame jf;
    jf.index = f;
    jf.time = f / 30.0;
    jf.phase = f < 5 ? "tpose" : "motion";
    for (int j = 0; j < kJointCount; ++j)
      jf.joints[j] = Eigen::Vector3d(0.3 * std::sin(0.1 * f + j), 0.02 * f - 0.5 + 0.01 * j,
                                     0.1 + 0.1 * j + 0.05 * std::cos(0.2 * f));
    jf.extra_joints = {Eigen::Vector3d(0, 0.02 * f, 0.95), Eigen::Vector3d(0, 0.02 * f, 1.6)};
    t.frames.push_back(jf);
  }
  return t;
}

JointTrack shifted(JointTrack t, const Eigen::Vector3d& by) {
  for (JointFrame& f : t.frames)
    for (auto& p : f.joints) *p += by;
  return t;
}

TEST(Eval, ResultEqualToTheTruthHasZeroError) {
  const JointTrack truth = makeTruth(40);
  const Evaluation e = evaluateJoints(truth, truth);
  EXPECT_EQ(e.frames, 40);
  EXPECT_EQ(e.lost_frames, 0);
  EXPECT_EQ(e.mean_m, 0);
  for (const JointErrorStats& s : e.joints) {
    EXPECT_EQ(s.frames, 40);
    EXPECT_EQ(s.max_m, 0);
  }
}

TEST(Eval, ResultShiftedByOneCentimetreHasOneCentimetreError) {
  const JointTrack truth = makeTruth(40);
  const Evaluation e = evaluateJoints(shifted(truth, {0.006, -0.008, 0}), truth);
  EXPECT_NEAR(e.mean_m, 0.01, 1e-12);
  for (const JointErrorStats& s : e.joints) {
    EXPECT_NEAR(s.mean_m, 0.01, 1e-12);
    EXPECT_NEAR(s.max_m, 0.01, 1e-12);
    EXPECT_NEAR(s.std_m, 0, 1e-7);
  }
  EXPECT_EQ(e.lost_frames, 0);
}

TEST(Eval, StatisticsPerJointAndLostFrames) {
  const JointTrack truth = makeTruth(10);
  JointTrack result = truth;
  // Left elbow off by 2 cm in half of the frames, 0 in the others: mean 1 cm, std 1 cm.
  for (int f = 0; f < 10; f += 2)
    *result.frames[f].joints[int(Joint::LeftElbow)] += Eigen::Vector3d(0, 0, 0.02);
  // Frame 7 far off everywhere: lost. Frame 8 not tracked at all: missing.
  for (auto& p : result.frames[7].joints) *p += Eigen::Vector3d(0.5, 0, 0);
  result.frames.erase(result.frames.begin() + 8);
  // Frame 9: one joint not tracked.
  result.frames[8].joints[int(Joint::Head)].reset();
  const Evaluation e = evaluateJoints(result, truth);
  EXPECT_EQ(e.frames, 9);
  EXPECT_EQ(e.missing_frames, 1);
  EXPECT_EQ(e.lost_frames, 1);
  EXPECT_EQ(e.joints[int(Joint::Head)].frames, 8);
  const JointErrorStats& elbow = e.joints[int(Joint::LeftElbow)];
  // Frames 0,2,4,6 at 2 cm, frame 7 at 50 cm, others 0, over 9 frames.
  const double mean = (4 * 0.02 + 0.5) / 9;
  const double sq = (4 * 0.0004 + 0.25) / 9;
  EXPECT_NEAR(elbow.mean_m, mean, 1e-12);
  EXPECT_NEAR(elbow.std_m, std::sqrt(sq - mean * mean), 1e-9);
  EXPECT_NEAR(elbow.max_m, 0.5, 1e-12);
  // Motion only: the five T-pose frames are left out.
  EvaluationOptions motion_only;
  motion_only.motion_only = true;
  EXPECT_EQ(evaluateJoints(result, truth, motion_only).frames, 4);
}

TEST(Eval, JointFilesRoundTripAsJsonAndCsv) {
  const auto dir = test::tempDir();
  JointTrack truth = makeTruth(6);
  truth.frames[3].joints[int(Joint::RightKnee)].reset();
  for (const char* name : {"joints.json", "joints.csv"}) {
    writeJointFile(truth, dir / name);
    const JointTrack back = readJointFile(dir / name);
    ASSERT_EQ(back.frames.size(), truth.frames.size()) << name;
    EXPECT_NEAR(back.fps, 30, 1e-3);
    EXPECT_EQ(back.extra_joint_names, truth.extra_joint_names) << name;
    for (std::size_t f = 0; f < truth.frames.size(); ++f) {
      EXPECT_EQ(back.frames[f].index, truth.frames[f].index);
      EXPECT_EQ(back.frames[f].phase, truth.frames[f].phase);
      for (int j = 0; j < kJointCount; ++j) {
        ASSERT_EQ(bool(back.frames[f].joints[j]), bool(truth.frames[f].joints[j]))
            << name << f << j;
        if (truth.frames[f].joints[j])
          EXPECT_LT((*back.frames[f].joints[j] - *truth.frames[f].joints[j]).norm(), 1e-6);
      }
      ASSERT_EQ(back.frames[f].extra_joints.size(), 2u);
      EXPECT_LT((back.frames[f].extra_joints[1] - truth.frames[f].extra_joints[1]).norm(), 1e-6);
    }
  }
  // Bad files name the file and the place.
  // (Every joint has its columns: a file without them is refused before its numbers.)
  {
    std::string header = "frame,time", row0 = "0,0", row1 = "1,0.03";
    for (auto n : kJointNames) {
      header += fmt::format(",{0}_x,{0}_y,{0}_z", n);
      row0 += ",1,2,3";
      row1 += n == kJointNames[0] ? ",1,x,3" : ",1,2,3";
    }
    std::ofstream(dir / "bad.csv") << header << "\n" << row0 << "\n" << row1 << "\n";
  }
  try {
    readJointFile(dir / "bad.csv");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: 'x' is not a number"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "bad.json")
      << R"({"hulltrack_joints": 1, "joints": ["head"], "frames": [{"index": 0, "joints": [[1, 2]]}]})";
  EXPECT_THROW(readJointFile(dir / "bad.json"), Error);
  EXPECT_THROW(readJointFile(dir / "joints.txt"), Error);
}

TEST(Eval, CommandPrintsTheTableAndWritesEvalJsonAndPlots) {
  const auto dir = test::tempDir();
  const JointTrack truth = makeTruth(60);
  writeJointFile(truth, dir / "truth.json");
  writeJointFile(shifted(truth, {0, 0, 0.01}), dir / "result.csv");
  std::string out;
  ASSERT_EQ(test::runCli("eval " + (dir / "result.csv").string() + " --truth " +
                             (dir / "truth.json").string() + " --out " + (dir / "eval").string(),
                         &out),
            0)
      << out;
  EXPECT_NE(out.find("Right Shoulder"), std::string::npos) << out;
  EXPECT_NE(out.find("Left Foot"), std::string::npos) << out;
  EXPECT_NE(out.find("0.0100"), std::string::npos) << out;
  std::ifstream in(dir / "eval" / "eval.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["mean_m"].get<double>(), 0.01, 1e-6);
  EXPECT_EQ(j["frames"], 60);
  EXPECT_EQ(j["lost_frames"], 0);
  EXPECT_NEAR(j["joints"]["left_knee"]["mean_m"].get<double>(), 0.01, 1e-6);
  EXPECT_NEAR(j["joints"]["left_knee"]["max_m"].get<double>(), 0.01, 1e-6);
  EXPECT_NEAR(j["joints"]["left_knee"]["std_m"].get<double>(), 0, 1e-6);
  for (const char* png :
       {"error_per_joint.png", "error_mean.png", "coordinate_right_shoulder_y.png"}) {
    const cv::Mat img = cv::imread((dir / "eval" / png).string());
    EXPECT_FALSE(img.empty()) << png;
    EXPECT_GT(img.cols, 500) << png;
  }
  EXPECT_EQ(test::runCli("eval " + (dir / "result.csv").string() + " --truth " +
                             (dir / "result.csv").string() + " --plot-joint elbow",
                         &out),
            1);
  EXPECT_NE(out.find("error: --plot-joint 'elbow'"), std::string::npos) << out;
}

}  // namespace
}  // namespace hulltrack
