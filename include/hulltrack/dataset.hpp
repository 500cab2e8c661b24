#pragma once
// A dataset: N calibrated cameras, each with its video (or image sequence) and its
// empty-scene footage, the capture volume, and optionally the ground truth.
//
// Manifest (JSON, documented in README "Dataset manifest"); paths are relative to the
// manifest's directory:
//   {
//     "hulltrack_dataset": 1,
//     "rig": "rig.yml",                      // rig file; cameras matched by name
//     "fps": 30,                              // optional, frames per second of the videos
//     "volume": {"min": [-1,-1,0], "max": [1,1,2]},   // optional, world metres
//     "cameras": [
//       {"name": "cam1", "video": "cam1/%06d.png", "background": "cam1/background"},
//       // instead of "rig": per camera "calibration": {"utrecht_config": "cam1/config.xml"}
//       ...
//     ],
//     "truth": "truth/joints.json"            // optional, ground-truth joint centres
//   }
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hulltrack/rig.hpp"

namespace hulltrack {

struct DatasetCamera {
  std::string name;
  std::filesystem::path video;       // FrameSource path (video, image dir or pattern)
  std::filesystem::path background;  // FrameSource path of empty-scene frames
};

struct Dataset {
  std::filesystem::path manifest;  // the file this was loaded from
  Rig rig;                         // cameras in manifest order
  std::vector<DatasetCamera> cameras;
  double fps = 30.0;
  std::optional<Eigen::Vector3d> volume_min, volume_max;  // world metres
  std::optional<std::filesystem::path> truth;             // absolute path when given
};

// Loads a manifest, given as its path or as the dataset directory that holds it
// ("manifest.json"). Image sizes of a camera come from its rig entry; for utrecht
// calibration files (which lack them) they come from the first frame of the video.
// Errors name the manifest and the field.
Dataset loadDataset(const std::filesystem::path& manifest_or_directory);
// Writes `dataset` as a manifest at `manifest` with a rig file "rig.yml" beside it;
// paths are stored relative to the manifest's directory.
void saveDataset(const Dataset& dataset, const std::filesystem::path& manifest);

}  // namespace hulltrack
