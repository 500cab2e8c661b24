// `hulltrack run` and `hulltrack bench` through the command line: the no-argument
// default (quick), a synthetic dataset on disk with every output, and utrecht4, which
// has no initialisation pose.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "hulltrack/evaluation.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/ply.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

namespace fs = std::filesystem;

TEST(CliRun, QuickDefaultPrintsTheErrorTableAndThroughput) {
  std::string log;
  const int rc = test::runCli("run --quick --quiet", &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("built-in standard scene"), std::string::npos) << log;
  EXPECT_NE(log.find("mocap.cs.cmu.edu"), std::string::npos) << log;
  EXPECT_NE(log.find("acquired the body at frame 0"), std::string::npos) << log;
  EXPECT_NE(log.find("Right Shoulder"), std::string::npos) << log;  // the Table-1 rows
  EXPECT_NE(log.find("mean joint error"), std::string::npos) << log;
  EXPECT_NE(log.find("frames, 0 lost"), std::string::npos) << log;
  EXPECT_NE(log.find("frames/s end to end"), std::string::npos) << log;
}

TEST(CliRun, SyntheticDatasetWritesJointsBvhReportOverlaysAndPly) {
  const fs::path dir = test::tempDir();
  {
    const std::unique_ptr<SyntheticScene> scene = makeStandardScene(true);
    DatasetWriteOptions write;
    write.volume_min = Eigen::Vector3d(-1, -1, 0);
    write.volume_max = Eigen::Vector3d(1, 1, 2);
    writeSyntheticDataset(*scene, dir / "data", write);
  }
  const fs::path out = dir / "out";
  std::string log;
  // A dataset does not say which way its person faces in the T-pose: --facing does, here
  // the direction the scene reports for its walker.
  const Eigen::Vector3d facing = sceneFacing(*makeStandardScene(true));
  const int rc = test::runCli(
      "run " + (dir / "data" / "manifest.json").string() + " --frames 0:15 --out " + out.string() +
          " --overlays 0,12 --ply 12 --bvh-units cm --quiet --image-scale auto "
          "--facing " +
          fmt::format("{},{},{}", facing.x(), facing.y(), facing.z()),
      &log);
  ASSERT_EQ(rc, 0) << log;
  for (const char* file :
       {"joints.json", "joints.csv", "motion.bvh", "report.json", "eval.json", "voxels.ply",
        "voxels_000012.ply", "overlays/cam1_000000.png", "overlays/cam4_000012.png"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  const auto report = nlohmann::json::parse(std::ifstream(out / "report.json"));
  EXPECT_EQ(report["frames"]["processed"], 15);
  EXPECT_EQ(report["frames"]["tracked"], 15);
  EXPECT_EQ(report["voxels_per_frame"].size(), 15u);
  EXPECT_EQ(report["voxel_size"], "two-inch");
  // Auto: two-inch voxels are classified at half resolution, the one-inch acquisition
  // at full resolution; the overlays are drawn on the masks, at the sensor's size.
  EXPECT_EQ(report["image_scale"], 2);
  EXPECT_EQ(report["acquisition_image_scale"], 1);
  EXPECT_NE(log.find("image scale: 2 (320x240 per camera"), std::string::npos) << log;
  EXPECT_EQ(cv::imread((out / "overlays/cam4_000012.png").string()).size(), cv::Size(320, 240));
  EXPECT_FALSE(report["device"].get<std::string>().empty());
  EXPECT_GT(report["fps"]["pipeline"].get<double>(), 0);
  // Tracking ran beside the sensor (the default) with the frame callbacks writing the
  // overlays and the PLY; the steady state leaves the acquisition frame out.
  EXPECT_EQ(report["fps"]["overlap_tracking"], true);
  EXPECT_EQ(report["silhouette_coverage"], true);  // the default
  // The sensor followed the silhouettes between the update frames (the default margin
  // and interval): over the steady state, less than the whole region per frame, more
  // than the update frames' eighth.
  EXPECT_EQ(report["follow_margin_m"], SensorOptions{}.follow_margin);
  EXPECT_EQ(report["update_interval"], BackgroundOptions{}.update_interval);
  EXPECT_GT(report["classified_share"].get<double>(), 0.25);
  EXPECT_LT(report["classified_share"].get<double>(), 0.8);
  EXPECT_EQ(report["fps"]["steady_frames"], 14);
  EXPECT_GT(report["fps"]["acquisition_frame_ms"].get<double>(), 0);
  for (const char* stage : {"upload", "background", "cleanup", "carve", "readback", "tracking"})
    EXPECT_TRUE(report["stage_ms_per_frame"].contains(stage)) << stage;
  EXPECT_TRUE(report["flagged_frames"].is_array());
  // The joint files are what `hulltrack eval` reads, and eval agrees with the report.
  const JointTrack joints = readJointFile(out / "joints.csv");
  EXPECT_EQ(joints.frames.size(), 15u);
  std::string eval_log;
  ASSERT_EQ(
      test::runCli("eval " + (out / "joints.json").string() + " --truth " +
                       (dir / "data").string() + " --no-plots --out " + (dir / "eval").string(),
                   &eval_log),
      0)
      << eval_log;
  EXPECT_LT(report["evaluation"]["mean_m"].get<double>(), 0.039);  // as PipelineQuickScene
  // Centimetres in the file (the hips about 90 units up, BVH y); read back with a scale
  // of 0.01 they are the tracked pelvis height in metres.
  const double pelvis_z = joints.frames[0].joints[int(Joint::Pelvis)]->z();
  EXPECT_NEAR(readBvh(out / "motion.bvh").motion(0, 1), 100 * pelvis_z, 1e-4);
  const Bvh bvh = readBvh(out / "motion.bvh", 0.01);
  EXPECT_EQ(bvh.frameCount(), 15);
  EXPECT_NEAR(bvh.motion(0, 1), pelvis_z, 1e-6);
  EXPECT_EQ(readPly(out / "voxels_000012.ply").size(),
            report["voxels_per_frame"][12].get<std::size_t>());
}

TEST(CliRun, Utrecht4EndsWithNoInitialisationPoseAndWritesTheVoxels) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path out = test::tempDir();
  std::string log;
  const int rc = test::runCli(std::string("run ") + HULLTRACK_SOURCE_DIR +
                                  "/tests/data/utrecht4.json --voxel two-inch --quiet --ply 200 "
                                  "--out " +
                                  out.string(),
                              &log);
  EXPECT_EQ(rc, 2) << log;  // documented: no initialisation pose
  const auto report = nlohmann::json::parse(std::ifstream(out / "report.json"));
  // The videos hold 428 frames by their headers; OpenCV decodes 426 of them.
  const int processed = report["frames"]["processed"].get<int>();
  EXPECT_GE(processed, 426);
  EXPECT_NE(log.find(fmt::format("no initialisation pose in frames 0..{}", processed - 1)),
            std::string::npos)
      << log;
  EXPECT_EQ(report["frames"]["tracked"], 0);
  EXPECT_FALSE(report["acquisition"]["acquired"].get<bool>());
  ASSERT_EQ(report["voxels_per_frame"].size(), std::size_t(processed));
  EXPECT_GT(report["voxels_per_frame"][200].get<int>(), 200);  // the seated person
  EXPECT_EQ(readPly(out / "voxels_000200.ply").size(),
            report["voxels_per_frame"][200].get<std::size_t>());
  EXPECT_TRUE(fs::exists(out / "voxels.ply"));
  EXPECT_FALSE(fs::exists(out / "motion.bvh"));  // no made-up skeleton
  const JointTrack joints = readJointFile(out / "joints.json");
  ASSERT_EQ(joints.frames.size(), std::size_t(processed));
  for (const JointFrame& f : joints.frames) EXPECT_FALSE(f.joints[0].has_value());
}

TEST(CliRun, SceneMotionBoxBackgroundAndSolverReachTheRun) {
  const fs::path dir = test::tempDir();
  writeBvh(standardMotion(), dir / "motion.bvh");  // the excerpt, as a user's file
  std::string log;
  ASSERT_EQ(
      test::runCli("run --quick --quiet --motion " + (dir / "motion.bvh").string() +
                       " --box -1.2,-1.2,0,1.2,1.2,2 --background black --no-coverage --solver lm "
                       "--out " +
                       (dir / "lm").string(),
                   &log),
      0)
      << log;
  auto report = nlohmann::json::parse(std::ifstream(dir / "lm" / "report.json"));
  EXPECT_NE(report["source"].get<std::string>().find("motion.bvh"), std::string::npos);
  EXPECT_EQ(report["grid"], nlohmann::json({48, 48, 40}));  // 2.4 m / two-inch, rounded up
  EXPECT_EQ(report["solver"], "lm");
  EXPECT_EQ(report["silhouette_coverage"], false);  // --no-coverage
  // The larger box carves phantom voxels the bench box leaves out: 4.6 cm where the
  // default gives 4.1.
  EXPECT_LT(report["evaluation"]["mean_m"].get<double>(), 0.05);
  EXPECT_EQ(report["evaluation"]["lost_frames"], 0);

  EXPECT_EQ(report["image_scale"], 2);  // the default, auto: half resolution at two-inch

  // The coupled force dynamics on the same clip, at half resolution: it runs, with the
  // silhouette coverage, and tracks every frame.
  ASSERT_EQ(test::runCli("run --quick --quiet --solver force --image-scale 2 --no-overlap --out " +
                             (dir / "force").string(),
                         &log),
            0)
      << log;
  report = nlohmann::json::parse(std::ifstream(dir / "force" / "report.json"));
  EXPECT_EQ(report["image_scale"], 2);
  EXPECT_EQ(report["acquisition_image_scale"], 1);  // acquisition is always at full resolution
  EXPECT_NE(log.find("image scale: 2 (320x240 per camera; --image-scale 2)"), std::string::npos)
      << log;
  EXPECT_EQ(report["solver"], "force");
  EXPECT_EQ(report["silhouette_coverage"], true);
  EXPECT_EQ(report["fps"]["overlap_tracking"], false);  // --no-overlap
  EXPECT_EQ(report["frames"]["tracked"], report["frames"]["processed"]);
  EXPECT_GT(report["evaluation"]["frames"].get<int>(), 0);

  // The paper's force dynamics as written: no priors, so no silhouette coverage.
  ASSERT_EQ(
      test::runCli("run --quick --quiet --solver paper --out " + (dir / "paper").string(), &log), 0)
      << log;
  report = nlohmann::json::parse(std::ifstream(dir / "paper" / "report.json"));
  EXPECT_EQ(report["solver"], "paper");
  EXPECT_EQ(report["silhouette_coverage"], false);
  EXPECT_EQ(report["frames"]["tracked"], report["frames"]["processed"]);
}

// The paper's one-piece torso (--rigid-torso) against the default chest that turns on it:
// both track the quick clip; the rigid run's BVH keeps its Spine still, the default's
// turns it. The built-in scene's truth.json is what `hulltrack eval` compares with.
TEST(CliRun, RigidTorsoIsThePapersModelAndTheDefaultTurnsTheChest) {
  const fs::path dir = test::tempDir();
  std::string log;
  double spine_range[2] = {0, 0};
  for (int rigid = 0; rigid < 2; ++rigid) {
    const fs::path out = dir / (rigid ? "rigid" : "chest");
    ASSERT_EQ(test::runCli(std::string("run --quick --quiet ") + (rigid ? "--rigid-torso " : "") +
                               "--out " + out.string(),
                           &log),
              0)
        << log;
    const auto report = nlohmann::json::parse(std::ifstream(out / "report.json"));
    EXPECT_EQ(report["rigid_torso"], bool(rigid));
    EXPECT_EQ(report["frames"]["tracked"], report["frames"]["processed"]);
    EXPECT_EQ(report["evaluation"]["lost_frames"], 0);
    EXPECT_LT(report["evaluation"]["mean_m"].get<double>(), 0.045);
    const Bvh bvh = readBvh(out / "motion.bvh");
    const int spine = bvh.indexOf("Spine");
    ASSERT_GE(spine, 0);
    const int column = bvh.joints[spine].first_channel;  // Zrotation Xrotation Yrotation
    spine_range[rigid] = bvh.motion.middleCols(column, 3).cwiseAbs().maxCoeff();
    // The truth written beside the result gives `hulltrack eval` the run's own figure.
    ASSERT_EQ(test::runCli("eval " + (out / "joints.json").string() + " --truth " +
                               (out / "truth.json").string() + " --no-plots --out " +
                               (out / "eval").string(),
                           &log),
              0)
        << log;
    const auto eval = nlohmann::json::parse(std::ifstream(out / "eval" / "eval.json"));
    // (joint files hold micrometres)
    EXPECT_NEAR(eval["mean_m"].get<double>(), report["evaluation"]["mean_m"].get<double>(), 1e-6);
  }
  EXPECT_LT(spine_range[1], 1e-9);
  EXPECT_GT(spine_range[0], 2.0);  // degrees
}

// Realistic imagery through the real background subtraction: sensor noise, the body's
// shadow, and utrecht4's real empty room (its floor, lighting and noise) behind the bench
// rig, centre-cropped to 640x480.
TEST(CliRun, RealisticImageryOverARealRoomTracksEveryFrame) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const fs::path dir = test::tempDir();
  const std::string room = (test::dataRoot() / "utrecht4" / "{camera}" / "background.avi").string();
  std::string log;
  ASSERT_EQ(test::runCli("run --quick --quiet --noise 4 --shadows --background '" + room +
                             "' --out " + dir.string(),
                         &log),
            0)
      << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report.json"));
  EXPECT_EQ(report["evaluation"]["lost_frames"], 0);
  EXPECT_LT(report["evaluation"]["mean_m"].get<double>(), 0.036);  // 3.18 cm measured
}

// The quick scene written out as a dataset, with the frame files of `cameras` deleted
// over frames [from, to); the direction its walker faces, as --facing.
std::string droppedDataset(const fs::path& dir, const std::vector<std::string>& cameras, int from,
                           int to) {
  const std::unique_ptr<SyntheticScene> scene = makeStandardScene(true);
  writeSyntheticDataset(*scene, dir / "data", {});
  for (const std::string& camera : cameras)
    for (int f = from; f < to; ++f)
      EXPECT_TRUE(fs::remove(dir / "data" / camera / fmt::format("{:06d}.png", f)));
  const Eigen::Vector3d facing = sceneFacing(*scene);
  return fmt::format(" --facing {},{},{}", facing.x(), facing.y(), facing.z());
}

// One camera of four without frames 24-35 of the walk (their files deleted): the run goes
// on with the other three, says when the camera dropped out and came back, flags those
// frames in joints.json and report.json, and keeps tracking them (the mean joint error
// over them is printed; no frame lost: every frame's mean joint error under 10 cm).
TEST(CliRun, OneCameraDroppingOutIsLeftOutOfThoseFramesAndTrackingHolds) {
  const fs::path dir = test::tempDir();
  const std::string facing = droppedDataset(dir, {"cam3"}, 24, 36);
  std::string log;
  const int rc = test::runCli("run " + (dir / "data" / "manifest.json").string() +
                                  " --quiet --out " + (dir / "out").string() + facing,
                              &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("frame 24: camera 'cam3' dropped out"), std::string::npos) << log;
  EXPECT_NE(log.find("000024.png: missing"), std::string::npos) << log;  // why
  EXPECT_NE(log.find("frame 36: camera 'cam3' is back"), std::string::npos) << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "out" / "report.json"));
  EXPECT_EQ(report["min_cameras"], 3);
  EXPECT_EQ(report["frames"]["missing_cameras"], 12);
  ASSERT_EQ(report["frames_missing_cameras"].size(), 12u);
  EXPECT_EQ(report["frames_missing_cameras"][0]["frame"], 24);
  EXPECT_EQ(report["frames_missing_cameras"][0]["cameras"], nlohmann::json({"cam3"}));
  ASSERT_EQ(report["camera_events"].size(), 2u);
  EXPECT_EQ(report["camera_events"][0]["event"], "dropped_out");
  EXPECT_EQ(report["camera_events"][1]["event"], "back");
  EXPECT_EQ(report["camera_events"][1]["frame"], 36);
  EXPECT_EQ(report["error"], "");
  EXPECT_EQ(report["evaluation"]["lost_frames"], 0);
  const JointTrack joints = readJointFile(dir / "out" / "joints.json");
  const JointTrack truth = readTruth(dir / "data");
  ASSERT_EQ(joints.frames.size(), truth.frames.size());
  double sum = 0;
  int n = 0;
  for (std::size_t f = 0; f < joints.frames.size(); ++f) {
    const bool gone = f >= 24 && f < 36;
    EXPECT_EQ(joints.frames[f].missing_cameras,
              gone ? std::vector<std::string>{"cam3"} : std::vector<std::string>{})
        << f;
    ASSERT_TRUE(joints.frames[f].joints[0]) << "frame " << f << " not tracked";
    double frame_sum = 0;
    for (int j = 0; j < kJointCount; ++j)
      frame_sum += (*joints.frames[f].joints[j] - *truth.frames[f].joints[j]).norm();
    EXPECT_LT(frame_sum / kJointCount, 0.10) << "frame " << f << " lost";
    if (gone) sum += frame_sum / kJointCount, ++n;
  }
  std::printf("mean joint error over the 12 frames without cam3: %.2f cm\n", 100 * sum / n);
  EXPECT_EQ(readBvh(dir / "out" / "motion.bvh").frameCount(), int(truth.frames.size()));
}

// A frame of noise in every camera (its files overwritten): its hull fills the volume, the
// pose is held and report.json flags it implausible_hull; with --implausible-ratio 0 the
// frame is tracked like any other and nothing is flagged so.
TEST(CliRun, AFrameOfNoiseIsHeldAndFlaggedImplausibleHull) {
  const fs::path dir = test::tempDir();
  const std::string facing = droppedDataset(dir, {}, 0, 0);
  const int noisy = 20;
  cv::RNG rng(7);
  for (const char* camera : {"cam1", "cam2", "cam3", "cam4"}) {
    const fs::path file = dir / "data" / camera / fmt::format("{:06d}.png", noisy);
    cv::Mat image = cv::imread(file.string());
    ASSERT_FALSE(image.empty()) << file;
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    ASSERT_TRUE(cv::imwrite(file.string(), image));
  }
  auto run = [&](const std::string& flags, const char* out) {
    std::string log;
    EXPECT_EQ(test::runCli("run " + (dir / "data" / "manifest.json").string() +
                               " --quiet --frames 0:30 --out " + (dir / out).string() + facing +
                               flags,
                           &log),
              0)
        << log;
    return nlohmann::json::parse(std::ifstream(dir / out / "report.json"));
  };
  const auto held = run("", "held");
  EXPECT_EQ(held["implausible_ratio"], TrackerOptions{}.implausibleVoxelRatio);
  EXPECT_EQ(held["flag_counts"]["implausible_hull"], 1);
  bool flagged = false;
  for (const auto& f : held["flagged_frames"])
    flagged |= f["frame"] == noisy && f["flags"].get<std::string>().find("implausible_hull") !=
                                          std::string::npos;
  EXPECT_TRUE(flagged) << held["flagged_frames"].dump();
  const auto tracked = run(" --implausible-ratio 0", "tracked");
  EXPECT_FALSE(tracked["flag_counts"].contains("implausible_hull"));
  test::expectRefused("run --quick --implausible-ratio 1.2", "--implausible-ratio");
}

// Two cameras of four gone from frame 10 with --min-cameras 3: the run stops there (exit
// 3), and the 10 frames before are written (joints, BVH, report, the last hull).
TEST(CliRun, TooFewCamerasExitWith3AndKeepTheFramesBefore) {
  const fs::path dir = test::tempDir();
  const std::string facing = droppedDataset(dir, {"cam3", "cam4"}, 10, 11);
  std::string log;
  const int rc = test::runCli("run " + (dir / "data" / "manifest.json").string() +
                                  " --frames 0:15 --min-cameras 3 --quiet --out " +
                                  (dir / "out").string() + facing,
                              &log);
  EXPECT_EQ(rc, 3) << log;  // documented: stopped early
  EXPECT_NE(log.find("stopped early"), std::string::npos) << log;
  EXPECT_NE(log.find("frame 10: only 2 of 4 cameras"), std::string::npos) << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "out" / "report.json"));
  EXPECT_EQ(report["frames"]["processed"], 10);
  EXPECT_NE(report["error"].get<std::string>().find("frame 10"), std::string::npos);
  EXPECT_EQ(readJointFile(dir / "out" / "joints.json").frames.size(), 10u);
  EXPECT_EQ(readBvh(dir / "out" / "motion.bvh").frameCount(), 10);
  EXPECT_TRUE(fs::exists(dir / "out" / "voxels.ply"));
}

TEST(CliRun, BadArgumentsAreClearErrors) {
  test::expectRefused("run --quick --bvh-units inches", "--bvh-units");
  test::expectRefused("run --quick --voxel huge", "voxel size");
  test::expectRefused("run --quick --image-scale 3", "image scale '3'");
  test::expectRefused("run --quick --solver newton", "--solver 'newton'");
  // The arguments CLI11 itself refuses are bad input too: exit code 1, not its own codes.
  test::expectRefused("run --quick --background-frames -3", "--background-frames");
  test::expectRefused("run /no/such/dataset.json", "/no/such/dataset.json");
  test::expectRefused("run --quick --no-such-flag", "--no-such-flag");
  for (const char* n : {"5", "1", "0", "-2"})  // the bench rig has 4 cameras
    test::expectRefused(std::string("run --quick --min-cameras ") + n, "--min-cameras");
  std::string log;
  EXPECT_EQ(test::runCli("run --help", &log), 0);
  EXPECT_NE(log.find("--voxel"), std::string::npos) << log;
  EXPECT_NE(log.find("--solver TEXT=force"), std::string::npos) << log;  // the default
}

TEST(CliBench, QuickTwoInchTablesGpuAndCpuAndWritesJson) {
  const fs::path dir = test::tempDir();
  std::string log;
  const int rc = test::runCli(
      "bench --quick --quiet --voxels two-inch --json " + (dir / "bench.json").string(), &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("two-inch"), std::string::npos) << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "bench.json"));
  // GPU pipeline and CPU twins at the auto scale (2 at two-inch on the bench rig), then
  // both at full resolution for comparison.
  EXPECT_EQ(report["image_scale_option"], "auto");
  EXPECT_NE(log.find("silhouette coverage on"), std::string::npos) << log;
  ASSERT_EQ(report["results"].size(), 4u);
  EXPECT_EQ(report["results"][0]["pipeline"], "gpu");
  EXPECT_EQ(report["results"][1]["pipeline"], "cpu");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(report["results"][i]["image_scale"], i < 2 ? 2 : 1) << i;
    EXPECT_EQ(report["results"][i]["full_resolution_comparison"], i >= 2) << i;
  }
  EXPECT_NE(log.find("scale"), std::string::npos) << log;
  for (const auto& row : report["results"]) {
    EXPECT_TRUE(row["acquired"].get<bool>());
    EXPECT_EQ(row["silhouette_coverage"], true);
    EXPECT_GT(row["fps"].get<double>(), 0);
    EXPECT_GT(row["stage_ms_per_frame"]["tracking"].get<double>(), 0);
    EXPECT_FALSE(row["largest_stage"].get<std::string>().empty());
    // The process's CPU time over the steady state: some, and no more than the cores
    // could give (a little over for the two clocks' reading moments).
    const double cores = std::max(1u, std::thread::hardware_concurrency());
    EXPECT_GT(row["cores_busy"].get<double>(), 0.1);
    EXPECT_LE(row["cores_busy"].get<double>(), cores + 0.25);
    EXPECT_NEAR(row["cpu_ms_per_frame"].get<double>(),
                row["cores_busy"].get<double>() * 1000 / row["fps"].get<double>(),
                0.5 * row["cpu_ms_per_frame"].get<double>());
    // Both twins follow the silhouettes alike (the default margin).
    EXPECT_GT(row["classified_share"].get<double>(), 0.25);
    EXPECT_LT(row["classified_share"].get<double>(), 0.8);
    if (!row["steal_percent"].is_null()) {
      EXPECT_GE(row["steal_percent"].get<double>(), 0);
      EXPECT_LE(row["steal_percent"].get<double>(), 100);
    }
  }
  EXPECT_NE(log.find("steal: "), std::string::npos) << log;
  EXPECT_EQ(report["results"][0]["target_fps"].get<double>(), 500);
  // A GPU row below its target says which stage takes the frame, and how busy the cores
  // were.
  if (report["results"][0]["fps"].get<double>() < 500) {
    EXPECT_NE(log.find("below the target of 500"), std::string::npos) << log;
    EXPECT_NE(log.find("the cores were busy"), std::string::npos) << log;
  }
}

TEST(CliBench, PassesAndRowsAsAsked) {
  const fs::path dir = test::tempDir();
  std::string log;
  const int rc = test::runCli(
      "bench --quick --quiet --voxels two-inch --no-cpu "
      "--no-full-resolution --passes 2 --follow-margin 0 --json " +
          (dir / "bench.json").string(),
      &log);
  ASSERT_EQ(rc, 0) << log;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "bench.json"));
  EXPECT_EQ(report["passes"], 2);
  ASSERT_EQ(report["results"].size(), 1u);  // the GPU row at the auto scale alone
  const auto& row = report["results"][0];
  EXPECT_EQ(row["pipeline"], "gpu");
  EXPECT_EQ(row["image_scale"], 2);
  // Two passes over the scene, each with its own acquisition frame.
  EXPECT_EQ(row["frames"], report["frames"]);
  EXPECT_EQ(row["steady_frames"].get<int>(), row["frames"].get<int>() - 2);
  // --follow-margin 0: every frame classifies the whole region.
  EXPECT_EQ(report["follow_margin_m"], 0.0);
  EXPECT_DOUBLE_EQ(row["classified_share"].get<double>(), 1.0);
  test::expectRefused("bench --quick --passes 0", "--passes");  // CLI11 refuses it
  test::expectRefused("bench --quick --follow-margin -0.1", "--follow-margin");
  // --update-interval 1: every frame updates the models, so every frame classifies the
  // whole region, following or not.
  ASSERT_EQ(test::runCli("bench --quick --quiet --voxels two-inch --no-cpu --no-full-resolution "
                         "--update-interval 1 --json " +
                             (dir / "every.json").string(),
                         &log),
            0)
      << log;
  const auto every = nlohmann::json::parse(std::ifstream(dir / "every.json"));
  EXPECT_EQ(every["update_interval"], 1);
  EXPECT_DOUBLE_EQ(every["results"][0]["classified_share"].get<double>(), 1.0);
  test::expectRefused("bench --quick --update-interval 0", "--update-interval");
  test::expectRefused("run --quick --update-interval 1001", "--update-interval");
}

}  // namespace
}  // namespace hulltrack
