// libFuzzer target: frame-source paths (FrameSource::open and read): a video, an image,
// a directory of images or a printf-style pattern, relative to the sandbox
// (fuzz_support.hpp). The input is the path; paths leaving the sandbox are left out, as
// are the patterns of isKnownBadPattern (issue 23, branch robust).
#include <opencv2/core.hpp>

#include "fuzz_support.hpp"
#include "hulltrack/frame_source.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  const std::string path(reinterpret_cast<const char*>(data), size);
  if (path.find('\0') != std::string::npos || fuzz::leavesSandbox(path) ||
      fuzz::isKnownBadPattern(path))
    return 0;
  const std::string full = (fuzz::sandbox() / path).string();
  fuzz::expectCleanError([&] {
    const auto source = FrameSource::open(full);
    cv::Mat bgr;
    for (int i = 0; i < 4 && source->read(i, bgr); ++i)
      if (bgr.type() != CV_8UC3 || bgr.size() != source->size()) {
        std::fprintf(stderr, "FINDING: frame %d of %s is not 8-bit BGR of the source's size\n", i,
                     full.c_str());
        std::abort();
      }
  });
  return 0;
}
