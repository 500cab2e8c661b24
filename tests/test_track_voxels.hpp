#pragma once
// Voxel sets sampled from the body model's own volume, degraded the way visual hulls
// are: some voxels missing, some spurious ones scattered around, a ghost blob.
#include <Eigen/Core>
#include <random>
#include <vector>

#include "hulltrack/body.hpp"

namespace hulltrack::test {

inline constexpr double kOneInch = 0.0254;

struct Degradation {
  double dropFraction = 0.05;  // voxels removed at random
  int spurious = 60;           // isolated voxels within 0.3 m of the body
  bool ghostBlob = true;       // a 4x4x4 blob 0.6 m in front of the body
};

inline std::vector<Eigen::Vector3f> sampledVoxels(const BodyModel& model, const Pose& pose,
                                                  std::mt19937& rng,
                                                  const Degradation& degradation = {}) {
  std::uniform_real_distribution<double> unit(0, 1);
  const Eigen::Vector3d offset(unit(rng) * kOneInch, unit(rng) * kOneInch, unit(rng) * kOneInch);
  std::vector<Eigen::Vector3f> all = voxelizeBody(model, pose, kOneInch, offset);
  std::vector<Eigen::Vector3f> out;
  out.reserve(all.size() + 200);
  Eigen::Vector3f lo = all[0], hi = all[0];
  for (const auto& v : all) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
    if (unit(rng) >= degradation.dropFraction) out.push_back(v);
  }
  auto onGrid = [&](Eigen::Vector3d p) {
    const Eigen::Vector3d cell = ((p - offset) / kOneInch).array().round();
    return Eigen::Vector3f((offset + kOneInch * cell).cast<float>());
  };
  for (int i = 0; i < degradation.spurious; ++i) {
    const Eigen::Vector3d p(lo.x() - 0.3 + unit(rng) * (hi.x() - lo.x() + 0.6),
                            lo.y() - 0.3 + unit(rng) * (hi.y() - lo.y() + 0.6),
                            lo.z() + unit(rng) * (hi.z() - lo.z()));
    out.push_back(onGrid(p));
  }
  if (degradation.ghostBlob) {
    const Eigen::Vector3d centre = 0.5 * (lo + hi).cast<double>() + Eigen::Vector3d(0.6, 0.2, 0);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
          out.push_back(onGrid(centre + kOneInch * Eigen::Vector3d(i, j, k)));
  }
  return out;
}

inline double meanJointError(const BodyModel& model, const Pose& a, const Pose& b) {
  BodyData da, db;
  forwardKinematics(model, a, da);
  forwardKinematics(model, b, db);
  double sum = 0;
  for (int j = 0; j < kJointCount; ++j) sum += (da.jointCentre[j] - db.jointCentre[j]).norm();
  return sum / kJointCount;
}

inline double jointError(const BodyModel& model, const Pose& a, const Pose& b, Joint joint) {
  BodyData da, db;
  forwardKinematics(model, a, da);
  forwardKinematics(model, b, db);
  return (da.jointCentre[int(joint)] - db.jointCentre[int(joint)]).norm();
}

// A walking-like pose at phase t (radians): legs and arms swing in opposition, the
// torso turns a little, elbows and knees bend.
inline Pose walkingPose(const BodyModel& model, double t) {
  Pose pose;
  const double pelvis_height = model.segment(Segment::RightShin).shape.radius +
                               model.segment(Segment::RightShin).length +
                               model.segment(Segment::RightThigh).length;
  pose.torsoPosition =
      Eigen::Vector3d(0.3 * t / (2 * M_PI), 0.05, pelvis_height - 0.03 - 0.01 * std::cos(2 * t));
  pose.torsoRotation = Eigen::AngleAxisd(0.4 + 0.08 * std::sin(t), Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY());
  const double swing = 0.45 * std::sin(t);
  auto ry = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
  };
  auto rx = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
  };
  pose.jointRotation[int(Segment::RightThigh)] = ry(-swing) * rx(-0.05);
  pose.jointRotation[int(Segment::LeftThigh)] = ry(swing) * rx(0.05);
  pose.hingeAngle[int(Segment::RightShin)] = 0.35 + 0.3 * std::sin(t + 1.2);
  pose.hingeAngle[int(Segment::LeftShin)] = 0.35 - 0.3 * std::sin(t + 1.2);
  pose.jointRotation[int(Segment::RightUpperArm)] = ry(0.8 * swing) * rx(-0.25);
  pose.jointRotation[int(Segment::LeftUpperArm)] = ry(-0.8 * swing) * rx(0.25);
  pose.hingeAngle[int(Segment::RightForearm)] = 0.6 + 0.2 * std::sin(t);
  pose.hingeAngle[int(Segment::LeftForearm)] = 0.6 - 0.2 * std::sin(t);
  pose.jointRotation[int(Segment::Head)] =
      ry(-0.1) * Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitZ()));
  return pose;
}

// Removes the voxels within `margin` of segment `segment`'s surface at `pose` (a limb
// the hull swallowed or a camera lost).
inline void eraseSegmentVoxels(const BodyModel& model, const Pose& pose, int segment, double margin,
                               std::vector<Eigen::Vector3f>& voxels) {
  BodyData data;
  forwardKinematics(model, pose, data);
  std::erase_if(voxels, [&](const Eigen::Vector3f& v) {
    const Eigen::Vector3d local =
        data.rotation[segment].transpose() * (v.cast<double>() - data.origin[segment]);
    return signedDistance(model.segment(segment).shape, local) < margin;
  });
}

}  // namespace hulltrack::test
