#pragma once
// Helpers shared by the calibration sources (src/calib); not part of the public API.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hulltrack/camera.hpp"

namespace hulltrack::internal {

// OpenCV's 3x3 camera matrix and 1x5 distortion row (k1 k2 p1 p2 k3) of a camera, CV_64F.
cv::Mat cameraMatrix(const Camera& camera);
cv::Mat distortion(const Camera& camera);
// Rodrigues vector of a rotation and back.
cv::Mat rodrigues(const Eigen::Matrix3d& R);
Eigen::Matrix3d fromRodrigues(const cv::Mat& rvec);
// `intrinsics` with the world -> camera pose of OpenCV's rvec/tvec (tvec in metres).
Camera withPose(const Camera& intrinsics, const cv::Mat& rvec, const cv::Mat& tvec);

}  // namespace hulltrack::internal
