#pragma once
// Exponential and logarithm maps between rotation vectors and unit quaternions, exact
// at every angle (series forms near zero, the shortest rotation near a half turn).
#include <Eigen/Geometry>
#include <cmath>

namespace hulltrack::detail {

inline Eigen::Quaterniond expMap(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-8) {
    // sin(a/2)/a = 1/2 - a^2/48 + ...; the first term is exact to 1e-17 here.
    return Eigen::Quaterniond(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * w.x(), s * w.y(), s * w.z());
}

// Rotation vector with angle in [0, pi].
inline Eigen::Vector3d logMap(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 1e-8) return 2.0 * v / q.w();
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  return v * (angle / sin_half);
}

}  // namespace hulltrack::detail
