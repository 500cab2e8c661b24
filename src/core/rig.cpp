#include "hulltrack/rig.hpp"

#include <fmt/core.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "core/file_error.hpp"
#include "core/file_storage.hpp"
#include "core/rig_writer.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

using detail::throwFileError;

cv::Mat readMatrix(const cv::FileNode& node, const std::filesystem::path& file,
                   const std::string& camera, const std::string& field) {
  if (node.empty() || node.isNone()) throwFileError(file, camera, field, "missing");
  detail::requirePlausibleMatrixSize(node, file, camera, field);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throwFileError(file, camera, field, std::string("not a matrix (") + e.what() + ")");
  }
  if (m.empty()) throwFileError(file, camera, field, "not a matrix");
  m.convertTo(m, CV_64F);
  for (int i = 0; i < m.rows; ++i)
    for (int j = 0; j < m.cols; ++j)
      if (!std::isfinite(m.at<double>(i, j)))
        throwFileError(file, camera, field, "has a non-finite entry");
  return m;
}

int readPositiveInt(const cv::FileNode& node, const std::filesystem::path& file,
                    const std::string& camera, const std::string& field) {
  if (node.empty() || !node.isInt())
    throwFileError(file, camera, field, "missing or not an integer");
  const int v = static_cast<int>(node);
  if (v <= 0) throwFileError(file, camera, field, "must be positive, got " + std::to_string(v));
  return v;
}

// Fills intrinsics/extrinsics of `cam` from the four OpenCV matrices; translation is
// multiplied by `to_metres`.
void fillCamera(Camera& cam, const cv::Mat& K, const cv::Mat& dist, const cv::Mat& rot,
                const cv::Mat& trans, double to_metres, const std::filesystem::path& file,
                const std::array<std::string, 4>& fields) {
  if (K.rows != 3 || K.cols != 3) throwFileError(file, cam.name, fields[0], "must be 3x3");
  cam.fx = K.at<double>(0, 0);
  cam.fy = K.at<double>(1, 1);
  cam.cx = K.at<double>(0, 2);
  cam.cy = K.at<double>(1, 2);
  if (dist.total() != 5 && dist.total() != 4)
    throwFileError(
        file, cam.name, fields[1],
        "must have 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " + std::to_string(dist.total()));
  cam.distortion = {};
  for (std::size_t i = 0; i < dist.total(); ++i) cam.distortion[i] = dist.at<double>(int(i));
  cv::Mat R = rot;
  if (rot.total() == 3) {
    cv::Rodrigues(rot.reshape(1, 3), R);
  } else if (rot.rows != 3 || rot.cols != 3) {
    throwFileError(file, cam.name, fields[2], "must be 3x3 or a 3x1 Rodrigues vector");
  }
  cv::cv2eigen(R, cam.R);
  if (trans.total() != 3) throwFileError(file, cam.name, fields[3], "must have 3 entries");
  cv::Mat t = trans.reshape(1, 3);
  cam.t = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)) * to_metres;
  try {
    cam.validate();
  } catch (const Error& e) {
    throwFileError(file, "", "", e.what());
  }
}

cv::FileStorage openForRead(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throwFileError(path, "", "", "file does not exist");
  detail::requireTextFile(path);
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::READ);
  } catch (const std::exception& e) {  // cv::Exception, or std::length_error for some keys
    throwFileError(path, "", "", std::string("does not parse as OpenCV FileStorage: ") + e.what());
  }
  if (!fs.isOpened()) throwFileError(path, "", "", "cannot be opened as OpenCV FileStorage");
  detail::requireMapDocuments(fs, path);
  return fs;
}

}  // namespace

std::size_t Rig::indexOf(const std::string& name) const {
  for (std::size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == name) return i;
  throw Error("rig has no camera named '" + name + "'");
}

void Rig::validate() const {
  if (cameras.empty()) throw Error("rig has no cameras");
  if (cameras.size() > kMaxCameras)
    throw Error("rig has " + std::to_string(cameras.size()) + " cameras; hulltrack takes up to " +
                std::to_string(kMaxCameras));
  std::set<std::string> names;
  for (const Camera& c : cameras) {
    c.validate();
    if (!names.insert(c.name).second) throw Error("rig has two cameras named '" + c.name + "'");
  }
}

Rig loadRig(const std::filesystem::path& path) {
  cv::FileStorage fs = openForRead(path);
  double to_metres = 1.0;
  const cv::FileNode units = fs["units"];
  if (!units.empty()) {
    const std::string u = units.isString() ? std::string(units) : "";
    if (u == "metres" || u == "meters" || u == "m") {
      to_metres = 1.0;
    } else if (u == "millimetres" || u == "millimeters" || u == "mm") {
      to_metres = 1e-3;
    } else {
      throwFileError(path, "", "units", "must be \"metres\" or \"millimetres\", got \"" + u + "\"");
    }
  }
  const cv::FileNode list = fs["cameras"];
  if (list.empty() || !list.isSeq())
    throwFileError(path, "", "cameras", "missing or not a sequence");
  Rig rig;
  int index = 0;
  for (const cv::FileNode& node : list) {
    Camera cam;
    // FileNode::operator[] throws cv::Exception on anything but a map.
    if (!node.isMap())
      throwFileError(path, fmt::format("#{}", index), "", "not a map of the camera's fields");
    const cv::FileNode name = node["name"];
    cam.name = name.isString() ? std::string(name) : fmt::format("#{}", index);
    if (!name.isString()) throwFileError(path, cam.name, "name", "missing or not a string");
    cam.width = readPositiveInt(node["image_width"], path, cam.name, "image_width");
    cam.height = readPositiveInt(node["image_height"], path, cam.name, "image_height");
    // Read in file order so that the first bad field is the one reported.
    const cv::Mat K = readMatrix(node["camera_matrix"], path, cam.name, "camera_matrix");
    const cv::Mat dist =
        readMatrix(node["distortion_coefficients"], path, cam.name, "distortion_coefficients");
    const cv::Mat rot = readMatrix(node["rotation"], path, cam.name, "rotation");
    const cv::Mat trans = readMatrix(node["translation"], path, cam.name, "translation");
    fillCamera(cam, K, dist, rot, trans, to_metres, path,
               {"camera_matrix", "distortion_coefficients", "rotation", "translation"});
    rig.cameras.push_back(std::move(cam));
    ++index;
  }
  try {
    rig.validate();
  } catch (const Error& e) {
    throwFileError(path, "", "", e.what());
  }
  return rig;
}

void detail::writeRigFile(const Rig& rig, const std::filesystem::path& path) {
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::WRITE);
  } catch (const cv::Exception& e) {
    throwFileError(path, "", "", std::string("cannot be written: ") + e.what());
  }
  if (!fs.isOpened()) throwFileError(path, "", "", "cannot be opened for writing");
  fs << "units"
     << "metres";
  fs << "cameras"
     << "[";
  for (const Camera& c : rig.cameras) {
    cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    cv::Mat dist(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) dist.at<double>(i) = c.distortion[i];
    cv::Mat R, t;
    cv::eigen2cv(c.R, R);
    cv::eigen2cv(c.t, t);
    fs << "{"
       << "name" << c.name << "image_width" << c.width << "image_height" << c.height
       << "camera_matrix" << K << "distortion_coefficients" << dist << "rotation" << R
       << "translation" << t << "}";
  }
  fs << "]";
}

void saveRig(const Rig& rig, const std::filesystem::path& path) {
  rig.validate();
  detail::writeRigFile(rig, path);
}

Camera loadUtrechtCamera(const std::filesystem::path& config_xml, const std::string& name,
                         int width, int height) {
  cv::FileStorage fs = openForRead(config_xml);
  Camera cam;
  cam.name = name;
  cam.width = width;
  cam.height = height;
  // The utrecht4 files give the translation in millimetres: converted to metres here.
  const cv::Mat K = readMatrix(fs["CameraMatrix"], config_xml, name, "CameraMatrix");
  const cv::Mat dist = readMatrix(fs["DistortionCoeffs"], config_xml, name, "DistortionCoeffs");
  const cv::Mat rot = readMatrix(fs["Rotation"], config_xml, name, "Rotation");
  const cv::Mat trans = readMatrix(fs["Translation"], config_xml, name, "Translation");
  fillCamera(cam, K, dist, rot, trans, 1e-3, config_xml,
             {"CameraMatrix", "DistortionCoeffs", "Rotation", "Translation"});
  return cam;
}

Rig makeBenchRig(int count) {
  if (count < 1) throw Error("a rig needs at least one camera, got " + std::to_string(count));
  Rig rig;
  const Eigen::Vector3d target(0, 0, 1.0);
  for (int i = 0; i < count; ++i) {
    // Cameras at 45 + k*360/N degrees so that the 4-camera rig looks along the diagonals.
    const double angle = (45.0 + 360.0 * i / count) * M_PI / 180.0;
    const Eigen::Vector3d centre(3.5 * std::cos(angle), 3.5 * std::sin(angle), 2.2);
    // Camera axes: z forward (to the target), x right, y down (OpenCV).
    const Eigen::Vector3d z = (target - centre).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Camera cam;
    cam.name = "cam" + std::to_string(i + 1);
    cam.width = 640;
    cam.height = 480;
    cam.fx = cam.fy = 520.0;
    cam.cx = 319.5;
    cam.cy = 239.5;
    cam.distortion = {-0.05, 0.01, 0.0, 0.0, 0.0};  // mild barrel distortion
    cam.R.row(0) = x.transpose();
    cam.R.row(1) = y.transpose();
    cam.R.row(2) = z.transpose();
    cam.t = -cam.R * centre;
    rig.cameras.push_back(cam);
  }
  return rig;
}

}  // namespace hulltrack
