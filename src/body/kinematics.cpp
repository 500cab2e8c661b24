// Forward kinematics, analytic Jacobians and the segment surface distance.
#include <cmath>

#include "hulltrack/body.hpp"

namespace hulltrack {

BodyData::BodyData() {
  rotation.fill(Eigen::Matrix3d::Identity());
  origin.fill(Eigen::Vector3d::Zero());
  jointCentre.fill(Eigen::Vector3d::Zero());
}

void forwardKinematics(const BodyModel& model, const Pose& pose, BodyData& data) {
  data.rotation[0] = pose.torsoRotation.normalized().toRotationMatrix();
  data.origin[0] = pose.torsoPosition;
  for (int i = 1; i < kSegmentCount; ++i) {
    const SegmentDescription& s = model.segment(i);
    const int p = s.parent;
    data.origin[i] = data.origin[p] + data.rotation[p] * s.placement;
    if (s.joint == JointType::Ball) {
      data.rotation[i] = data.rotation[p] * pose.jointRotation[i].normalized().toRotationMatrix();
    } else {
      data.rotation[i] =
          data.rotation[p] * Eigen::AngleAxisd(pose.hingeAngle[i], s.hingeAxis).toRotationMatrix();
    }
  }
  auto distal = [&](Segment seg) {
    const int i = int(seg);
    return toWorld(data, i, Eigen::Vector3d(0, 0, -model.segment(i).length));
  };
  auto& j = data.jointCentre;
  j[int(Joint::RightShoulder)] = data.origin[int(Segment::RightUpperArm)];
  j[int(Joint::LeftShoulder)] = data.origin[int(Segment::LeftUpperArm)];
  j[int(Joint::RightElbow)] = data.origin[int(Segment::RightForearm)];
  j[int(Joint::LeftElbow)] = data.origin[int(Segment::LeftForearm)];
  j[int(Joint::RightWrist)] = distal(Segment::RightForearm);
  j[int(Joint::LeftWrist)] = distal(Segment::LeftForearm);
  j[int(Joint::RightHip)] = data.origin[int(Segment::RightThigh)];
  j[int(Joint::LeftHip)] = data.origin[int(Segment::LeftThigh)];
  j[int(Joint::RightKnee)] = data.origin[int(Segment::RightShin)];
  j[int(Joint::LeftKnee)] = data.origin[int(Segment::LeftShin)];
  j[int(Joint::RightAnkle)] = distal(Segment::RightShin);
  j[int(Joint::LeftAnkle)] = distal(Segment::LeftShin);
  j[int(Joint::Pelvis)] = data.origin[0];
  j[int(Joint::Neck)] = data.origin[int(Segment::Head)];
  j[int(Joint::Head)] =
      toWorld(data, int(Segment::Head), model.segment(Segment::Head).shape.coreCentre);
}

void segmentJacobian(const BodyModel& model, const BodyData& data, int segment,
                     SegmentJacobian& jacobian) {
  jacobian.setZero();
  const Eigen::Vector3d& o = data.origin[segment];
  for (int a = segment; a >= 0; a = model.segment(a).parent) {
    const SegmentDescription& s = model.segment(a);
    const Eigen::Vector3d lever = o - data.origin[a];
    if (s.joint == JointType::Free) {
      // p' = p + v and R' = exp(w) R: the origin moves by v + w x (o - p).
      jacobian.block<3, 3>(0, 0).setIdentity();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k);
        jacobian.block<3, 1>(0, 3 + k) = axis.cross(lever);
        jacobian.block<3, 1>(3, 3 + k) = axis;
      }
    } else if (s.joint == JointType::Ball) {
      // R' = R exp(w): a local increment w is the world rotation R_a w.
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d axis = data.rotation[a].col(k);
        jacobian.block<3, 1>(0, s.dofOffset + k) = axis.cross(lever);
        jacobian.block<3, 1>(3, s.dofOffset + k) = axis;
      }
    } else {
      const Eigen::Vector3d axis = data.rotation[a] * s.hingeAxis;
      jacobian.block<3, 1>(0, s.dofOffset) = axis.cross(lever);
      jacobian.block<3, 1>(3, s.dofOffset) = axis;
    }
  }
}

void pointJacobian(const BodyModel& model, const BodyData& data, int segment,
                   const Eigen::Vector3d& world_point, PointJacobian& jacobian) {
  SegmentJacobian twist;
  segmentJacobian(model, data, segment, twist);
  const Eigen::Vector3d r = world_point - data.origin[segment];
  for (int c = 0; c < kPoseDof; ++c) {
    const Eigen::Vector3d w = twist.block<3, 1>(3, c);
    jacobian.col(c) = twist.block<3, 1>(0, c) + w.cross(r);
  }
}

double signedDistance(const SegmentShape& shape, const Eigen::Vector3d& local,
                      Eigen::Vector3d* surface_point, Eigen::Vector3d* normal) {
  const Eigen::Vector3d q = local - shape.coreCentre;
  const Eigen::Vector3d core = q.cwiseMax(-shape.coreHalfExtent).cwiseMin(shape.coreHalfExtent);
  const Eigen::Vector3d offset = q - core;
  const double norm = offset.norm();
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  if (norm > 1e-12) n = offset / norm;
  if (normal) *normal = n;
  if (surface_point) *surface_point = shape.coreCentre + core + n * shape.radius;
  return norm - shape.radius;
}

}  // namespace hulltrack
