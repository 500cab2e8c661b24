// Extrinsics on real footage: utrecht4's floor checkerboard (8x6 inner corners, 115 mm),
// with the intrinsics of its config.xml files. OpenCV's detector finds the board in cam2
// and cam3; cam1 and cam4 see it at a grazing angle, so their four outer inner corners are
// given, as a user would read them off the image (read off frame 0 of each
// checkerboard.avi, rounded to whole pixels).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

const BoardOutline kCam1Outline{{{357, 302}, {428, 321}, {387, 340}, {313, 317}}};
const BoardOutline kCam4Outline{{{232, 350}, {297, 331}, {343, 343}, {278, 367}}};

std::filesystem::path utrecht() { return test::dataRoot() / "utrecht4"; }

Rig configRig() {
  Rig rig;
  for (int i = 1; i <= 4; ++i) {
    const std::string name = "cam" + std::to_string(i);
    rig.cameras.push_back(loadUtrechtCamera(utrecht() / name / "config.xml", name, 644, 486));
  }
  return rig;
}

cv::Mat boardImage(const std::string& camera) {
  auto source = FrameSource::open((utrecht() / camera / "checkerboard.avi").string());
  return meanFrame(*source, 10);
}

TEST(CalibUtrecht, ExtrinsicsReprojectUnderOnePixelInEveryCamera) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  std::vector<ExtrinsicsView> views;
  for (const Camera& c : config.cameras) views.push_back({c.name, boardImage(c.name), {}});
  views[0].outline = kCam1Outline;
  views[3].outline = kCam4Outline;
  const ExtrinsicsResult result = calibrateExtrinsics(board, config, views);
  ASSERT_EQ(result.cameras.size(), 4u);
  EXPECT_EQ(result.cameras[1].method, "detected");
  EXPECT_EQ(result.cameras[2].method, "detected");
  for (const CameraExtrinsics& c : result.cameras) {
    SCOPED_TRACE(c.pose.camera.name);
    EXPECT_EQ(c.pose.corners, 48);
    EXPECT_LT(c.pose.rms_px, 1.0);
    // config.xml's own rig is 6-10 px off on the same corners: ours must be far better.
    EXPECT_GT(c.prior_rms_px, 4.0);
    EXPECT_LT(c.pose.rms_px, c.prior_rms_px / 4);
    // Same board frame as config.xml (origin and axes, not a half-turned board): the
    // orientations agree to a few degrees and the cameras stay above the floor (Z down).
    const Camera& prior = config.cameras[config.indexOf(c.pose.camera.name)];
    EXPECT_LT(Eigen::AngleAxisd(c.pose.camera.R * prior.R.transpose()).angle() * 180 / M_PI, 5.0);
    EXPECT_LT(c.pose.camera.centre().z(), -1.0);
  }
  EXPECT_TRUE(result.warnings.empty()) << result.warnings.front();
}

TEST(CalibUtrecht, OutlineRefinementAgreesWithTheDetector) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  // Where the detector works (cam2), an outline 1-2 px off refines to the detector's
  // corners: the refinement measures the corners and does not just follow the outline.
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  const Camera& cam2 = config.cameras[1];
  const cv::Mat image = boardImage("cam2");
  const BoardDetection detected = orientLikePrior(board, cam2, detectBoard(board, image));
  ASSERT_TRUE(detected.found());
  const BoardOutline rough{{{detected.pixels[0].x + 1.5, detected.pixels[0].y - 1.0},
                            {detected.pixels[7].x - 1.2, detected.pixels[7].y + 1.2},
                            {detected.pixels[47].x + 0.8, detected.pixels[47].y + 1.4},
                            {detected.pixels[40].x - 1.5, detected.pixels[40].y - 0.6}}};
  const BoardDetection refined = refineBoardFromOutline(board, cam2, image, rough);
  double sum_sq = 0;
  for (int i = 0; i < 48; ++i)
    sum_sq += std::pow(cv::norm(refined.pixels[i] - detected.pixels[i]), 2);
  EXPECT_LT(std::sqrt(sum_sq / 48), 0.4);
}

TEST(CalibUtrecht, CommandLineWritesAZUpRig) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir();
  saveRig(configRig(), dir / "config_rig.yml");
  const auto u = utrecht();
  std::string out;
  const int rc = test::runCli("calibrate extrinsics --board chess:8x6:0.115 --rig " +
                                  (dir / "config_rig.yml").string() +
                                  " --input cam1=" + (u / "cam1" / "checkerboard.avi").string() +
                                  " --input cam4=" + (u / "cam4" / "checkerboard.avi").string() +
                                  " --corners cam1=357,302,428,321,387,340,313,317"
                                  " --corners cam4=232,350,297,331,343,343,278,367 --z-up --out " +
                                  (dir / "rig.toml").string(),
                              &out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("RMS mm@board"), std::string::npos) << out;
  EXPECT_NE(out.find("given corners"), std::string::npos) << out;
  // cam2 and cam3 had no view: said so, and their poses are config.xml's.
  EXPECT_NE(out.find("camera 'cam2': no view given"), std::string::npos) << out;
  const Rig rig = loadCalibrationToml(dir / "rig.toml");
  ASSERT_EQ(rig.size(), 4u);
  EXPECT_GT(rig.cameras[0].centre().z(), 1.0);  // Z up: cameras above the floor
  EXPECT_GT(rig.cameras[3].centre().z(), 1.0);
}

TEST(CalibUtrecht, BadOutlineIsRefused) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  // The outline of cam1 given in the wrong order (a mirrored board).
  const BoardOutline mirrored{kCam1Outline[1], kCam1Outline[0], kCam1Outline[3], kCam1Outline[2]};
  EXPECT_THROW(refineBoardFromOutline(board, config.cameras[0], boardImage("cam1"), mirrored),
               Error);
}

}  // namespace
}  // namespace hulltrack
