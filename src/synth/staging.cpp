// Staging a motion in a rig: turning, scaling, the body's standing height, and the check
// that the staged body stays inside the capture volume and every camera's view.
#include <fmt/core.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "hulltrack/error.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {
namespace {

// How far (m) a body may cross a face of the volume and still count as touching it.
constexpr double kTouchTolerance = 1e-3;

// Consecutive frames where a problem shows, and the worst of it.
struct FrameRuns {
  std::vector<std::pair<int, int>> runs;  // [first, last], inclusive
  int count = 0;
  double worst = 0;  // metres outside the volume, or pixels outside the image
  int worst_frame = -1;
  std::string worst_what;

  void add(int frame, double amount, const std::string& what) {
    if (runs.empty() || runs.back().second != frame) {  // not this frame again
      if (!runs.empty() && runs.back().second == frame - 1) {
        runs.back().second = frame;
      } else {
        runs.push_back({frame, frame});
      }
      ++count;
    }
    if (amount > worst || worst_frame < 0) worst = amount, worst_frame = frame, worst_what = what;
  }
  std::string frames() const {
    std::string out;
    const std::size_t shown = std::min<std::size_t>(runs.size(), 4);
    for (std::size_t i = 0; i < shown; ++i) {
      if (i) out += ", ";
      out += runs[i].first == runs[i].second ? fmt::format("{}", runs[i].first)
                                             : fmt::format("{}-{}", runs[i].first, runs[i].second);
    }
    if (runs.size() > shown) out += ", ...";
    return out;
  }
};

std::string partName(BodyPart part) {
  std::string name(kBodyPartNames[static_cast<int>(part)]);
  for (char& c : name)
    if (c == '_') c = ' ';
  return name;
}

}  // namespace

void turnMotion(Bvh& bvh, double yaw) {
  if (bvh.joints.empty()) return;
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));
  BvhJoint& root = bvh.joints[0];
  root.offset = turn * root.offset;
  for (int f = 0; f < bvh.frameCount(); ++f) {
    BvhPose pose = framePose(bvh, f);
    pose.rotations[0] = turn * pose.rotations[0];
    pose.translations[0] = turn * pose.translations[0];
    const Eigen::VectorXd row = poseToChannels(bvh, pose);
    // Only the root's columns: the other joints keep their values exactly.
    const int n = int(root.channels.size());
    bvh.motion.row(f).segment(root.first_channel, n) = row.segment(root.first_channel, n);
  }
}

void scaleMotion(Bvh& bvh, double factor) {
  if (!(factor > 0) || !std::isfinite(factor))
    throw Error(fmt::format("scaleMotion: factor {} must be positive and finite", factor));
  for (BvhJoint& joint : bvh.joints) {
    joint.offset *= factor;
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const BvhChannel ch = joint.channels[c];
      if (ch == BvhChannel::Xposition || ch == BvhChannel::Yposition || ch == BvhChannel::Zposition)
        bvh.motion.col(joint.first_channel + int(c)) *= factor;
    }
  }
}

std::pair<double, double> primitiveExtent(const BodyPrimitive& p, const Eigen::Vector3d& axis) {
  if (p.shape == BodyPrimitive::Shape::Capsule) {
    const double a = p.a.dot(axis), b = p.b.dot(axis);
    return {std::min(a, b) - p.radius, std::max(a, b) + p.radius};
  }
  // Support of centre + axes * diag(semi) * unit sphere along `axis`.
  const double half = (p.semi_axes.asDiagonal() * (p.axes.transpose() * axis)).norm();
  const double c = p.centre.dot(axis);
  return {c - half, c + half};
}

void aimBone(const Bvh& bvh, BvhPose& pose, int joint, int child, const Eigen::Vector3d& target) {
  if (joint < 0 || child < 0 || joint == child) return;
  std::vector<Eigen::Quaterniond> global;
  const std::vector<Eigen::Vector3d> p = forwardKinematics(bvh, pose, &global);
  const Eigen::Vector3d d = p[child] - p[joint];
  if (d.norm() < 1e-9 || target.norm() < 1e-9) return;
  const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(d, target);
  const int parent = bvh.joints[joint].parent;
  const Eigen::Quaterniond parent_global =
      parent < 0 ? Eigen::Quaterniond::Identity() : global[parent];
  pose.rotations[joint] = (parent_global.inverse() * swing * global[joint]).normalized();
}

double bvhStature(const Bvh& bvh, const JointRoles& roles) {
  const BodySurface surface(bvh, roles);
  BvhPose pose = restPose(bvh);
  auto role = [&](Joint j) { return roles.joints[static_cast<int>(j)][0]; };
  for (const auto& [hip, knee, ankle] :
       {std::array{Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle},
        std::array{Joint::RightHip, Joint::RightKnee, Joint::RightAnkle}}) {
    aimBone(bvh, pose, role(hip), role(knee), -Eigen::Vector3d::UnitY());
    aimBone(bvh, pose, role(knee), role(ankle), -Eigen::Vector3d::UnitY());
  }
  const std::vector<BodyPrimitive> body = surface.primitives(forwardKinematics(bvh, pose));
  double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
  for (const BodyPrimitive& p : body) {
    const auto [lo, hi] = primitiveExtent(p, Eigen::Vector3d::UnitY());
    low = std::min(low, lo);
    high = std::max(high, hi);
  }
  return high - low;
}

std::vector<std::string> stagingWarnings(const SyntheticScene& scene,
                                         const Eigen::Vector3d& volume_min,
                                         const Eigen::Vector3d& volume_max) {
  const Rig& rig = scene.rig();
  FrameRuns volume;
  std::vector<FrameRuns> views(rig.size());
  for (int f = 0; f < scene.frameCount(); ++f) {
    const std::vector<BodyPrimitive> body = scene.body(f);
    for (const BodyPrimitive& p : body) {
      double outside = 0;
      for (int axis = 0; axis < 3; ++axis) {
        const auto [lo, hi] = primitiveExtent(p, Eigen::Vector3d::Unit(axis));
        outside = std::max({outside, volume_min[axis] - lo, hi - volume_max[axis]});
      }
      // A body touching a face (a foot on the floor) is inside, whatever the rounding.
      if (outside > kTouchTolerance) volume.add(f, outside, partName(p.part));
    }
    // A primitive's outline in a camera, approximately: its extreme points along the
    // camera's image axes (exact for a sphere seen head on, close for the rest).
    for (std::size_t c = 0; c < rig.size(); ++c) {
      const Camera& cam = rig.cameras[c];
      for (const BodyPrimitive& p : body) {
        std::vector<Eigen::Vector3d> points;
        for (int axis = 0; axis < 2; ++axis) {
          const Eigen::Vector3d dir = cam.R.row(axis).transpose();
          if (p.shape == BodyPrimitive::Shape::Capsule) {
            for (const Eigen::Vector3d& end : {p.a, p.b})
              for (double sign : {-1.0, 1.0}) points.push_back(end + sign * p.radius * dir);
          } else {
            const double half = (p.semi_axes.asDiagonal() * (p.axes.transpose() * dir)).norm();
            for (double sign : {-1.0, 1.0}) points.push_back(p.centre + sign * half * dir);
          }
        }
        double worst = 0;
        bool out = false;
        for (const Eigen::Vector3d& x : points) {
          const std::optional<Eigen::Vector2d> px = cam.project(x);
          if (!px) {
            out = true;
            worst = std::max(worst, 1e6);
            continue;
          }
          const double du = std::max(-0.5 - px->x(), px->x() - (cam.width - 0.5));
          const double dv = std::max(-0.5 - px->y(), px->y() - (cam.height - 0.5));
          if (du > 0 || dv > 0) {
            out = true;
            worst = std::max({worst, du, dv});
          }
        }
        if (out) views[c].add(f, worst, partName(p.part));
      }
    }
  }
  std::vector<std::string> warnings;
  const int n = scene.frameCount();
  if (volume.count > 0)
    warnings.push_back(fmt::format(
        "the body leaves the capture volume [{:g},{:g}]x[{:g},{:g}]x[{:g},{:g}] m in {} of {} "
        "frames ({}), up to {:.2f} m (the {}, frame {})",
        volume_min.x(), volume_max.x(), volume_min.y(), volume_max.y(), volume_min.z(),
        volume_max.z(), volume.count, n, volume.frames(), volume.worst, volume.worst_what,
        volume.worst_frame));
  for (std::size_t c = 0; c < rig.size(); ++c) {
    const FrameRuns& v = views[c];
    if (v.count == 0) continue;
    warnings.push_back(fmt::format(
        "the body leaves camera {}'s view in {} of {} frames ({}), {} (the {}, frame {})",
        rig.cameras[c].name, v.count, n, v.frames(),
        v.worst >= 1e6 ? std::string("behind the camera")
                       : fmt::format("up to {:.0f} px outside", v.worst),
        v.worst_what, v.worst_frame));
  }
  return warnings;
}

}  // namespace hulltrack
