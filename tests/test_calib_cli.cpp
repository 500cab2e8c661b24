// `hulltrack calibrate ...` end to end on rendered boards and converted files.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>

#include "hulltrack/calibration.hpp"
#include "hulltrack/rig.hpp"
#include "test_calib_support.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// Writes `count` rendered views of `board` through `camera` as PNGs; every fifth frame
// shows no board (the empty scene), as real footage has frames without one.
std::filesystem::path renderFrames(const BoardSpec& board, const Camera& camera, int count,
                                   unsigned seed) {
  const auto dir = test::tempDir() / "frames";
  std::filesystem::create_directories(dir);
  std::mt19937 rng(seed);
  for (int i = 0; i < count; ++i) {
    test::BoardPlacement placement = test::randomPlacement(board, rng);
    if (i % 5 == 4) placement.t.x() += 50;  // far outside the view: an empty frame
    cv::imwrite((dir / cv::format("%04d.png", i)).string(),
                test::renderBoard(board, camera, placement, rng));
  }
  return dir;
}

TEST(CalibCli, IntrinsicsFromRenderedFrames) {
  const Camera truth = makeBenchRig(1).cameras[0];
  const BoardSpec board = BoardSpec::parse("chess:9x6:0.05");
  const auto frames = renderFrames(board, truth, 45, 3);
  const auto out = frames.parent_path() / "camera.yml";
  std::string text;
  const int rc = test::runCli("calibrate intrinsics --board chess:9x6:0.05 --name bench --input " +
                                  frames.string() + " --out " + out.string(),
                              &text);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("RMS reprojection error"), std::string::npos) << text;
  EXPECT_NE(text.find("views used"), std::string::npos) << text;
  // The progress bar's last line: every frame examined, and how many showed the board.
  const std::regex progress(R"(45/45 frames, [0-9.]+ frames/s, board in \d+)");
  EXPECT_TRUE(std::regex_search(text, progress)) << text;
  const Camera c = loadOpenCvCamera(out, "bench");
  EXPECT_EQ(c.width, 640);
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fx);
  EXPECT_NEAR(c.cx, truth.cx, 0.005 * truth.fx);
  EXPECT_NEAR(c.cy, truth.cy, 0.005 * truth.fx);
}

TEST(CalibCli, BoardNeverFoundSaysWhatWasLookedFor) {
  const auto dir = test::tempDir() / "empty";
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 4; ++i)
    cv::imwrite((dir / cv::format("%02d.png", i)).string(),
                cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 100, 110)));
  std::string text;
  const int rc = test::runCli("calibrate intrinsics --board chess:9x6:0.05 --input " +
                                  dir.string() + " --out " + (dir / "c.yml").string(),
                              &text);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("never found in 4 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("9x6 inner corners (54 corners)"), std::string::npos) << text;
}

TEST(CalibCli, CountsOutOfRangeAreRefused) {
  const auto dir = test::tempDir();
  const std::string intrinsics = "calibrate intrinsics --board chess:9x6:0.05 --input " +
                                 dir.string() + " --out " + (dir / "c.yml").string();
  test::expectRefused(intrinsics + " --step -1", "--step");
  test::expectRefused(intrinsics + " --max-views 0", "--max-views");
  test::expectRefused(intrinsics + " --min-views 0", "--min-views");
  test::expectRefused("calibrate extrinsics --board chess:8x6:0.115 --rig " +
                          (dir / "rig.yml").string() + " --input cam1=" + dir.string() + " --out " +
                          (dir / "r.yml").string() + " --average 0",
                      "--average");
}

TEST(CalibCli, TooFewViewsSaysHowManyAreNeeded) {
  const Camera cam = makeBenchRig(1).cameras[0];
  const BoardSpec board = BoardSpec::parse("chess:9x6:0.05");
  const auto frames = renderFrames(board, cam, 3, 8);
  std::string text;
  const int rc =
      test::runCli("calibrate intrinsics --board chess:9x6:0.05 --input " + frames.string() +
                       " --out " + (frames.parent_path() / "c.yml").string(),
                   &text);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("found in only 3 of 3 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("at least 6"), std::string::npos) << text;
}

TEST(CalibCli, SymmetricBoardIsWarnedAbout) {
  // 8x6 inner corners = 9x7 squares: the same after a half turn.
  const Camera cam = makeBenchRig(1).cameras[0];
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.05");
  const auto frames = renderFrames(board, cam, 10, 4);
  std::string text;
  const int rc =
      test::runCli("calibrate intrinsics --board chess:8x6:0.05 --input " + frames.string() +
                       " --out " + (frames.parent_path() / "c.yml").string(),
                   &text);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("warning: camera 'camera': the checkerboard 8x6"), std::string::npos) << text;
  EXPECT_NE(text.find("half turn"), std::string::npos) << text;
}

TEST(CalibCli, ConvertThroughEveryFormatKeepsTheRig) {
  const auto dir = test::tempDir();
  Rig rig = makeBenchRig(3);
  rig.cameras[1].distortion = {-0.21, 0.033, 1.5e-4, -2.5e-4, 0.0071};
  saveRig(rig, dir / "rig.yml");
  std::filesystem::create_directories(dir / "easymocap");
  const std::vector<std::string> steps{"--from " + (dir / "rig.yml").string() + " --to " +
                                           (dir / "a.toml").string() + " --toml-units mm",
                                       "--from " + (dir / "a.toml").string() +
                                           " --toml-units mm --to " + (dir / "easymocap").string(),
                                       "--from " + (dir / "easymocap" / "intri.yml").string() +
                                           " --to " + (dir / "back.json").string()};
  for (const std::string& args : steps) {
    std::string text;
    ASSERT_EQ(test::runCli("calibrate convert " + args, &text), 0) << args << "\n" << text;
    EXPECT_NE(text.find("converted 3 cameras"), std::string::npos) << text;
  }
  const Rig back = loadRig(dir / "back.json");
  ASSERT_EQ(back.size(), rig.size());
  for (std::size_t i = 0; i < rig.size(); ++i) {
    const Camera &a = rig.cameras[i], &b = back.cameras[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width, b.width);
    EXPECT_NEAR(a.fx, b.fx, 1e-9 * a.fx);
    EXPECT_NEAR(a.distortion[4], b.distortion[4], 1e-9);
    EXPECT_LT((a.R - b.R).norm(), 1e-9);
    EXPECT_LT((a.t - b.t).norm(), 1e-9 * a.t.norm());
  }
  std::string text;
  EXPECT_EQ(test::runCli("calibrate convert --from " + (dir / "rig.yml").string() + " --to " +
                             (dir / "x.toml").string() + " --toml-units cm",
                         &text),
            1);
  EXPECT_NE(text.find("--toml-units must be m or mm"), std::string::npos) << text;
}

}  // namespace
}  // namespace hulltrack
