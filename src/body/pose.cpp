// The configuration manifold: integrate/difference by the exponential map, and the
// swing-twist joint limits.
#include <algorithm>
#include <cmath>

#include "body/rotation.hpp"
#include "hulltrack/body.hpp"

namespace hulltrack {

Pose::Pose() {
  jointRotation.fill(Eigen::Quaterniond::Identity());
  hingeAngle.fill(0.0);
}

Pose integrate(const BodyModel& model, const Pose& pose, const PoseTangent& dq) {
  Pose out = pose;
  out.torsoPosition += dq.segment<3>(0);
  out.torsoRotation = (detail::expMap(dq.segment<3>(3)) * pose.torsoRotation).normalized();
  for (int i = 1; i < kSegmentCount; ++i) {
    const SegmentDescription& s = model.segment(i);
    if (s.joint == JointType::Ball) {
      out.jointRotation[i] =
          (pose.jointRotation[i] * detail::expMap(dq.segment<3>(s.dofOffset))).normalized();
    } else if (s.joint == JointType::Hinge) {
      out.hingeAngle[i] = pose.hingeAngle[i] + dq[s.dofOffset];
    }
  }
  return out;
}

PoseTangent difference(const BodyModel& model, const Pose& from, const Pose& to) {
  PoseTangent dq = PoseTangent::Zero();
  dq.segment<3>(0) = to.torsoPosition - from.torsoPosition;
  dq.segment<3>(3) = detail::logMap(to.torsoRotation * from.torsoRotation.conjugate());
  for (int i = 1; i < kSegmentCount; ++i) {
    const SegmentDescription& s = model.segment(i);
    if (s.joint == JointType::Ball) {
      dq.segment<3>(s.dofOffset) =
          detail::logMap(from.jointRotation[i].conjugate() * to.jointRotation[i]);
    } else if (s.joint == JointType::Hinge) {
      dq[s.dofOffset] = to.hingeAngle[i] - from.hingeAngle[i];
    }
  }
  return dq;
}

Eigen::Vector3d swingTwist(const Eigen::Quaterniond& rotation) {
  const Eigen::Quaterniond q = rotation.normalized();
  // Twist about z is the projection of q onto (w, 0, 0, z); when both vanish the swing
  // is a half turn and any twist fits, so it is taken as zero.
  double twist = 0;
  if (std::hypot(q.w(), q.z()) > 1e-9) {
    twist = 2 * std::atan2(q.z(), q.w());
    if (twist > M_PI) twist -= 2 * M_PI;
    if (twist < -M_PI) twist += 2 * M_PI;
  }
  const Eigen::Quaterniond twist_q(Eigen::AngleAxisd(twist, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d swing = detail::logMap(q * twist_q.conjugate());
  return {swing.x(), swing.y(), twist};
}

Eigen::Quaterniond fromSwingTwist(const Eigen::Vector3d& st) {
  return detail::expMap(Eigen::Vector3d(st.x(), st.y(), 0)) *
         Eigen::Quaterniond(Eigen::AngleAxisd(st.z(), Eigen::Vector3d::UnitZ()));
}

namespace {

// The swing box is only unambiguous away from a half-turn swing, where a rotation
// vector and its antipode meet; such swings are left alone.
constexpr double kSwingClampLimit = M_PI - 0.3;

bool clampBall(const SegmentDescription& s, Eigen::Quaterniond* q) {
  Eigen::Vector3d st = swingTwist(*q);
  Eigen::Vector3d clamped = st;
  clamped.z() = std::clamp(st.z(), s.lower.z(), s.upper.z());
  if (std::hypot(st.x(), st.y()) < kSwingClampLimit) {
    clamped.x() = std::clamp(st.x(), s.lower.x(), s.upper.x());
    clamped.y() = std::clamp(st.y(), s.lower.y(), s.upper.y());
  }
  // Rounding in the swing-twist round trip leaves values a few ulp outside a limit;
  // moving them again would make clamping never settle.
  if ((clamped - st).cwiseAbs().maxCoeff() < 1e-12) return false;
  *q = fromSwingTwist(clamped);
  return true;
}

}  // namespace

bool clampToLimits(const BodyModel& model, Pose* pose) {
  bool changed = false;
  for (int i = 1; i < kSegmentCount; ++i) {
    const SegmentDescription& s = model.segment(i);
    if (s.joint == JointType::Ball) {
      changed |= clampBall(s, &pose->jointRotation[i]);
    } else if (s.joint == JointType::Hinge) {
      const double a = std::clamp(pose->hingeAngle[i], s.lower.x(), s.upper.x());
      changed |= a != pose->hingeAngle[i];
      pose->hingeAngle[i] = a;
    }
  }
  return changed;
}

bool withinLimits(const BodyModel& model, const Pose& pose, double tolerance) {
  for (int i = 1; i < kSegmentCount; ++i) {
    const SegmentDescription& s = model.segment(i);
    if (s.joint == JointType::Ball) {
      const Eigen::Vector3d st = swingTwist(pose.jointRotation[i]);
      if (st.z() < s.lower.z() - tolerance || st.z() > s.upper.z() + tolerance) return false;
      if (std::hypot(st.x(), st.y()) < kSwingClampLimit &&
          ((st.head<2>().array() < s.lower.head<2>().array() - tolerance).any() ||
           (st.head<2>().array() > s.upper.head<2>().array() + tolerance).any()))
        return false;
    } else if (s.joint == JointType::Hinge) {
      const double a = pose.hingeAngle[i];
      if (a < s.lower.x() - tolerance || a > s.upper.x() + tolerance) return false;
    }
  }
  return true;
}

}  // namespace hulltrack
