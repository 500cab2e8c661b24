#pragma once
// A rig: N named, calibrated cameras sharing one world frame (metres, Z up in the rigs
// hulltrack makes).
//
// Rig file (OpenCV FileStorage, .yml/.yaml/.xml/.json), documented in README "Rig file":
//   units: "metres" | "millimetres"   (translation units; converted to metres on load)
//   cameras: a sequence of maps with
//     name, image_width, image_height,
//     camera_matrix (3x3), distortion_coefficients (1x5 or 5x1: k1 k2 p1 p2 k3),
//     rotation (3x3 matrix, or 3x1 Rodrigues vector; world -> camera),
//     translation (3x1; world -> camera)
#include <filesystem>
#include <string>
#include <vector>

#include "hulltrack/camera.hpp"

namespace hulltrack {

struct Rig {
  // The most cameras a rig may have (each adds its images and a column of the voxel table).
  static constexpr std::size_t kMaxCameras = 64;
  std::vector<Camera> cameras;

  std::size_t size() const { return cameras.size(); }
  // Index of the camera with this name; throws hulltrack::Error when absent.
  std::size_t indexOf(const std::string& name) const;
  void validate() const;  // every camera valid, names unique, 1 to kMaxCameras cameras
};

// Loads a rig file (format above). Errors name the file, the camera and the field.
Rig loadRig(const std::filesystem::path& path);
// Writes a rig file; the format follows the extension (.yml/.yaml/.xml/.json).
void saveRig(const Rig& rig, const std::filesystem::path& path);

// Reads one camera from a per-camera OpenCV calibration file in the layout of the
// utrecht4 data set (CameraMatrix, DistortionCoeffs, Rotation as Rodrigues,
// Translation in millimetres). The image size is not in those files, so it is given.
Camera loadUtrechtCamera(const std::filesystem::path& config_xml, const std::string& name,
                         int width, int height);

// The standard bench rig of DESIGN.md: `count` cameras, 640x480, on a circle of
// radius 3.5 m around the origin at 2.2 m height, looking at (0,0,1), f = 520 px,
// mild radial distortion. count = 4 is "the" bench rig; other counts make rings.
Rig makeBenchRig(int count = 4);

}  // namespace hulltrack
