#include "hulltrack/dataset_reader.hpp"

#include <algorithm>

#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

void checkSize(const cv::Mat& f, const Camera& cam, const std::string& what) {
  if (f.cols != cam.width || f.rows != cam.height)
    throw Error("camera '" + cam.name + "': " + what + " is " + std::to_string(f.cols) + "x" +
                std::to_string(f.rows) + " but its calibration says " + std::to_string(cam.width) +
                "x" + std::to_string(cam.height));
}

// The manifest's field of a camera's frame source, for errors: "MANIFEST: cameras[2].video: ".
std::string sourceField(const Dataset& d, std::size_t camera, const char* key) {
  return (d.manifest.empty() ? std::string() : d.manifest.string() + ": ") + "cameras[" +
         std::to_string(camera) + "]." + key + " (camera '" + d.cameras[camera].name + "'): ";
}

}  // namespace

DatasetReader::DatasetReader(const Dataset& dataset) : dataset_(dataset) {
  for (std::size_t c = 0; c < dataset.cameras.size(); ++c) {
    try {
      videos_.push_back(FrameSource::open(dataset.cameras[c].video));
    } catch (const Error& e) {
      throw Error(sourceField(dataset, c, "video") + e.what());
    }
    // Refused before any work when its frames are all of another size than its calibration
    // (the first frame says; a frame of another size later stops a run there).
    const cv::Size size = videos_.back()->size();
    const Camera& cam = dataset.rig.cameras[c];
    if (size.width > 0 && (size.width != cam.width || size.height != cam.height))
      throw Error(sourceField(dataset, c, "video") + dataset.cameras[c].video.string() +
                  ": its frames are " + std::to_string(size.width) + "x" +
                  std::to_string(size.height) + " but the calibration of camera '" + cam.name +
                  "' says " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  }
}

int DatasetReader::frameCount() const {
  int n = -1;
  for (const auto& v : videos_) {
    if (v->count() < 0) return -1;
    n = std::max(n, v->count());
  }
  return n;
}

bool DatasetReader::read(int index, std::vector<cv::Mat>& frames) {
  frames.resize(videos_.size());
  std::vector<std::string> missing;
  for (std::size_t c = 0; c < videos_.size(); ++c) {
    if (!videos_[c]->read(index, frames[c])) {
      missing.push_back(dataset_.cameras[c].name);
      continue;
    }
    checkSize(frames[c], dataset_.rig.cameras[c], "frame " + std::to_string(index));
  }
  if (missing.size() == videos_.size()) return false;
  if (!missing.empty()) {
    std::string names;
    for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
    throw Error("frame " + std::to_string(index) + ": camera(s) " + names +
                " delivered no frame while the others did (camera dropped out)");
  }
  return true;
}

std::vector<cv::Mat> DatasetReader::emptyScene(std::size_t camera, int max_frames) const {
  std::unique_ptr<FrameSource> source;
  try {
    source = FrameSource::open(dataset_.cameras.at(camera).background);
  } catch (const Error& e) {
    throw Error(sourceField(dataset_, camera, "background") + e.what());
  }
  std::vector<cv::Mat> frames;
  cv::Mat f;
  for (int i = 0; (max_frames <= 0 || i < max_frames) && source->read(i, f); ++i) {
    checkSize(f, dataset_.rig.cameras[camera], "empty-scene frame " + std::to_string(i));
    frames.push_back(f.clone());
  }
  if (frames.empty())
    throw Error("camera '" + dataset_.cameras[camera].name + "': no empty-scene frames in " +
                dataset_.cameras[camera].background.string());
  return frames;
}

}  // namespace hulltrack
