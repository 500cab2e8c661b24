// A frame source that injects faults into another's frames (faults.hpp).
#include "accuracy/faults.hpp"

#include <vector>
#include <opencv2/core.hpp>

namespace hulltrack::accuracy {

const char* faultName(Fault f) {
  switch (f) {
    case Fault::Blank: return "blank";
    case Fault::Noise: return "noise";
    case Fault::StaleCamera: return "stale camera";
  }
  return "?";
}

namespace {

class FaultySource final : public PipelineSource {
 public:
  FaultySource(PipelineSource& inner, std::map<int, Fault> faults, int lag)
      : inner_(inner), faults_(std::move(faults)), history_(std::size_t(lag) + 1), rng_(0x5eed) {}
  const Rig& rig() const override { return inner_.rig(); }
  int frameCount() const override { return inner_.frameCount(); }
  double fps() const override { return inner_.fps(); }
  std::vector<cv::Mat> emptyScene(std::size_t camera, int max_frames) override {
    std::vector<cv::Mat> frames = inner_.emptyScene(camera, max_frames);
    if (blank_.size() <= camera) blank_.resize(camera + 1);
    if (!frames.empty()) blank_[camera] = frames.front().clone();
    return frames;
  }
  bool read(int index, std::vector<cv::Mat>& frames, std::vector<std::string>& missing) override {
    if (!inner_.read(index, frames, missing)) return false;
    // Camera 0's last lag + 1 frames, for the stale-camera fault: a ring whose images are
    // reused (copyTo allocates only the first time), `read_` of them written.
    if (!frames.empty() && !frames[0].empty()) {
      frames[0].copyTo(history_[read_ % history_.size()]);
      ++read_;
    }
    const auto it = faults_.find(index);
    if (it == faults_.end()) return true;
    switch (it->second) {
      case Fault::Blank:
        for (std::size_t c = 0; c < frames.size(); ++c)
          if (c < blank_.size() && !blank_[c].empty() && !frames[c].empty())
            blank_[c].copyTo(frames[c]);
        break;
      case Fault::Noise:
        for (cv::Mat& f : frames)
          if (!f.empty()) rng_.fill(f, cv::RNG::UNIFORM, 0, 256);
        break;
      case Fault::StaleCamera:
        // The oldest frame kept: lag frames before this one, or the first when fewer.
        if (!frames.empty() && !frames[0].empty() && read_ > 0)
          history_[read_ > history_.size() ? read_ % history_.size() : 0].copyTo(frames[0]);
        break;
    }
    return true;
  }

 private:
  PipelineSource& inner_;
  std::map<int, Fault> faults_;
  std::vector<cv::Mat> history_;  // camera 0's last lag + 1 frames, a ring
  std::size_t read_ = 0;          // frames written into history_
  cv::RNG rng_;
  std::vector<cv::Mat> blank_;
};

}  // namespace

std::unique_ptr<PipelineSource> makeFaultySource(PipelineSource& inner,
                                                 std::map<int, Fault> faults, int lag) {
  return std::make_unique<FaultySource>(inner, std::move(faults), lag);
}

}  // namespace hulltrack::accuracy
