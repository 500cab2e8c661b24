// libFuzzer target: rig files. The first input byte picks the file's extension, which
// picks OpenCV FileStorage's parser (YAML, XML, JSON); the rest is the file. Selector 4
// reads the file as a utrecht4 per-camera calibration (loadUtrechtCamera) instead.
#include "fuzz_support.hpp"
#include "hulltrack/rig.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".yml", ".yaml", ".xml", ".json", ".xml"};
  const int selector = data[0] % 5;
  const auto path = fuzz::scratchDir() / (std::string("rig") + kExtensions[selector]);
  fuzz::writeFile(path, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  fuzz::expectCleanError([&] {
    if (selector == 4) {
      loadUtrechtCamera(path, "cam1", 644, 486).validate();
    } else {
      const Rig rig = loadRig(path);
      rig.validate();
    }
  });
  return 0;
}
