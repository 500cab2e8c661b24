// Round trips of a rig through every calibration format, and the formats' own layouts.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <random>
#include <sstream>

#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// The bench rig with every parameter perturbed, so that no value is round or zero and
// a swapped or dropped field cannot pass.
Rig irregularRig() {
  Rig rig = makeBenchRig(4);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (Camera& c : rig.cameras) {
    c.fx += 10 * u(rng);
    c.fy += 10 * u(rng);
    c.cx += 5 * u(rng);
    c.cy += 5 * u(rng);
    c.distortion = {-0.2 + 0.05 * u(rng), 0.05 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng),
                    0.01 * u(rng)};
    c.R = Eigen::AngleAxisd(0.05 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
              .toRotationMatrix() *
          c.R;
    c.t += Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.1;
  }
  rig.cameras[2].width = 800;  // sizes that differ between cameras
  rig.cameras[2].height = 600;
  return rig;
}

double relativeDifference(double a, double b) {
  return std::abs(a - b) / std::max(1.0, std::max(std::abs(a), std::abs(b)));
}

void expectSameCamera(const Camera& a, const Camera& b, bool with_pose, double tolerance) {
  SCOPED_TRACE(a.name);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_LE(relativeDifference(a.fx, b.fx), tolerance);
  EXPECT_LE(relativeDifference(a.fy, b.fy), tolerance);
  EXPECT_LE(relativeDifference(a.cx, b.cx), tolerance);
  EXPECT_LE(relativeDifference(a.cy, b.cy), tolerance);
  for (int i = 0; i < 5; ++i)
    EXPECT_LE(relativeDifference(a.distortion[i], b.distortion[i]), tolerance) << "k" << i;
  if (!with_pose) return;
  for (int i = 0; i < 9; ++i) EXPECT_LE(relativeDifference(a.R(i), b.R(i)), tolerance);
  for (int i = 0; i < 3; ++i) EXPECT_LE(relativeDifference(a.t(i), b.t(i)), tolerance);
}

void expectSameRig(const Rig& a, const Rig& b, double tolerance = 1e-9) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    expectSameCamera(a.cameras[i], b.cameras[i], true, tolerance);
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CalibFormats, RigFileRoundTrip) {
  const Rig rig = irregularRig();
  const auto file = test::tempDir() / "rig.yml";
  saveRig(rig, file);
  expectSameRig(rig, loadRig(file));
}

TEST(CalibFormats, OpenCvCameraFileRoundTripAndLayout) {
  const Rig rig = irregularRig();
  const auto dir = test::tempDir();
  for (const Camera& cam : rig.cameras) {
    const auto file = dir / (cam.name + ".yml");
    saveOpenCvCamera(cam, file, 0.25);
    const Camera back = loadOpenCvCamera(file, cam.name);
    expectSameCamera(cam, back, false, 1e-9);
    EXPECT_TRUE(back.R.isIdentity());  // intrinsics only
    const std::string text = readText(file);
    for (const char* key : {"camera_matrix:", "distortion_coefficients:", "image_width:",
                            "image_height:", "avg_reprojection_error:"})
      EXPECT_NE(text.find(key), std::string::npos) << key;
  }
}

TEST(CalibFormats, OpenCvCameraFileAsTheSampleWritesIt) {
  // The layout of OpenCV's samples/cpp/calibration.cpp output (XML flavour).
  const auto file = test::tempDir() / "out_camera_data.xml";
  std::ofstream(file) << R"(<?xml version="1.0"?>
<opencv_storage>
<calibration_time>"Mon 01 Jan 2024"</calibration_time>
<image_width>640</image_width>
<image_height>480</image_height>
<board_width>9</board_width>
<board_height>6</board_height>
<square_size>25.</square_size>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows><cols>3</cols><dt>d</dt>
  <data>5.3e+02 0. 3.2e+02 0. 5.31e+02 2.4e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows><cols>1</cols><dt>d</dt>
  <data>-0.28 0.07 1e-3 -2e-4 0.1</data></distortion_coefficients>
<avg_reprojection_error>0.39</avg_reprojection_error>
</opencv_storage>
)";
  const Camera c = loadOpenCvCamera(file, "left");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_DOUBLE_EQ(c.fx, 530);
  EXPECT_DOUBLE_EQ(c.fy, 531);
  EXPECT_DOUBLE_EQ(c.cx, 320);
  EXPECT_DOUBLE_EQ(c.cy, 240);
  EXPECT_DOUBLE_EQ(c.distortion[0], -0.28);
  EXPECT_DOUBLE_EQ(c.distortion[3], -2e-4);
  EXPECT_DOUBLE_EQ(c.distortion[4], 0.1);
}

TEST(CalibFormats, EasyMocapRoundTripAndLayout) {
  const Rig rig = irregularRig();
  const auto dir = test::tempDir();
  saveEasyMocap(rig, dir / "intri.yml", dir / "extri.yml");
  std::vector<std::string> warnings;
  expectSameRig(rig, loadEasyMocap(dir / "intri.yml", dir / "extri.yml", &warnings));
  EXPECT_TRUE(warnings.empty());
  const std::string intri = readText(dir / "intri.yml"), extri = readText(dir / "extri.yml");
  for (const char* key : {"names:", "K_cam1:", "dist_cam1:", "H_cam3:", "W_cam3:"})
    EXPECT_NE(intri.find(key), std::string::npos) << key;
  for (const char* key : {"names:", "R_cam2:", "Rot_cam2:", "T_cam4:"})
    EXPECT_NE(extri.find(key), std::string::npos) << key;
}

TEST(CalibFormats, EasyMocapAsItsWriterWritesIt) {
  // EasyMocap's own writer: 6 decimals, no image size, Rodrigues R_ and matrix Rot_, T in m.
  const auto dir = test::tempDir();
  std::ofstream(dir / "intri.yml") << R"(%YAML:1.0
---
names:
  - "01"
K_01: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [1000.000000, 0.000000, 959.500000, 0.000000, 1001.000000, 539.500000, 0.000000, 0.000000, 1.000000]
dist_01: !!opencv-matrix
  rows: 1
  cols: 5
  dt: d
  data: [-0.100000, 0.010000, 0.000000, 0.000000, 0.000000]
)";
  std::ofstream(dir / "extri.yml") << R"(%YAML:1.0
---
names:
  - "01"
R_01: !!opencv-matrix
  rows: 3
  cols: 1
  dt: d
  data: [0.000000, 0.000000, 1.570796]
T_01: !!opencv-matrix
  rows: 3
  cols: 1
  dt: d
  data: [0.100000, -0.200000, 3.000000]
)";
  std::vector<std::string> warnings;
  const Rig rig = loadEasyMocap(dir / "intri.yml", dir / "extri.yml", &warnings);
  ASSERT_EQ(rig.size(), 1u);
  const Camera& c = rig.cameras[0];
  EXPECT_EQ(c.name, "01");
  EXPECT_EQ(c.width, 1920);  // from the principal point, with a warning
  EXPECT_EQ(c.height, 1080);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_DOUBLE_EQ(c.fy, 1001);
  EXPECT_NEAR(c.R(0, 1), -1.0, 1e-6);  // 90 degrees about z
  EXPECT_DOUBLE_EQ(c.t.z(), 3.0);
}

TEST(CalibFormats, TomlRoundTripInMetresAndMillimetres) {
  const Rig rig = irregularRig();
  const auto dir = test::tempDir();
  saveCalibrationToml(rig, dir / "m.toml");
  expectSameRig(rig, loadCalibrationToml(dir / "m.toml"));
  saveCalibrationToml(rig, dir / "mm.toml", 1e-3);
  expectSameRig(rig, loadCalibrationToml(dir / "mm.toml", 1e-3));
  // Written in mm, read as metres: the translation is 1000 times too large.
  const Rig wrong = loadCalibrationToml(dir / "mm.toml", 1.0);
  EXPECT_NEAR(wrong.cameras[0].t.norm(), 1000 * rig.cameras[0].t.norm(), 1e-6);
}

TEST(CalibFormats, TomlAsAniposeWritesIt) {
  const auto file = test::tempDir() / "calibration.toml";
  std::ofstream(file) << R"([cam_0]
name = "B"
size = [ 1280, 1024,]
matrix = [ [ 1500.5, 0.0, 640.0,], [ 0.0, 1500.5, 512.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.2, 0.05, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 3.141592653589793, 0.0,]
translation = [ 100.0, 200.0, 3000.0,]

[cam_1]
name = "A"
size = [ 1920.0, 1080.0,]
matrix = [ [ 1000.0, 0.0, 960.0,], [ 0.0, 1000.0, 540.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ 0.01, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 0.0, 0.0,]
translation = [ 0.0, 0.0, 0.0,]

[metadata]
adjusted = false
error = 0.0
)";
  const Rig rig = loadCalibrationToml(file, 1e-3);  // Anipose board in mm
  ASSERT_EQ(rig.size(), 2u);
  EXPECT_EQ(rig.cameras[0].name, "B");  // file order, not key order
  EXPECT_EQ(rig.cameras[1].name, "A");
  EXPECT_EQ(rig.cameras[1].width, 1920);
  EXPECT_DOUBLE_EQ(rig.cameras[0].fx, 1500.5);
  EXPECT_DOUBLE_EQ(rig.cameras[0].t.z(), 3.0);
  EXPECT_NEAR(rig.cameras[0].R(0, 0), -1.0, 1e-12);
  EXPECT_DOUBLE_EQ(rig.cameras[1].distortion[0], 0.01);
}

TEST(CalibFormats, ErrorsNameFileCameraAndField) {
  const auto file = test::tempDir() / "bad.toml";
  std::ofstream(file) << "[cam_1]\nname = \"x\"\nsize = [640, 480]\nmatrix = [[1,0,0],[0,1,0]]\n";
  try {
    loadCalibrationToml(file);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.toml"), std::string::npos) << what;
    EXPECT_NE(what.find("'x'"), std::string::npos) << what;
    EXPECT_NE(what.find("matrix"), std::string::npos) << what;
  }
  EXPECT_THROW(loadOpenCvCamera(file.parent_path() / "absent.yml", "c"), Error);
}

}  // namespace
}  // namespace hulltrack
