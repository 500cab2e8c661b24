#include "hulltrack/dataset_reader.hpp"

#include <algorithm>

#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// "WxH but its calibration says WxH" when `size` is not the camera's, else "".
std::string sizeMismatch(cv::Size size, const Camera& cam) {
  if (size.width == cam.width && size.height == cam.height) return "";
  return std::to_string(size.width) + "x" + std::to_string(size.height) +
         " but its calibration says " + std::to_string(cam.width) + "x" +
         std::to_string(cam.height);
}

void checkSize(const cv::Mat& f, const Camera& cam, const std::string& what) {
  const std::string mismatch = sizeMismatch(f.size(), cam);
  if (!mismatch.empty()) throw Error("camera '" + cam.name + "': " + what + " is " + mismatch);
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

bool DatasetReader::read(int index, std::vector<cv::Mat>& frames,
                         std::vector<std::string>& missing) {
  frames.resize(videos_.size());
  missing.assign(videos_.size(), std::string());
  std::size_t ended = 0;
  for (std::size_t c = 0; c < videos_.size(); ++c) {
    try {
      if (!videos_[c]->read(index, frames[c])) {
        frames[c].release();
        missing[c] =
            "its video " + videos_[c]->path() + " ended before frame " + std::to_string(index);
        ++ended;
        continue;
      }
      const std::string mismatch = sizeMismatch(frames[c].size(), dataset_.rig.cameras[c]);
      if (!mismatch.empty()) {
        frames[c].release();
        missing[c] = "frame " + std::to_string(index) + " is " + mismatch;
      }
    } catch (const Error& e) {
      // A missing or unreadable file: this frame only.
      frames[c].release();
      missing[c] = e.what();
    }
  }
  return ended < videos_.size();
}

bool DatasetReader::read(int index, std::vector<cv::Mat>& frames) {
  std::vector<std::string> missing;
  if (!read(index, frames, missing)) return false;
  std::string why;
  for (std::size_t c = 0; c < missing.size(); ++c)
    if (!missing[c].empty())
      why +=
          (why.empty() ? "camera '" : "; camera '") + dataset_.cameras[c].name + "': " + missing[c];
  if (!why.empty())
    throw Error("frame " + std::to_string(index) + ": " + why + " (camera dropped out)");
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
