#include "calib/internal.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace hulltrack::internal {

cv::Mat cameraMatrix(const Camera& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

cv::Mat distortion(const Camera& c) {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(i) = c.distortion[i];
  return d;
}

cv::Mat rodrigues(const Eigen::Matrix3d& R) {
  cv::Mat Rcv, rvec;
  cv::eigen2cv(R, Rcv);
  cv::Rodrigues(Rcv, rvec);
  return rvec;
}

Eigen::Matrix3d fromRodrigues(const cv::Mat& rvec) {
  cv::Mat Rcv;
  cv::Mat r;
  rvec.convertTo(r, CV_64F);
  cv::Rodrigues(r.reshape(1, 3), Rcv);
  Eigen::Matrix3d R;
  cv::cv2eigen(Rcv, R);
  return R;
}

Camera withPose(const Camera& intrinsics, const cv::Mat& rvec, const cv::Mat& tvec) {
  Camera c = intrinsics;
  c.R = fromRodrigues(rvec);
  cv::Mat t;
  tvec.convertTo(t, CV_64F);
  t = t.reshape(1, 3);
  c.t = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return c;
}

}  // namespace hulltrack::internal
