#pragma once
// A sum of point pulls in the pose's tangent space, for Gauss-Newton: each pull of a model
// point along a unit direction n by a distance e, with stiffness w, adds w J^T n n^T J to the
// Hessian, w e J^T n to the gradient (J the point's Jacobian) and w e^2 / 2 to the energy. The hull
// containment is such a sum (the silhouette coverage pulls voxels, and adds to the segments' sums
// instead).
#include <Eigen/Core>

#include "hulltrack/body.hpp"

namespace hulltrack::detail {

struct PosePullTerm {
  Eigen::Matrix<double, kPoseDof, kPoseDof> hessian =
      Eigen::Matrix<double, kPoseDof, kPoseDof>::Zero();
  PoseTangent gradient = PoseTangent::Zero();
  double energy = 0;  // m^2, on the scale of a voxel spring's d^2 / 2
  int pulls = 0;

  void clear() {
    hessian.setZero();
    gradient.setZero();
    energy = 0;
    pulls = 0;
  }
  // The point `point` of `segment` pulled `distance` along the unit `direction`.
  void add(const BodyModel& model, const BodyData& data, int segment, const Eigen::Vector3d& point,
           const Eigen::Vector3d& direction, double distance, double weight) {
    pointJacobian(model, data, segment, point, jacobian_);
    const Eigen::Matrix<double, 1, kPoseDof> jn = direction.transpose() * jacobian_;
    hessian.noalias() += weight * jn.transpose() * jn;
    gradient.noalias() += weight * distance * jn.transpose();
    energy += 0.5 * weight * distance * distance;
    ++pulls;
  }

 private:
  PointJacobian jacobian_;
};

}  // namespace hulltrack::detail
