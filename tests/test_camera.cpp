#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <random>

#include "hulltrack/camera.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

Camera randomCamera(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Camera c;
  c.name = "random";
  c.width = 640;
  c.height = 480;
  c.fx = 500 + 100 * u(rng);
  c.fy = c.fx * (1 + 0.01 * u(rng));
  c.cx = 320 + 10 * u(rng);
  c.cy = 240 + 10 * u(rng);
  c.distortion = {-0.3 + 0.1 * u(rng), 0.1 * u(rng), 0.001 * u(rng), 0.001 * u(rng),
                  0.02 * u(rng)};
  c.R = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
  c.t = Eigen::Vector3d(u(rng), u(rng), 4 + u(rng));
  return c;
}

TEST(Camera, ProjectionAgreesWithOpenCvProjectPoints) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Camera cam = randomCamera(rng);
    std::vector<cv::Point3d> world;
    std::vector<Eigen::Vector2d> ours;
    while (world.size() < 200) {
      // Random points in front of the camera, within the image's field of view.
      const Eigen::Vector3d pc(0.6 * u(rng), 0.45 * u(rng), 1.0);
      const Eigen::Vector3d pw = cam.R.transpose() * (pc * (2 + 3 * (u(rng) + 1)) - cam.t);
      const auto pix = cam.project(pw);
      ASSERT_TRUE(pix.has_value());
      world.emplace_back(pw.x(), pw.y(), pw.z());
      ours.push_back(*pix);
    }
    const std::vector<cv::Point2d> theirs = test::projectWithOpenCv(cam, world);
    for (std::size_t i = 0; i < world.size(); ++i) {
      EXPECT_NEAR(ours[i].x(), theirs[i].x, 1e-6);
      EXPECT_NEAR(ours[i].y(), theirs[i].y, 1e-6);
    }
  }
}

TEST(Camera, RayThroughProjectedPixelHitsThePoint) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Camera cam = randomCamera(rng);
    const Eigen::Vector3d pc(0.5 * u(rng), 0.4 * u(rng), 3.0);
    const Eigen::Vector3d pw = cam.R.transpose() * (pc - cam.t);
    const Eigen::Vector3d ray = cam.rayDirection(*cam.project(pw));
    const Eigen::Vector3d expected = (pw - cam.centre()).normalized();
    EXPECT_LT((ray - expected).norm(), 1e-9);
  }
}

TEST(Camera, BehindTheCameraDoesNotProject) {
  Camera cam;
  cam.name = "c";
  cam.width = cam.height = 10;
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_TRUE(cam.project(Eigen::Vector3d(0, 0, 1)).has_value());
}

TEST(Camera, ValidateNamesTheField) {
  Camera cam;
  cam.name = "left";
  cam.width = 640;
  cam.height = 480;
  cam.fx = std::nan("");
  try {
    cam.validate();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos);
  }
}

TEST(Rig, BenchRigLooksAtTheCaptureVolume) {
  const Rig rig = makeBenchRig(4);
  ASSERT_EQ(rig.size(), 4u);
  for (const Camera& cam : rig.cameras) {
    EXPECT_NEAR(cam.centre().z(), 2.2, 1e-12);
    EXPECT_NEAR(cam.centre().head<2>().norm(), 3.5, 1e-12);
    const auto pix = cam.project(Eigen::Vector3d(0, 0, 1));
    ASSERT_TRUE(pix);
    EXPECT_NEAR(pix->x(), 319.5, 1e-9);
    EXPECT_NEAR(pix->y(), 239.5, 1e-9);
    // The person's feet and head at the centre are in view.
    EXPECT_TRUE(cam.inImage(*cam.project(Eigen::Vector3d(0, 0, 0))));
    EXPECT_TRUE(cam.inImage(*cam.project(Eigen::Vector3d(0, 0, 2))));
  }
}

TEST(Rig, SaveLoadRoundTripInEveryFormat) {
  const Rig rig = makeBenchRig(3);
  for (const char* ext : {".yml", ".xml", ".json"}) {
    const auto path = test::tempDir() / (std::string("rig") + ext);
    saveRig(rig, path);
    const Rig back = loadRig(path);
    ASSERT_EQ(back.size(), rig.size()) << ext;
    for (std::size_t i = 0; i < rig.size(); ++i) {
      const Camera &a = rig.cameras[i], &b = back.cameras[i];
      EXPECT_EQ(a.name, b.name);
      EXPECT_EQ(a.width, b.width);
      EXPECT_NEAR(a.fx, b.fx, 1e-12);
      EXPECT_LT((a.R - b.R).norm(), 1e-12) << ext;
      EXPECT_LT((a.t - b.t).norm(), 1e-12) << ext;
      for (int k = 0; k < 5; ++k) EXPECT_NEAR(a.distortion[k], b.distortion[k], 1e-15);
    }
  }
}

TEST(Rig, MalformedFileNamesFileCameraAndField) {
  const auto dir = test::tempDir();
  const auto path = dir / "bad.yml";
  {
    std::ofstream f(path);
    f << "%YAML:1.0\n---\ncameras:\n  - name: camA\n    image_width: 640\n"
         "    image_height: 480\n    camera_matrix: !!opencv-matrix\n      rows: 3\n"
         "      cols: 3\n      dt: d\n      data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
         "    distortion_coefficients: !!opencv-matrix\n      rows: 1\n      cols: 3\n"
         "      dt: d\n      data: [0, 0, 0]\n"
         "    rotation: !!opencv-matrix\n      rows: 3\n      cols: 1\n      dt: d\n"
         "      data: [0, 0, 0]\n"
         "    translation: !!opencv-matrix\n      rows: 3\n      cols: 1\n      dt: d\n"
         "      data: [0, 0, 4]\n";
  }
  try {
    loadRig(path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("camA"), std::string::npos) << msg;
    EXPECT_NE(msg.find("distortion_coefficients"), std::string::npos) << msg;
  }
  {
    std::ofstream f(dir / "garbage.yml");
    f << "this: [is not: closed\n";
  }
  EXPECT_THROW(loadRig(dir / "garbage.yml"), Error);
  EXPECT_THROW(loadRig(dir / "missing.yml"), Error);
}

TEST(Rig, ReadsUtrechtConfigInMetres) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  // The data README gives the camera centres in millimetres.
  const Eigen::Vector3d expected[4] = {
      {3485, 4446, -1803}, {314, 4607, -1683}, {-3480, 139, -2107}, {-3040, 4143, -1651}};
  for (int i = 0; i < 4; ++i) {
    const std::string name = "cam" + std::to_string(i + 1);
    const Camera cam = loadUtrechtCamera(test::dataRoot() / "utrecht4" / name / "config.xml",
                                         name, 644, 486);
    EXPECT_LT((cam.centre() - expected[i] * 1e-3).norm(), 0.002) << name;
    EXPECT_NEAR(cam.distortion[0], -0.37, 0.02);
  }
}

}  // namespace
}  // namespace hulltrack
