// Synthetic proof of the calibration: a board seen by the cameras of the standard bench
// rig, and the rig recovered from it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/rig.hpp"
#include "test_calib_support.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

using test::BoardPlacement;

// Corner noise of one frame: 0.1 px, independent from frame to frame (sensor noise).
constexpr double kNoisePx = 0.1;

// Board corners through `camera` (its own pose ignored: the board is placed in the camera
// frame) with Gaussian pixel noise; empty when a corner leaves the image.
BoardDetection projectCorners(const BoardSpec& board, const Camera& camera,
                              const BoardPlacement& placement, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, noise_px);
  Camera at_origin = camera;
  at_origin.R.setIdentity();
  at_origin.t.setZero();
  BoardDetection d;
  for (int id = 0; id < board.cornerCount(); ++id) {
    const cv::Point3d c = board.corner(id);
    const auto p = at_origin.project(placement.R * Eigen::Vector3d(c.x, c.y, c.z) + placement.t);
    if (!p || p->x() < 5 || p->y() < 5 || p->x() > camera.width - 6 || p->y() > camera.height - 6)
      return {};
    d.pixels.emplace_back(float(p->x() + noise(rng)), float(p->y() + noise(rng)));
    d.ids.push_back(id);
  }
  return d;
}

double rotationAngleDegrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180 / M_PI;
}

// The proof of issue 6: intrinsics from a few hundred frames of a hand-held board per
// camera, then every camera's pose from one board on the floor, seen by all four bench
// cameras; the recovered rig against the true one, every corner of every frame with 0.1 px
// of noise. At 4 m the 2 mm bound is 0.05% of the depth, and the focal length's error
// goes straight into the depth, so both halves must use many frames:
// - intrinsics: 300 frames, 40 spread views through cv::calibrateCamera, then the joint
//   refinement over all 300 (focal error about 0.015%, against 0.04% from 40 views);
// - the floor board is static, so its corners are averaged over 50 frames (2 s of video):
//   its pose alone (true intrinsics) is then up to 0.6 mm off, against up to 2.4 mm from
//   one frame.
// Over 15 seeds the worst of the four cameras is 0.6-1.8 mm and 0.019-0.035 degrees (with
// 40 views and one floor frame: 2-5 mm, up to 0.1 degrees).
TEST(CalibSynthetic, RecoversTheBenchRigFromProjectedCorners) {
  const Rig truth = makeBenchRig(4);
  const BoardSpec handheld = BoardSpec::parse("chess:9x6:0.07");  // 0.56 m x 0.35 m
  const BoardSpec floor = BoardSpec::parse("chess:13x9:0.1");     // 1.2 m x 0.8 m
  // The floor board lies face up, so its frame has Z down: x_world = A x_board + origin.
  const Eigen::Matrix3d A = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d origin(-0.8, 0.5, 0.0);
  std::mt19937 rng(2024);
  Rig recovered;
  for (const Camera& cam : truth.cameras) {
    SCOPED_TRACE(cam.name);
    std::vector<BoardDetection> views;
    while (views.size() < 300) {
      BoardDetection d =
          projectCorners(handheld, cam, test::randomPlacement(handheld, rng), kNoisePx, rng);
      if (d.found()) views.push_back(std::move(d));
    }
    const IntrinsicsResult intr = calibrateIntrinsics(handheld, {cam.width, cam.height}, views);
    EXPECT_EQ(intr.views_used, 300);
    EXPECT_LT(intr.rms_px, 0.15);
    EXPECT_NEAR(intr.camera.fx, cam.fx, 0.005 * cam.fx);
    EXPECT_NEAR(intr.camera.fy, cam.fy, 0.005 * cam.fx);
    EXPECT_NEAR(intr.camera.cx, cam.cx, 0.005 * cam.fx);
    EXPECT_NEAR(intr.camera.cy, cam.cy, 0.005 * cam.fx);

    // The floor board in this camera's frame: x_cam = R (A x_board + origin) + t.
    const BoardPlacement on_floor{cam.R * A, cam.R * origin + cam.t};
    std::vector<BoardDetection> frames;
    for (int frame = 0; frame < 50; ++frame)
      frames.push_back(projectCorners(floor, cam, on_floor, kNoisePx, rng));
    ASSERT_TRUE(frames[0].found()) << "the floor board leaves the image";
    const BoardDetection seen = meanDetection(frames);
    ASSERT_EQ(seen.ids.size(), std::size_t(floor.cornerCount()));
    Camera with_intrinsics = intr.camera;
    with_intrinsics.name = cam.name;
    const BoardPose pose = solveBoardPose(floor, with_intrinsics, seen);
    EXPECT_LT(pose.rms_px, 0.05);
    recovered.cameras.push_back(pose.camera);
  }
  // Board frame -> Z-up world on the floor, then the board's known offset on the floor.
  Rig world = boardFrameToZUp(recovered);
  for (Camera& c : world.cameras) c.t -= c.R * origin;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    SCOPED_TRACE(truth.cameras[i].name);
    const double centre_error = (world.cameras[i].centre() - truth.cameras[i].centre()).norm();
    const double rotation_error = rotationAngleDegrees(world.cameras[i].R, truth.cameras[i].R);
    std::printf("%s: centre %.2f mm, rotation %.3f degrees off\n", truth.cameras[i].name.c_str(),
                centre_error * 1e3, rotation_error);
    EXPECT_LT(centre_error, 0.002);
    EXPECT_LT(rotation_error, 0.1);
  }
}

TEST(CalibSynthetic, ZUpTurnsTheBoardFrameAboutX) {
  Rig rig = makeBenchRig(2);
  const Rig up = boardFrameToZUp(rig);
  for (std::size_t i = 0; i < rig.size(); ++i) {
    const Eigen::Vector3d c = rig.cameras[i].centre(), u = up.cameras[i].centre();
    EXPECT_NEAR(u.x(), c.x(), 1e-12);
    EXPECT_NEAR(u.y(), -c.y(), 1e-12);
    EXPECT_NEAR(u.z(), -c.z(), 1e-12);
    EXPECT_NEAR(up.cameras[i].R.determinant(), 1.0, 1e-12);
  }
}

// Detection on rendered images (distortion, blur, noise) and calibration from them.
TEST(CalibSynthetic, IntrinsicsFromRenderedViews) {
  const Camera cam = makeBenchRig(1).cameras[0];
  const BoardSpec board = BoardSpec::parse("chess:9x6:0.05");
  std::mt19937 rng(5);
  std::vector<BoardDetection> views;
  int rendered = 0;
  while (views.size() < 25 && rendered < 60) {
    const BoardPlacement placement = test::randomPlacement(board, rng);
    if (!projectCorners(board, cam, placement, 0, rng).found()) continue;
    const cv::Mat image = test::renderBoard(board, cam, placement, rng);
    ++rendered;
    BoardDetection d = detectBoard(board, image);
    if (d.found()) views.push_back(std::move(d));
  }
  ASSERT_GE(views.size(), 20u) << "detected in " << views.size() << " of " << rendered;
  const IntrinsicsResult r = calibrateIntrinsics(board, {cam.width, cam.height}, views);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.camera.fx, cam.fx, 0.005 * cam.fx);
  EXPECT_NEAR(r.camera.fy, cam.fy, 0.005 * cam.fx);
  EXPECT_NEAR(r.camera.cx, cam.cx, 0.005 * cam.fx);
  EXPECT_NEAR(r.camera.cy, cam.cy, 0.005 * cam.fx);
  EXPECT_NEAR(r.camera.distortion[0], cam.distortion[0], 0.02);
}

TEST(CalibSynthetic, CheckerboardLabellingIsCanonical) {
  // An asymmetric board keeps its origin at the dark outer corner square whatever the
  // in-plane rotation: half-turned placements must give the same board frame.
  const Camera cam = makeBenchRig(1).cameras[0];
  const BoardSpec board = BoardSpec::parse("chess:9x6:0.05");
  std::mt19937 rng(9);
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < 8; ++trial) {
    const BoardPlacement placement = test::randomPlacement(board, rng);
    const BoardDetection truth = projectCorners(board, cam, placement, 0, rng);
    if (!truth.found()) continue;
    const BoardDetection d = detectBoard(board, test::renderBoard(board, cam, placement, rng));
    if (!d.found()) continue;
    ++checked;
    for (std::size_t i = 0; i < d.pixels.size(); ++i)
      ASSERT_LT(cv::norm(d.pixels[i] - truth.pixels[d.ids[i]]), 0.5) << "corner " << i;
  }
  EXPECT_GE(checked, 5);
}

TEST(CalibSynthetic, CharucoCornersAreFoundWithTheirIds) {
  // OpenCV's own drawing of the board, seen at an angle (a homography): every detected
  // corner must sit where the homography puts it and carry the id BoardSpec::corner()
  // places there.
  const BoardSpec board = BoardSpec::parse("charuco:7x5:0.04:0.03:4x4_50");
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto charuco = cv::aruco::CharucoBoard::create(7, 5, 0.04f, 0.03f, dictionary);
  cv::Mat drawn;
  charuco->draw({700, 500}, drawn, 0, 1);  // 100 px per square
  cv::Mat flat(600, 800, CV_8U, cv::Scalar(255));
  drawn.copyTo(flat(cv::Rect(50, 50, 700, 500)));
  const BoardDetection straight = detectBoard(board, flat);
  ASSERT_EQ(straight.ids.size(), 24u);
  const std::vector<cv::Point2f> from{{0, 0}, {800, 0}, {800, 600}, {0, 600}};
  const std::vector<cv::Point2f> to{{90, 60}, {560, 110}, {600, 430}, {40, 400}};
  const cv::Mat H = cv::getPerspectiveTransform(from, to);
  // Warped at twice the size and averaged down, so the board is not aliased: pixel centre
  // x of the image is 2x + 0.5 at twice the size.
  const cv::Mat twice = (cv::Mat_<double>(3, 3) << 2, 0, 0.5, 0, 2, 0.5, 0, 0, 1);
  cv::Mat big, seen;
  cv::warpPerspective(flat, big, twice * H, {1280, 960}, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      128);
  cv::resize(big, seen, {640, 480}, 0, 0, cv::INTER_AREA);
  const BoardDetection d = detectBoard(board, seen);
  ASSERT_GE(d.ids.size(), 20u);
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    const auto at = std::find(straight.ids.begin(), straight.ids.end(), d.ids[i]);
    ASSERT_NE(at, straight.ids.end());
    std::vector<cv::Point2f> in{straight.pixels[at - straight.ids.begin()]}, expected;
    cv::perspectiveTransform(in, expected, H);
    EXPECT_LT(cv::norm(expected[0] - d.pixels[i]), 0.5) << "id " << d.ids[i];
    // Ids follow BoardSpec::corner(): x along the drawn rows, y down the drawn columns.
    const cv::Point3d c = board.corner(d.ids[i]);
    const cv::Point2f drawn_at = straight.pixels[at - straight.ids.begin()];
    EXPECT_NEAR(drawn_at.x, 150 + c.x / 0.04 * 100, 1.0);
    EXPECT_NEAR(drawn_at.y, 150 + c.y / 0.04 * 100, 1.0);
  }
}

TEST(CalibSynthetic, TooFewViewsSaysHowMany) {
  const BoardSpec board = BoardSpec::parse("chess:9x6:0.05");
  try {
    calibrateIntrinsics(board, {640, 480}, std::vector<BoardDetection>(2));
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("0 usable views"), std::string::npos) << what;
    EXPECT_NE(what.find("at least 6"), std::string::npos) << what;
  }
}

TEST(CalibSynthetic, BoardSpecParsing) {
  const BoardSpec b = BoardSpec::parse("chess:8x6:0.115");
  EXPECT_EQ(b.cornerCount(), 48);
  EXPECT_TRUE(b.orientationAmbiguous());  // 9x7 squares: same after a half turn
  EXPECT_FALSE(BoardSpec::parse("chess:9x6:0.025").orientationAmbiguous());
  EXPECT_NEAR(b.corner(9).x, 0.115, 1e-15);
  EXPECT_NEAR(b.corner(9).y, 0.115, 1e-15);
  const BoardSpec c = BoardSpec::parse("charuco:7x5:0.04:0.03:5x5_100");
  EXPECT_EQ(c.cornerCount(), 24);
  EXPECT_EQ(c.dictionary, "5x5_100");
  EXPECT_THROW(BoardSpec::parse("chess:8x6"), Error);
  EXPECT_THROW(BoardSpec::parse("chess:8x6:115"), Error);  // millimetres, not metres
  EXPECT_THROW(BoardSpec::parse("charuco:7x5:0.04:0.05"), Error);
  EXPECT_THROW(BoardSpec::parse("charuco:7x5:0.04:0.03:9x9_50"), Error);
}

}  // namespace
}  // namespace hulltrack
