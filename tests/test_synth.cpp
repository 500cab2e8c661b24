// The synthetic capture: renderer geometry against the camera model, the sequence, the
// dataset command.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/synth.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

Rig oneCamera(std::array<double, 5> distortion) {
  Rig rig = makeBenchRig(4);
  rig.cameras.resize(1);
  rig.cameras[0].distortion = distortion;
  return rig;
}

cv::Mat renderMask(const Rig& rig, const std::vector<BodyPrimitive>& body) {
  BodyRenderer renderer(rig, RenderOptions{});
  std::vector<cv::Mat> images, masks;
  const cv::Mat bg(rig.cameras[0].height, rig.cameras[0].width, CV_8UC3, cv::Scalar(128, 128, 128));
  renderer.render(body, {bg}, 0, images, &masks);
  return masks[0];
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  const double both = cv::countNonZero(a & b), either = cv::countNonZero(a | b);
  return either > 0 ? both / either : 0;
}

// Points on a capsule's surface: the cylinder and both hemispherical caps.
std::vector<Eigen::Vector3d> capsuleSurface(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                            double r) {
  const Eigen::Vector3d axis = (b - a).normalized();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= 400; ++i)
    for (int k = 0; k < 360; ++k) {
      const double phi = 2 * M_PI * k / 360;
      const Eigen::Vector3d ring = std::cos(phi) * u + std::sin(phi) * v;
      points.push_back(a + (b - a) * (i / 400.0) + r * ring);
      const double theta = M_PI / 2 * i / 400.0;  // caps, pole to equator
      points.push_back(a + r * (std::cos(theta) * ring - std::sin(theta) * axis));
      points.push_back(b + r * (std::cos(theta) * ring + std::sin(theta) * axis));
    }
  return points;
}

// The analytic silhouette: the pixels whose centres lie in the hull of the projected
// surface points (a capsule's image is convex through a pinhole; with mild distortion
// almost so).
cv::Mat projectedSilhouette(const Camera& cam, const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point2f> pixels, hull;
  for (const Eigen::Vector3d& p : points)
    if (auto px = cam.project(p)) pixels.emplace_back(float(px->x()), float(px->y()));
  cv::convexHull(pixels, hull);
  cv::Mat mask = cv::Mat::zeros(cam.height, cam.width, CV_8UC1);
  const cv::Rect box = cv::boundingRect(hull) & cv::Rect(0, 0, cam.width, cam.height);
  for (int v = box.y; v < box.y + box.height; ++v)
    for (int u = box.x; u < box.x + box.width; ++u)
      if (cv::pointPolygonTest(hull, cv::Point2f(float(u), float(v)), false) >= 0)
        mask.at<uchar>(v, u) = 255;
  return mask;
}

TEST(Synth, CapsuleSilhouetteMatchesItsProjection) {
  for (const auto& distortion :
       {std::array<double, 5>{0, 0, 0, 0, 0}, std::array<double, 5>{-0.05, 0.01, 0, 0, 0}}) {
    const Rig rig = oneCamera(distortion);
    const Eigen::Vector3d a(0.3, -0.2, 0.6), b(-0.2, 0.3, 1.4);
    const double r = 0.08;
    const cv::Mat rendered =
        renderMask(rig, {BodyPrimitive::capsule(BodyPart::LeftThigh, a, b, r)});
    const cv::Mat analytic = projectedSilhouette(rig.cameras[0], capsuleSurface(a, b, r));
    EXPECT_GT(cv::countNonZero(rendered), 3000);
    EXPECT_GT(iou(rendered, analytic), 0.98) << "k1 = " << distortion[0];
  }
}

TEST(Synth, DistortedCameraRendersWhereProjectPointsPutsPoints) {
  // Strong distortion, so that a renderer ignoring it would be off by many pixels.
  Rig rig = oneCamera({-0.3, 0.1, 0.001, -0.0015, 0});
  const Camera& cam = rig.cameras[0];
  int tested = 0;
  for (const Eigen::Vector2d target :
       {Eigen::Vector2d(320, 240), Eigen::Vector2d(60, 50), Eigen::Vector2d(590, 420),
        Eigen::Vector2d(80, 440), Eigen::Vector2d(600, 70)}) {
    // A point at ~3.5 m along the target pixel's ray; a 2 cm sphere there is ~3 px across.
    const Eigen::Vector3d centre = cam.centre() + 3.5 * cam.rayDirection(target);
    const cv::Mat mask = renderMask(rig, {BodyPrimitive::sphere(BodyPart::Head, centre, 0.02)});
    const cv::Moments m = cv::moments(mask, true);
    ASSERT_GT(m.m00, 5) << "sphere not rendered near " << target.transpose();
    const std::vector<cv::Point2d> projected =
        test::projectWithOpenCv(cam, {{centre.x(), centre.y(), centre.z()}});
    EXPECT_NEAR(m.m10 / m.m00, projected[0].x, 0.5) << target.transpose();
    EXPECT_NEAR(m.m01 / m.m00, projected[0].y, 0.5) << target.transpose();
    ++tested;
  }
  EXPECT_EQ(tested, 5);
}

SynthOptions quickOptions() {
  SynthOptions o;
  o.first_bvh_frame = 0;
  o.end_bvh_frame = 120;  // one second of motion
  o.empty_scene_frames = 3;
  return o;
}

// The quick options with utrecht4's real empty room behind each camera (by name), two
// of its frames as the empty scene.
SynthOptions overUtrechtRoom(const Rig& rig) {
  SynthOptions o = quickOptions();
  o.empty_scene_frames = 2;
  for (const Camera& cam : rig.cameras)
    o.background_paths.push_back(
        (test::dataRoot() / "utrecht4" / cam.name / "background.avi").string());
  return o;
}

const Bvh& cmuMotion() {
  static const Bvh bvh = readBvh(test::dataRoot() / "mocap" / "cmu_131_01_metres.bvh");
  return bvh;
}

TEST(Synth, SequenceStartsWithTheInitialisationPoseThenTheMotion) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh& bvh = cmuMotion();
  const SyntheticScene scene(bvh, recogniseJointRoles(bvh), makeBenchRig(4), quickOptions());
  // 1 s hold + 0.5 s blend at 30 fps, then 120 mocap frames at 120 Hz -> 30 frames.
  EXPECT_EQ(scene.frameCount(), 30 + 15 + 30);
  EXPECT_EQ(scene.truth(0).phase, "tpose");
  EXPECT_EQ(scene.truth(29).phase, "tpose");
  EXPECT_EQ(scene.truth(30).phase, "blend");
  EXPECT_EQ(scene.truth(45).phase, "motion");
  // 120 Hz (the file says 0.008333 s) resampled to 30 fps: every 4th mocap frame.
  EXPECT_NEAR(scene.truth(46).bvh_frame, 4.0, 1e-3);

  // T-pose: arms horizontal and stretched sideways, legs apart, standing on the floor.
  const FrameTruth t = scene.truth(0);
  auto at = [&](Joint j) { return t.joints[int(j)]; };
  for (auto [shoulder, wrist] : {std::pair{Joint::LeftShoulder, Joint::LeftWrist},
                                 std::pair{Joint::RightShoulder, Joint::RightWrist}}) {
    EXPECT_NEAR(at(wrist).z(), at(shoulder).z(), 0.01);
    EXPECT_GT((at(wrist) - at(shoulder)).norm(), 0.35);
  }
  const Eigen::Vector3d across = at(Joint::LeftWrist) - at(Joint::RightWrist);
  EXPECT_GT(across.norm(), 1.1);
  EXPECT_GT((at(Joint::LeftAnkle) - at(Joint::RightAnkle)).norm(),
            (at(Joint::LeftHip) - at(Joint::RightHip)).norm() + 0.1);
  EXPECT_LT(at(Joint::LeftAnkle).z(), 0.2);
  EXPECT_GT(at(Joint::Head).z(), at(Joint::Neck).z());
  // Heading: the arms span perpendicular to the first frame's facing, i.e. parallel to
  // the first frame's hip line (projected on the floor).
  const FrameTruth m = scene.truth(45);
  Eigen::Vector3d hips = m.joints[int(Joint::LeftHip)] - m.joints[int(Joint::RightHip)];
  hips.z() = 0;
  Eigen::Vector3d arms = across;
  arms.z() = 0;
  EXPECT_GT(hips.normalized().dot(arms.normalized()), 0.99);
  // Same root position over the floor at the start of the blend as in the motion.
  EXPECT_LT(
      (t.joints[int(Joint::Pelvis)].head<2>() - m.joints[int(Joint::Pelvis)].head<2>()).norm(),
      1e-9);
  // The motion frames are the BVH's own, placed in the world.
  const std::vector<Eigen::Vector3d> bvh_frame0 = forwardKinematics(bvh, framePose(bvh, 0));
  const Eigen::Vector3d offset = m.bvh_joints[0] - bvhToWorld() * bvh_frame0[0];
  for (std::size_t i = 0; i < bvh_frame0.size(); ++i)
    EXPECT_LT((m.bvh_joints[i] - (bvhToWorld() * bvh_frame0[i] + offset)).norm(), 1e-9);
  EXPECT_NEAR(offset.z(), 0, 1e-12);  // only shifted over the floor
  // The blend moves continuously: no jump larger than 10 cm between frames.
  for (int f = 29; f < 46; ++f)
    for (int j = 0; j < kJointCount; ++j)
      EXPECT_LT((scene.truth(f + 1).joints[j] - scene.truth(f).joints[j]).norm(), 0.10)
          << f << " " << kJointNames[j];
}

// Distance from a point to the surface of a primitive, negative inside.
double signedDistance(const BodyPrimitive& p, const Eigen::Vector3d& x) {
  if (p.shape == BodyPrimitive::Shape::Capsule) {
    const Eigen::Vector3d ab = p.b - p.a;
    const double s = std::clamp((x - p.a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
    return (x - (p.a + s * ab)).norm() - p.radius;
  }
  const Eigen::Vector3d local = p.axes.transpose() * (x - p.centre);
  return local.cwiseQuotient(p.semi_axes).norm() - 1;  // < 0 inside
}

TEST(Synth, EveryTruthJointLiesInsideTheRenderedBody) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh& bvh = cmuMotion();
  const SyntheticScene scene(bvh, recogniseJointRoles(bvh), makeBenchRig(4), quickOptions());
  for (int f = 0; f < scene.frameCount(); f += 7) {
    const FrameTruth t = scene.truth(f);
    const std::vector<BodyPrimitive> body = scene.body(f);
    for (int j = 0; j < kJointCount; ++j) {
      double inside = 1e9;
      for (const BodyPrimitive& p : body) inside = std::min(inside, signedDistance(p, t.joints[j]));
      EXPECT_LT(inside, 0) << "frame " << f << " " << kJointNames[j];
    }
  }
}

TEST(Synth, RendersThePersonInEveryCameraWithNoiseShadowAndCamouflage) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Bvh& bvh = cmuMotion();
  SynthOptions o = quickOptions();
  o.background_colour = cv::Scalar(90, 140, 200);
  const Rig rig = makeBenchRig(4);
  const SyntheticScene plain(bvh, recogniseJointRoles(bvh), rig, o);
  std::vector<cv::Mat> images, masks;
  plain.render(50, images, &masks);
  ASSERT_EQ(images.size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(images[c].size(), cv::Size(640, 480));
    const int person = cv::countNonZero(masks[c]);
    EXPECT_GT(person, 4000) << c;  // ~1.5 m tall at ~3.8 m: thousands of pixels
    EXPECT_LT(person, 40000) << c;
    // Background pixels keep the exact colour without noise or shadows.
    cv::Mat diff;
    cv::absdiff(images[c], cv::Scalar(90, 140, 200), diff);
    cv::Mat bg_mask = masks[c] == 0;
    EXPECT_EQ(cv::norm(diff, cv::NORM_INF, bg_mask), 0) << c;
  }

  // Shadows: floor pixels darker by the shadow factor in every channel (same hue).
  o.render.shadows = true;
  const SyntheticScene shadowed(bvh, recogniseJointRoles(bvh), rig, o);
  std::vector<cv::Mat> shadow_images, shadow_masks;
  shadowed.render(50, shadow_images, &shadow_masks);
  int shadow_pixels = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      if (shadow_masks[0].at<uchar>(v, u)) continue;
      const cv::Vec3b p = shadow_images[0].at<cv::Vec3b>(v, u);
      if (p == cv::Vec3b(90, 140, 200)) continue;
      ++shadow_pixels;
      EXPECT_EQ(p, cv::Vec3b(54, 84, 120)) << u << "," << v;
      if (p != cv::Vec3b(54, 84, 120)) return;
    }
  EXPECT_GT(shadow_pixels, 500);

  // Noise: same seed, same images; another seed, other images; sigma as asked.
  o.render.shadows = false;
  o.render.noise_sigma = 4;
  const SyntheticScene noisy(bvh, recogniseJointRoles(bvh), rig, o);
  std::vector<cv::Mat> a, b;
  noisy.render(50, a);
  noisy.render(50, b);
  EXPECT_EQ(cv::norm(a[2], b[2], cv::NORM_INF), 0);
  cv::Mat delta;
  images[2].convertTo(delta, CV_32FC3);
  cv::Mat noisy_f;
  a[2].convertTo(noisy_f, CV_32FC3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noisy_f - delta, mean, stddev, masks[2] == 0);
  EXPECT_NEAR(stddev[0], 4, 0.2);
  EXPECT_NEAR(mean[1], 0, 0.1);
  o.render.seed = 2;
  const SyntheticScene reseeded(bvh, recogniseJointRoles(bvh), rig, o);
  reseeded.render(50, b);
  EXPECT_GT(cv::norm(a[2], b[2], cv::NORM_L1), 1e5);
  // The empty scene has independent noise: not the same as a rendered frame's background.
  noisy.renderEmptyScene(0, b);
  EXPECT_GT(cv::norm(a[2], b[2], cv::NORM_L1, masks[2] == 0), 1e5);

  // Camouflage: the torso takes the background's colour plus 8 grey levels.
  o.render.noise_sigma = 0;
  o.render.camouflaged_part = BodyPart::Torso;
  const SyntheticScene camouflaged(bvh, recogniseJointRoles(bvh), rig, o);
  std::vector<cv::Mat> c_images, c_masks;
  camouflaged.render(50, c_images, &c_masks);
  cv::Mat close;
  cv::inRange(c_images[0], cv::Scalar(98, 148, 208), cv::Scalar(98, 148, 208), close);
  EXPECT_GT(cv::countNonZero(close & c_masks[0]), 1000);
  EXPECT_EQ(cv::countNonZero(close & (c_masks[0] == 0)), 0);
}

TEST(Synth, CommandWritesADatasetThatLoadDatasetReads) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir() / "set";
  std::string out;
  const std::string motion = (test::dataRoot() / "mocap" / "cmu_131_02.bvh").string();
  const int rc = test::runCli("synth --motion " + motion +
                                  " --bvh-scale 0.05644 --cameras 3 --frames 100:116 --fps 30"
                                  " --hold 0.1 --blend 0.1 --empty-frames 2 --noise 2 --shadows"
                                  " --quiet --out " +
                                  dir.string(),
                              &out);
  ASSERT_EQ(rc, 0) << out;
  const Dataset d = loadDataset(dir / "manifest.json");
  ASSERT_EQ(d.cameras.size(), 3u);
  ASSERT_TRUE(d.volume_min && d.volume_max);
  EXPECT_EQ(*d.volume_min, Eigen::Vector3d(-1, -1, 0));
  EXPECT_EQ(*d.volume_max, Eigen::Vector3d(1, 1, 2));
  ASSERT_TRUE(d.truth);
  const JointTrack truth = readJointFile(*d.truth);
  // 3 hold + 3 blend + 16 mocap frames at 120 Hz -> 4 frames at 30 fps.
  EXPECT_EQ(truth.frames.size(), 10u);
  EXPECT_EQ(truth.extra_joint_names.size(), 38u);  // 31 joints + 7 End Sites
  const JointTrack csv = readJointFile(dir / "truth" / "joints.csv");
  ASSERT_EQ(csv.frames.size(), truth.frames.size());
  EXPECT_LT((*csv.frames[7].joints[0] - *truth.frames[7].joints[0]).norm(), 1e-6);
  for (std::size_t c = 0; c < d.cameras.size(); ++c) {
    auto video = FrameSource::open(d.cameras[c].video.string());
    auto background = FrameSource::open(d.cameras[c].background.string());
    EXPECT_EQ(video->count(), 10);
    EXPECT_EQ(background->count(), 2);
    EXPECT_EQ(video->size(), cv::Size(d.rig.cameras[c].width, d.rig.cameras[c].height));
    cv::Mat frame;
    ASSERT_TRUE(video->read(9, frame));
    EXPECT_EQ(frame.size(), cv::Size(640, 480));
  }
  // A bad option is an error, not a crash.
  EXPECT_EQ(
      test::runCli("synth --motion " + motion + " --frames 50:10 --out " + dir.string(), &out), 1);
  EXPECT_NE(out.find("error:"), std::string::npos) << out;
  // CMU units read as metres (the scale given wrong; without it the units are guessed).
  EXPECT_EQ(test::runCli("synth --motion " + motion + " --bvh-scale 1 --out " + dir.string(), &out),
            1);
  EXPECT_NE(out.find("--bvh-scale"), std::string::npos) << out;
}

}  // namespace
}  // namespace hulltrack

namespace hulltrack {
namespace {

// utrecht4: real empty-scene video behind the person, a Z-down world in millimetres with
// strong barrel distortion.
TEST(Synth, RendersOverRealBackgroundsInAZDownRig) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto utrecht = test::dataRoot() / "utrecht4";
  const auto dir = test::tempDir();
  {
    nlohmann::json m;
    m["hulltrack_dataset"] = 1;
    for (int c = 1; c <= 4; ++c) {
      const auto cam = utrecht / ("cam" + std::to_string(c));
      m["cameras"].push_back(
          {{"name", "cam" + std::to_string(c)},
           {"video", (cam / "video.avi").string()},
           {"background", (cam / "background.avi").string()},
           {"calibration", {{"utrecht_config", (cam / "config.xml").string()}}}});
    }
    std::ofstream(dir / "utrecht.json") << m.dump();
  }
  const Rig rig = loadDataset(dir / "utrecht.json").rig;
  EXPECT_EQ(rigUp(rig), Eigen::Vector3d(0, 0, -1));
  const SynthOptions o = overUtrechtRoom(rig);
  const Bvh& bvh = cmuMotion();
  const SyntheticScene scene(bvh, recogniseJointRoles(bvh), rig, o);
  const FrameTruth t = scene.truth(50);
  // Standing on the floor z = 0 with the head towards -z.
  EXPECT_LT(t.joints[int(Joint::Head)].z(), -1.2);
  EXPECT_GT(t.joints[int(Joint::LeftAnkle)].z(), -0.2);
  std::vector<cv::Mat> images, masks, empty;
  scene.render(50, images, &masks);
  scene.renderEmptyScene(0, empty);
  auto background = FrameSource::open((utrecht / "cam1" / "background.avi").string());
  cv::Mat first;
  ASSERT_TRUE(background->read(0, first));
  EXPECT_EQ(cv::norm(empty[0], first, cv::NORM_INF), 0);  // no noise asked: the real frame
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(images[c].size(), cv::Size(644, 486));
    EXPECT_GT(cv::countNonZero(masks[c]), 2000) << rig.cameras[c].name;
    // Every truth joint is in view and on the rendered person (within 3 px).
    cv::Mat near_person;
    cv::dilate(masks[c], near_person, cv::Mat(), cv::Point(-1, -1), 3);
    for (int j = 0; j < kJointCount; ++j) {
      const auto px = rig.cameras[c].project(t.joints[j]);
      ASSERT_TRUE(px && rig.cameras[c].inImage(*px)) << rig.cameras[c].name << kJointNames[j];
      EXPECT_GT(near_person.at<uchar>(cvRound(px->y()), cvRound(px->x())), 0)
          << rig.cameras[c].name << " " << kJointNames[j];
    }
    // Off the person the image is a real background frame, untouched.
    cv::Mat diff;
    cv::absdiff(images[c], empty[c], diff);
    EXPECT_GT(cv::norm(diff, cv::NORM_L1, masks[c] == 0), 0);  // plates != empty-scene frames
  }
}

// Real footage of another camera behind the bench rig: utrecht4's 644x486 frames are
// centre-cropped to 640x480 (their own noise and lighting kept); smaller frames are refused.
TEST(Synth, LargerRealBackgroundsAreCentreCroppedSmallerRefused) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Rig rig = makeBenchRig(4);
  const SynthOptions o = overUtrechtRoom(rig);
  const Bvh& bvh = cmuMotion();
  const SyntheticScene scene(bvh, recogniseJointRoles(bvh), rig, o);
  std::vector<cv::Mat> empty;
  scene.renderEmptyScene(1, empty);
  for (std::size_t c = 0; c < rig.size(); ++c) {
    auto background = FrameSource::open(o.background_paths[c]);
    cv::Mat frame;
    ASSERT_TRUE(background->read(1, frame));
    ASSERT_EQ(empty[c].size(), cv::Size(640, 480));
    EXPECT_EQ(cv::norm(empty[c], frame(cv::Rect(2, 3, 640, 480)), cv::NORM_INF), 0) << c;
  }
  Rig big = rig;
  for (Camera& cam : big.cameras) {
    cam.width = 800;
    cam.height = 600;
  }
  try {
    const SyntheticScene refused(bvh, recogniseJointRoles(bvh), big, o);
    FAIL() << "a 644x486 background behind an 800x600 camera was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("smaller than camera 'cam1' (800x600)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hulltrack
