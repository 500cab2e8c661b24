// Exports of a tracked result: the BVH skeleton of the model's segments and the model
// drawn over a silhouette.
#include <fmt/core.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"

namespace hulltrack {
namespace {

constexpr double kDegreesPerRadian = 180.0 / M_PI;

// One BVH joint of the export: the model segment whose rotation it carries (-1 for the
// fixed joints that only mark a joint centre: wrists, ankles, the head's centre).
struct ExportJoint {
  std::string name;
  int parent;              // export joint index
  int segment;             // model segment, or -1
  Eigen::Vector3d offset;  // in the parent segment's frame (hulltrack axes), metres
  bool end_site = false;
};

std::vector<ExportJoint> exportSkeleton(const BodyModel& model) {
  std::vector<ExportJoint> joints;
  auto add = [&](std::string name, int parent, int segment, const Eigen::Vector3d& offset,
                 bool end = false) {
    joints.push_back({std::move(name), parent, segment, offset, end});
    return int(joints.size()) - 1;
  };
  auto placement = [&](Segment s) { return model.segment(s).placement; };
  auto distal = [&](Segment s) { return Eigen::Vector3d(0, 0, -model.segment(s).length); };
  const int hips = add("Hips", -1, int(Segment::Torso), Eigen::Vector3d::Zero());
  // A limb: its root joint on the hips or the spine, the middle joint, the end joint at the lower
  // segment's far end and a stub past it (the model has no feet or hands: the stub gives
  // the last joint a bone to show).
  auto addLimb = [&](int on, Segment upper, Segment lower, const std::string& root,
                     const std::string& middle, const std::string& end,
                     const Eigen::Vector3d& stub) {
    const int r = add(root, on, int(upper), placement(upper));
    const int m = add(middle, r, int(lower), placement(lower));
    const int e = add(end, m, -1, distal(lower));
    add(end + "_End", e, -1, stub, true);
  };
  // Legs, then the spine (the chest) with neck, head and arms: the order of the BVH's
  // joints and channels.
  const Eigen::Vector3d foot(0.10, 0, 0), hand(0, 0, -0.08);
  addLimb(hips, Segment::LeftThigh, Segment::LeftShin, "LeftHip", "LeftKnee", "LeftAnkle", foot);
  addLimb(hips, Segment::RightThigh, Segment::RightShin, "RightHip", "RightKnee", "RightAnkle",
          foot);
  const int spine = add("Spine", hips, int(Segment::Chest), placement(Segment::Chest));
  const SegmentShape& head_shape = model.segment(Segment::Head).shape;
  const int neck = add("Neck", spine, int(Segment::Head), placement(Segment::Head));
  // recogniseJointRoles() puts the head's centre midway between "Head" and the end of its
  // chain: Head sits `reach` below the head shape's core centre and its end `reach` above.
  const Eigen::Vector3d reach(0, 0, std::max(0.03, head_shape.radius));
  const int head = add("Head", neck, -1, head_shape.coreCentre - reach);
  add("Head_End", head, -1, 2 * reach, true);
  addLimb(spine, Segment::LeftUpperArm, Segment::LeftForearm, "LeftShoulder", "LeftElbow",
          "LeftWrist", hand);
  addLimb(spine, Segment::RightUpperArm, Segment::RightForearm, "RightShoulder", "RightElbow",
          "RightWrist", hand);
  return joints;
}

// Angles (radians) of R = Rz(a) Rx(b) Ry(c), the channel order Zrotation Xrotation
// Yrotation; b in [-pi/2, pi/2].
Eigen::Vector3d zxyAngles(const Eigen::Matrix3d& r) {
  const double b = std::asin(std::clamp(r(2, 1), -1.0, 1.0));
  double a, c;
  if (std::abs(r(2, 1)) < 1 - 1e-12) {
    a = std::atan2(-r(0, 1), r(1, 1));
    c = std::atan2(-r(2, 0), r(2, 2));
  } else {  // gimbal lock: only a + c (or a - c) is defined; put it all in a
    a = std::atan2(r(1, 0), r(0, 0));
    c = 0;
  }
  return {a, b, c};
}

// The angle equal to `angle` modulo 360 degrees nearest to `previous`, so that curves do
// not jump by a full turn between frames.
double unwrapDegrees(double angle, double previous) {
  return angle + 360.0 * std::round((previous - angle) / 360.0);
}

}  // namespace

Bvh trackedMotionBvh(const BodyModel& model, const std::vector<Pose>& poses, double frame_time,
                     double units_per_metre) {
  if (!(units_per_metre > 0)) throw Error("BVH export: units per metre must be positive");
  if (!(frame_time > 0)) throw Error("BVH export: the frame time must be positive");
  const std::vector<ExportJoint> skeleton = exportSkeleton(model);
  // BVH axes are Y up: bvh = W^T world with W = bvhToWorld(). A segment's BVH frame is
  // its hulltrack frame seen in those axes, W^T R W, so that the rest pose (every channel
  // zero) is the model's neutral pose, standing, facing BVH +X.
  const Eigen::Matrix3d to_world = bvhToWorld();
  const Eigen::Matrix3d to_bvh = to_world.transpose();
  Bvh bvh;
  bvh.frame_time = frame_time;
  for (const ExportJoint& e : skeleton) {
    BvhJoint j;
    j.name = e.name;
    j.parent = e.parent;
    j.offset = units_per_metre * (to_bvh * e.offset);
    j.end_site = e.end_site;
    if (!e.end_site) {
      if (e.parent < 0)
        j.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
      j.channels.insert(j.channels.end(),
                        {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation});
      j.first_channel = bvh.channel_count;
      bvh.channel_count += int(j.channels.size());
    }
    bvh.joints.push_back(std::move(j));
  }
  bvh.motion = Eigen::MatrixXd::Zero(Eigen::Index(poses.size()), bvh.channel_count);
  BodyData data;
  for (std::size_t f = 0; f < poses.size(); ++f) {
    forwardKinematics(model, poses[f], data);
    for (std::size_t i = 0; i < skeleton.size(); ++i) {
      const ExportJoint& e = skeleton[i];
      const BvhJoint& j = bvh.joints[i];
      if (e.end_site || e.segment < 0) continue;  // fixed joints keep zero channels
      const Eigen::Matrix3d parent_rotation =
          e.parent < 0 ? Eigen::Matrix3d::Identity() : data.rotation[skeleton[e.parent].segment];
      const Eigen::Matrix3d local = parent_rotation.transpose() * data.rotation[e.segment];
      const Eigen::Vector3d angles = kDegreesPerRadian * zxyAngles(to_bvh * local * to_world);
      int column = j.first_channel;
      if (e.parent < 0) {
        const Eigen::Vector3d position = units_per_metre * (to_bvh * data.origin[0]);
        for (int k = 0; k < 3; ++k) bvh.motion(Eigen::Index(f), column++) = position[k];
      }
      for (int k = 0; k < 3; ++k, ++column) {
        double value = angles[k];
        if (f > 0) value = unwrapDegrees(value, bvh.motion(Eigen::Index(f) - 1, column));
        bvh.motion(Eigen::Index(f), column) = value;
      }
    }
  }
  return bvh;
}

Bvh resultBvh(const PipelineResult& result, double units_per_metre) {
  if (!result.acquired())
    throw Error("BVH export: " + result.acquisitionReport() + "; there is no motion to export");
  std::vector<Pose> poses;
  for (const PipelineFrame& f : result.frames)
    if (f.tracked) poses.push_back(f.pose);
  return trackedMotionBvh(*result.model, poses, 1.0 / result.fps, units_per_metre);
}

cv::Mat drawModelOverlay(const cv::Mat& mask, const Camera& camera, const BodyModel& model,
                         const Pose& pose) {
  cv::Mat grey;
  if (mask.empty()) {
    grey = cv::Mat(camera.height, camera.width, CV_8UC1, cv::Scalar(0));
  } else {
    // Silhouette in mid grey over black, so the coloured model stands out on both.
    grey = mask.clone();
    grey.setTo(110, mask != 0);
  }
  cv::Mat image;
  cv::cvtColor(grey, image, cv::COLOR_GRAY2BGR);
  BodyData data;
  forwardKinematics(model, pose, data);
  static const std::array<cv::Scalar, kSegmentCount> colours = {
      cv::Scalar(60, 200, 255),  cv::Scalar(90, 220, 255),  cv::Scalar(255, 255, 255),
      cv::Scalar(60, 60, 255),   cv::Scalar(120, 120, 255), cv::Scalar(255, 90, 60),
      cv::Scalar(255, 170, 120), cv::Scalar(60, 60, 255),   cv::Scalar(120, 120, 255),
      cv::Scalar(255, 90, 60),   cv::Scalar(255, 170, 120)};
  auto pixel = [&](const Eigen::Vector3d& world) -> std::optional<cv::Point> {
    const auto p = camera.project(world);
    if (!p || !p->allFinite() || p->cwiseAbs().maxCoeff() > 1e5) return std::nullopt;
    return cv::Point(int(std::lround(p->x())), int(std::lround(p->y())));
  };
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentShape& shape = model.segment(s).shape;
    // The swept sphere's outline: the core's axis drawn as a line as wide as the radius
    // looks from the camera (the core's x/y extent, the torso's width, is added to it).
    const Eigen::Vector3d half = shape.coreHalfExtent;
    const Eigen::Vector3d a = toWorld(data, s, shape.coreCentre - Eigen::Vector3d(0, 0, half.z()));
    const Eigen::Vector3d b = toWorld(data, s, shape.coreCentre + Eigen::Vector3d(0, 0, half.z()));
    const double depth = std::max(0.1, camera.toCamera(0.5 * (a + b)).z());
    const double radius = shape.radius + std::max(half.x(), half.y());
    const int width = std::max(1, int(std::lround(2 * radius * camera.fx / depth)));
    const auto pa = pixel(a), pb = pixel(b);
    if (!pa || !pb) continue;
    cv::Mat layer = image.clone();
    cv::line(layer, *pa, *pb, colours[s], width, cv::LINE_AA);
    cv::addWeighted(layer, 0.55, image, 0.45, 0, image);
    cv::line(image, *pa, *pb, colours[s], 1, cv::LINE_AA);
  }
  for (int j = 0; j < kJointCount; ++j)
    if (const auto p = pixel(data.jointCentre[j]))
      cv::circle(image, *p, 3, cv::Scalar(0, 255, 0), cv::FILLED, cv::LINE_AA);
  return image;
}

}  // namespace hulltrack
