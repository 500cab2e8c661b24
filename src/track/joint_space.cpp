#include "track/joint_space.hpp"

namespace hulltrack::detail {

void localJacobian(const BodyData& data, int segment, const SegmentJacobian& world,
                   SegmentJacobian& local) {
  local.topRows<3>() = data.rotation[segment].transpose() * world.topRows<3>();
  local.bottomRows<3>() = data.rotation[segment].transpose() * world.bottomRows<3>();
}

int chainDofs(const BodyModel& model, int segment, int* dofs) {
  int n = 0;
  for (int a = segment; a >= 0; a = model.segment(a).parent)
    for (int c = 0; c < model.segment(a).dofCount; ++c) dofs[n++] = model.segment(a).dofOffset + c;
  return n;
}

Eigen::Matrix<double, 6, 6> unitSpatialInertia(const Eigen::Vector3d& c,
                                               const Eigen::Vector3d& unit_inertia) {
  Eigen::Matrix<double, 6, 6> m;
  const Eigen::Matrix3d cx =
      (Eigen::Matrix3d() << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0).finished();
  m.topLeftCorner<3, 3>().setIdentity();
  m.topRightCorner<3, 3>() = -cx;
  m.bottomLeftCorner<3, 3>() = cx;
  m.bottomRightCorner<3, 3>() = Eigen::Matrix3d(unit_inertia.asDiagonal()) - cx * cx;
  return m;
}

void addQuadratic(const int* dofs, int n, const SegmentJacobian& local,
                  const Eigen::Matrix<double, 6, 6>& m, PoseMatrix& out) {
  Eigen::Matrix<double, 6, kPoseDof> chosen;  // columns 0..n-1: local's at dofs
  for (int i = 0; i < n; ++i) chosen.col(i) = local.col(dofs[i]);
  Eigen::Matrix<double, kPoseDof, 6> left;  // rows 0..n-1: local^T m
  for (int i = 0; i < n; ++i) left.row(i) = chosen.col(i).transpose() * m;
  // Only the first n rows of `left` hold a DOF: the columns are summed over those alone
  // (each entry in the same order as over all 26, so the same to the bit).
  Eigen::Matrix<double, kPoseDof, 1> column;
  for (int j = 0; j < n; ++j) {
    column.head(n) = left.col(0).head(n) * chosen(0, j);
    for (int k = 1; k < 6; ++k) column.head(n) += left.col(k).head(n) * chosen(k, j);
    for (int i = 0; i < n; ++i) out(dofs[i], dofs[j]) += column(i);
  }
}

double holdHidden(const BodyModel& model, int s, const SegmentJacobian& local,
                  const Eigen::Matrix<double, 6, 6>& stiffness, const PoseTangent& to_hold,
                  PoseMatrix& matrix, PoseTangent& force) {
  const SegmentDescription& d = model.segment(s);
  int dofs[4], n = 0;
  for (int c = 0; c < d.dofCount; ++c) dofs[n++] = d.dofOffset + c;
  if (d.joint == JointType::Hinge && model.segment(d.parent).joint == JointType::Ball)
    dofs[n++] = model.segment(d.parent).dofOffset + 2;
  Eigen::Matrix<double, 6, 4> j = Eigen::Matrix<double, 6, 4>::Zero();
  Eigen::Vector4d offset = Eigen::Vector4d::Zero();
  for (int c = 0; c < n; ++c) {
    j.col(c) = local.col(dofs[c]);
    offset(c) = to_hold(dofs[c]);
  }
  const Eigen::Matrix4d p = j.transpose() * stiffness * j;
  const Eigen::Vector4d pull = p * offset;
  for (int a = 0; a < n; ++a) {
    force(dofs[a]) += pull(a);
    for (int b = 0; b < n; ++b) matrix(dofs[a], dofs[b]) += p(a, b);
  }
  return 0.5 * offset.dot(pull);
}

}  // namespace hulltrack::detail
