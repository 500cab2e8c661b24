// Carves a ball out of the bench rig on the GPU through the installed public API only.
#include <hulltrack/hull.hpp>
#include <hulltrack/rig.hpp>
#include <hulltrack/sensor.hpp>
#include <cstdio>
#include <opencv2/imgproc.hpp>

int main() {
  const hulltrack::Rig rig = hulltrack::makeBenchRig(4);
  hulltrack::Sensor sensor(rig, hulltrack::VoxelGrid::benchVolume(hulltrack::kTwoInch), {},
                           hulltrack::GpuContext::create());
  std::vector<cv::Mat> empty, frames;
  for (const auto& cam : rig.cameras) {
    empty.emplace_back(cam.height, cam.width, CV_8UC3, cv::Scalar(90, 90, 90));
    cv::Mat f = empty.back().clone();
    const auto centre = cam.project(Eigen::Vector3d(0, 0, 1));
    cv::circle(f, cv::Point(int(centre->x()), int(centre->y())), 40, cv::Scalar(20, 200, 240), -1);
    frames.push_back(f);
  }
  for (std::size_t c = 0; c < rig.size(); ++c) sensor.learnBackground(c, {empty[c], empty[c]});
  const auto& result = sensor.process(frames);
  std::printf("%zu voxels on %s\n", result.voxels.size(), sensor.deviceName().c_str());
  return result.voxels.size() > 50 ? 0 : 1;
}
