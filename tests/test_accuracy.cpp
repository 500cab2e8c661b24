// The accuracy suite: its design's balance, the composed motions, and `hulltrack bench
// --accuracy` on a tiny suite checked against an independent evaluation of its scene.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "accuracy/suite.hpp"
#include "hulltrack/pipeline.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;

TEST(Accuracy, CoverDesignBalancesLevelsAndPairs) {
  const std::vector<int> levels = {11, 8, 5, 4, 2, 2, 2};
  const int count = 112;
  const auto rows = accuracy::coverDesign(levels, count);
  ASSERT_EQ(rows.size(), std::size_t(count));
  EXPECT_EQ(rows, accuracy::coverDesign(levels, count));  // deterministic
  // A shorter design is a prefix of a longer one (the quick suite is the full suite's
  // start).
  const auto quick = accuracy::coverDesign(levels, 12);
  EXPECT_TRUE(std::equal(quick.begin(), quick.end(), rows.begin()));
  for (std::size_t f = 0; f < levels.size(); ++f) {
    std::map<int, int> seen;
    for (const auto& r : rows) {
      ASSERT_GE(r[f], 0);
      ASSERT_LT(r[f], levels[f]);
      ++seen[r[f]];
    }
    ASSERT_EQ(int(seen.size()), levels[f]) << "factor " << f;
    for (const auto& [level, n] : seen) {
      EXPECT_GE(n, count / levels[f]) << "factor " << f << " level " << level;
      EXPECT_LE(n, count / levels[f] + 1) << "factor " << f << " level " << level;
    }
  }
  // Pairs: every heading meets both levels of each two-level factor, and the counts of
  // the pairs of two two-level factors are within 2 of even (28 each).
  for (std::size_t g = 4; g < levels.size(); ++g) {
    std::set<std::pair<int, int>> pairs;
    for (const auto& r : rows) pairs.insert({r[1], r[g]});
    EXPECT_EQ(pairs.size(), 16u) << "heading x factor " << g;
  }
  std::map<std::pair<int, int>, int> two;
  for (const auto& r : rows) ++two[{r[4], r[6]}];
  for (const auto& [pair, n] : two) EXPECT_NEAR(n, 28, 2);
}

TEST(Accuracy, ComposedMotionsStandOnTheFloorAndMove) {
  const std::vector<accuracy::SuiteMotion> motions = accuracy::composedMotions();
  std::set<std::string> names;
  for (const auto& m : motions) {
    names.insert(m.name);
    const double seconds = (m.bvh.frameCount() - 1) * m.bvh.frame_time;
    EXPECT_GE(seconds, 2.0) << m.name;
    EXPECT_LE(seconds, 4.0) << m.name;
    double lowest_max = -1e9, travel = 0;
    const std::vector<Eigen::Vector3d> first = forwardKinematics(m.bvh, framePose(m.bvh, 0));
    for (int f = 0; f < m.bvh.frameCount(); ++f) {
      const std::vector<Eigen::Vector3d> p = forwardKinematics(m.bvh, framePose(m.bvh, f));
      double lowest = 1e9;
      for (const Eigen::Vector3d& x : p) lowest = std::min(lowest, x.y());
      lowest_max = std::max(lowest_max, lowest);
      EXPECT_GT(lowest, -1e-9) << m.name << " frame " << f;
      for (std::size_t j = 0; j < p.size(); ++j)
        travel = std::max(travel, (p[j] - first[j]).norm());
    }
    // Every motion moves some joint by 0.4 m or more; only the jump leaves the floor.
    EXPECT_GT(travel, 0.4) << m.name;
    if (m.name == "jump") {
      EXPECT_NEAR(lowest_max, 0.25, 0.01);
    } else {
      EXPECT_LT(lowest_max, 1e-9) << m.name;
    }
  }
  EXPECT_EQ(names,
            (std::set<std::string>{"arms_raised", "crouch", "turn_in_place", "kick", "jump"}));
}

// Runs a two-scene suite, then makes one scene again from what the JSON says of it, with
// the library's own pieces (no suite code), and evaluates it: the suite's figures must
// be that evaluation's.
TEST(Accuracy, TinySuiteAgreesWithAnIndependentEvaluation) {
  const fs::path dir = test::tempDir();
  std::string log;
  const std::string json = (dir / "accuracy.json").string();
  fs::create_directories(dir / "empty");  // a data directory without mocap/ or utrecht4/
  ASSERT_EQ(test::runCli(fmt::format("bench --accuracy --scenes 2 --motions crouch,kick --data "
                                     "{} --json {} --markdown {} --plot {}",
                                     (dir / "empty").string(), json, (dir / "accuracy.md").string(),
                                     (dir / "errors.png").string()),
                         &log),
            0)
      << log;
  // The data is absent: the suite says so and runs with the composed motions.
  EXPECT_NE(log.find("the suite runs with the built-in walk"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir / "errors.png"));
  EXPECT_TRUE(fs::exists(dir / "accuracy.md"));
  const auto report = nlohmann::json::parse(std::ifstream(json));
  ASSERT_EQ(report["scenes"].size(), 2u);
  EXPECT_FALSE(report["data_found"].get<bool>());
  EXPECT_EQ(report["solver"], "force");  // run's default
  // Each motion once.
  std::set<std::string> motions;
  for (const auto& scene_json : report["scenes"]) motions.insert(scene_json["motion"]);
  EXPECT_EQ(motions, (std::set<std::string>{"crouch", "kick"}));
  // The first acquired scene (the scene's refusal is compared where none is) again.
  int k = 0;
  while (k < 1 && !report["scenes"][k]["acquired"].get<bool>()) ++k;
  const auto& s = report["scenes"][k];
  accuracy::SuiteMotion motion;
  for (auto& m : accuracy::composedMotions())
    if (m.name == s["motion"]) motion = m;
  SynthOptions synth;
  synth.fps = accuracy::kSceneFps;
  synth.hold_seconds = accuracy::kSceneHoldSeconds;
  synth.blend_seconds = accuracy::kSceneBlendSeconds;
  synth.floor_motion = true;
  synth.stature = s["stature_m"].get<double>();
  synth.yaw = s["yaw_deg"].get<double>() * M_PI / 180;
  synth.offset =
      Eigen::Vector2d(s["position_used_m"][0].get<double>(), s["position_used_m"][1].get<double>());
  synth.render.seed = s["seed"].get<std::uint64_t>();
  if (s["imagery"] == "realistic") {
    synth.render.noise_sigma = 4;
    synth.render.shadows = true;  // over grey: the data directory is absent
  }
  const SyntheticScene scene(motion.bvh, motion.roles, makeBenchRig(s["cameras"].get<int>()),
                             synth);
  ASSERT_EQ(scene.frameCount(), s["frames"].get<int>());
  // The heading asked for is the one the person faces.
  const Eigen::Vector3d facing = sceneFacing(scene);
  EXPECT_NEAR(
      std::remainder(
          std::atan2(facing.y(), facing.x()) * 180 / M_PI - s["heading_deg"].get<double>(), 360),
      0, 1e-6);
  PipelineOptions options;
  options.voxel_size = s["voxel_size_m"].get<double>();
  options.volume_min =
      Eigen::Vector3d(report["volume_min"][0], report["volume_min"][1], report["volume_min"][2]);
  options.volume_max =
      Eigen::Vector3d(report["volume_max"][0], report["volume_max"][1], report["volume_max"][2]);
  options.acquisition.facing.reset();  // as the suite: no hint
  const auto source = makeSceneSource(scene);
  Pipeline pipeline(scene.rig(), options, GpuContext::create({"", false}));
  pipeline.learnBackground(*source);
  const PipelineResult r = pipeline.run(*source);
  ASSERT_EQ(r.acquired(), s["acquired"].get<bool>()) << r.acquisitionReport();
  if (!r.acquired()) {
    EXPECT_EQ(s["refusal"].get<std::string>(), r.acquisition_refusal);
  } else {
    EXPECT_EQ(r.acquisition_frame, s["acquisition_frame"].get<int>());
    JointTrack tracked = r.jointTrack();
    std::erase_if(tracked.frames, [](const JointFrame& f) { return !f.joints[0]; });
    EvaluationOptions eval;
    eval.motion_only = true;
    const Evaluation e = evaluateJoints(tracked, sceneTruth(scene), eval);
    const auto& se = s["evaluation"];
    EXPECT_NEAR(se["mean_m"].get<double>(), e.mean_m, 1e-6);
    EXPECT_EQ(se["frames"].get<int>(), e.frames);
    EXPECT_EQ(se["lost_frames"].get<int>(), e.lost_frames);
    for (int j = 0; j < kJointCount; ++j)
      EXPECT_NEAR(se["joints"][std::string(kJointNames[j])]["mean_m"].get<double>(),
                  e.joints[j].mean_m, 1e-6)
          << kJointNames[j];
    // The printed row carries the same mean, in cm.
    EXPECT_NE(log.find(fmt::format("{:.2f}", 100 * e.mean_m)), std::string::npos) << log;
  }

  // The summary is made of the scenes' figures.
  const auto& sum = report["summary"];
  std::vector<double> means;
  int lost = 0, frames = 0;
  for (const auto& scene_json : report["scenes"])
    if (scene_json["acquired"].get<bool>()) {
      means.push_back(scene_json["evaluation"]["mean_m"].get<double>());
      lost += scene_json["evaluation"]["lost_frames"].get<int>();
      frames += scene_json["evaluation"]["frames"].get<int>();
    }
  EXPECT_EQ(sum["scenes"].get<int>(), 2);
  EXPECT_EQ(sum["acquired"].get<int>(), int(means.size()));
  EXPECT_EQ(sum["lost_frames"].get<int>(), lost);
  EXPECT_EQ(sum["frames"].get<int>(), frames);
  double mean = 0;
  for (double m : means) mean += m / double(means.size());
  EXPECT_NEAR(sum["mean_m"].get<double>(), mean, 1e-12);
  EXPECT_NEAR(sum["worst_m"].get<double>(), *std::max_element(means.begin(), means.end()), 1e-12);
  // Two scenes: the median is their mean; one: that scene's.
  EXPECT_NEAR(sum["median_m"].get<double>(), mean, 1e-12);
  // Every factor's levels add up to the scenes.
  for (const auto& [factor, levels] : report["factors"].items()) {
    int n = 0;
    for (const auto& level : levels) n += level["scenes"].get<int>();
    EXPECT_EQ(n, 2) << factor;
  }
}

// --only runs just the scenes named, numbered as in the full design; --faults injects the
// three faults into each at the motion frames kFaultFrames and says so in the JSON.
TEST(Accuracy, OnlyAndFaultsRunTheScenesAskedWithTheFaults) {
  const fs::path dir = test::tempDir();
  fs::create_directories(dir / "empty");
  const std::string json = (dir / "only.json").string();
  std::string log;
  ASSERT_EQ(test::runCli(fmt::format("bench --accuracy --quiet --scenes 2 --only 1 --faults "
                                     "--motions crouch,kick --data {} --json {} --plot {}",
                                     (dir / "empty").string(), json,
                                     (dir / "only.png").string()),
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("faults injected at motion frames"), std::string::npos) << log;
  const auto report = nlohmann::json::parse(std::ifstream(json));
  EXPECT_TRUE(report["faults"].get<bool>());
  ASSERT_EQ(report["scenes"].size(), 1u);
  const auto& scene = report["scenes"][0];
  EXPECT_EQ(scene["index"], 1);
  const int motion_start = int(std::lround(accuracy::kSceneHoldSeconds * accuracy::kSceneFps)) +
                           int(std::lround(accuracy::kSceneBlendSeconds * accuracy::kSceneFps));
  ASSERT_EQ(scene["faults"].size(), 3u) << scene["faults"].dump();
  const char* kinds[3] = {"blank", "noise", "stale camera"};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(scene["faults"][k][0], motion_start + accuracy::kFaultFrames[k]);
    EXPECT_EQ(scene["faults"][k][1], kinds[k]);
  }
  EXPECT_TRUE(scene["acquired"].get<bool>()) << scene["refusal"];
}

TEST(Accuracy, BadArgumentsAreRefused) {
  test::expectRefused("bench --accuracy --quick --solver newton", "--solver");
  test::expectRefused("bench --markdown x.md", "--markdown");
  test::expectRefused("bench --accuracy --voxels two-inch", "--voxels");
  test::expectRefused("bench --accuracy --scenes 0", "--scenes");
  test::expectRefused("bench --accuracy --scenes 1 --motions moonwalk", "moonwalk");
  test::expectRefused("bench --accuracy --data /nonexistent/dir", "--data");
  test::expectRefused("bench --accuracy --only 1,x", "'x' is not a scene number");
  test::expectRefused("bench --accuracy --quick --only 12", "scene 12 is not in the design");
}

}  // namespace
}  // namespace hulltrack
