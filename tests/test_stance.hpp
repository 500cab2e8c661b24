#pragma once
// Initialisation stances as people stand them, rendered through the synthetic camera path:
// a BVH skeleton's T-pose (SyntheticScene's), scaled to a stature, turned to a heading,
// each arm raised by its own angle and the legs spread by another, dressed in the
// renderer's body surface, ray cast into every camera of a rig and carved on the CPU
// (carveHull, the sensor's twin) from the exact silhouettes. The truth is the skeleton's
// joint centres in the same pose.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <vector>

#include "hulltrack/bvh.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack::test {

struct Stance {
  double heading = 0;                // rad: the direction faced, from world +x towards +y
  double stature = 1.75;             // m, floor to the top of the head
  double rightArm = 0, leftArm = 0;  // rad above the horizontal
  double leg = 8 * M_PI / 180;       // rad, each leg from the vertical, outwards
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // pelvis, world xy (m)
};

struct StanceCapture {
  std::vector<Eigen::Vector3f> voxels;              // carved hull, world voxel centres
  std::array<Eigen::Vector3d, kJointCount> joints;  // truth, world
  Eigen::Vector3d facing = Eigen::Vector3d::UnitX();
};

// Renders stances of one skeleton on one rig at one voxel size. Not thread-safe.
class StanceRenderer {
 public:
  // `bvh_scale`: readBvh's, metres per file unit.
  StanceRenderer(const std::filesystem::path& bvh_path, const Rig& rig, double voxel_size,
                 double bvh_scale = 1)
      : bvh_(readBvh(bvh_path, bvh_scale)),
        roles_(recogniseJointRoles(bvh_)),
        rig_(rig),
        renderer_(rig, RenderOptions{}),
        lut_(rig, VoxelGrid::fromBox({-1.5, -1.5, 0}, {1.5, 1.5, 2.2}, voxel_size)) {
    bvh_.motion.conservativeResize(std::min<Eigen::Index>(bvh_.motion.rows(), 2), Eigen::NoChange);
    SynthOptions options;
    options.hold_seconds = 1.0 / 30;
    options.blend_seconds = 0;
    options.end_bvh_frame = int(bvh_.motion.rows());
    SyntheticScene scene(bvh_, roles_, rig_, options);
    tpose_ = scene.truth(0).bvh_joints;
    BodySurface surface(bvh_, roles_);
    unit_stature_ = top(surface.primitives(tpose_)) - bottom(surface.primitives(tpose_));
    for (std::size_t c = 0; c < rig.size(); ++c)
      backgrounds_.emplace_back(rig.cameras[c].height, rig.cameras[c].width, CV_8UC3,
                                cv::Scalar(128, 128, 128));
  }

  StanceCapture capture(const Stance& stance) {
    const double scale = stance.stature / unit_stature_;
    Bvh scaled = bvh_;
    for (BvhJoint& j : scaled.joints) j.offset *= scale;
    BodySurface surface(scaled, roles_);
    std::vector<Eigen::Vector3d> p = tpose_;
    for (Eigen::Vector3d& x : p) x *= scale;
    auto at = [&](Joint j) { return roles_.joints[int(j)][0]; };
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    // Turn to the heading about the pelvis.
    Eigen::Vector3d left = p[at(Joint::LeftHip)] - p[at(Joint::RightHip)];
    left.z() = 0;
    const Eigen::Vector3d facing = left.normalized().cross(up);
    const double turn = stance.heading - std::atan2(facing.y(), facing.x());
    rotateSubtree(p, -1, p[at(Joint::Pelvis)], Eigen::AngleAxisd(turn, up).toRotationMatrix());
    const Eigen::Vector3d lateral = Eigen::AngleAxisd(turn, up) * left.normalized();
    // Raise each arm (the synthetic T-pose holds them level) and spread each leg (it
    // splays them 8 degrees).
    for (int side = 0; side < 2; ++side) {
      const double out = side == 0 ? -1 : 1;  // 0 = right
      const Joint shoulder = side == 0 ? Joint::RightShoulder : Joint::LeftShoulder;
      const Joint hip = side == 0 ? Joint::RightHip : Joint::LeftHip;
      const double arm = side == 0 ? stance.rightArm : stance.leftArm;
      const Eigen::Vector3d outward = out * lateral;
      rotateSubtree(p, at(shoulder), p[at(shoulder)],
                    Eigen::AngleAxisd(arm, outward.cross(up).normalized()).toRotationMatrix());
      rotateSubtree(p, at(hip), p[at(hip)],
                    Eigen::AngleAxisd(stance.leg - 8 * M_PI / 180, outward.cross(up).normalized())
                        .toRotationMatrix());
    }
    // Stand on the floor with the pelvis over `position`.
    const double lift = -bottom(surface.primitives(p));
    const Eigen::Vector3d shift(stance.position.x() - p[at(Joint::Pelvis)].x(),
                                stance.position.y() - p[at(Joint::Pelvis)].y(), lift);
    for (Eigen::Vector3d& x : p) x += shift;
    StanceCapture out;
    out.joints = roles_.positions(p);
    out.facing = Eigen::Vector3d(std::cos(stance.heading), std::sin(stance.heading), 0);
    renderer_.render(surface.primitives(p), backgrounds_, 0, images_, &masks_);
    carveHull(lut_, masks_, hull_);
    out.voxels = hull_.positions;
    return out;
  }

  const Rig& rig() const { return rig_; }

 private:
  // Rotates joint `root` (-1: all) and its descendants about `centre`.
  void rotateSubtree(std::vector<Eigen::Vector3d>& p, int root, const Eigen::Vector3d& centre,
                     const Eigen::Matrix3d& r) const {
    for (int j = 0; j < int(p.size()); ++j) {
      int k = j;
      while (root >= 0 && k >= 0 && k != root) k = bvh_.joints[k].parent;
      if (root >= 0 && k != root) continue;
      p[j] = centre + r * (p[j] - centre);
    }
  }
  static double extent(const BodyPrimitive& b, double sign) {
    if (b.shape == BodyPrimitive::Shape::Capsule)
      return sign > 0 ? std::max(b.a.z(), b.b.z()) + b.radius
                      : std::min(b.a.z(), b.b.z()) - b.radius;
    const Eigen::Vector3d row = b.axes.row(2).transpose().cwiseProduct(b.semi_axes);
    return b.centre.z() + sign * row.norm();
  }
  static double top(const std::vector<BodyPrimitive>& body) {
    double z = -std::numeric_limits<double>::max();
    for (const auto& b : body) z = std::max(z, extent(b, 1));
    return z;
  }
  static double bottom(const std::vector<BodyPrimitive>& body) {
    double z = std::numeric_limits<double>::max();
    for (const auto& b : body) z = std::min(z, extent(b, -1));
    return z;
  }

  Bvh bvh_;
  JointRoles roles_;
  Rig rig_;
  BodyRenderer renderer_;
  VoxelLut lut_;
  std::vector<Eigen::Vector3d> tpose_;
  double unit_stature_ = 1;
  std::vector<cv::Mat> backgrounds_, images_, masks_;
  VoxelList hull_;
};

}  // namespace hulltrack::test
