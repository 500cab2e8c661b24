// libFuzzer target: the calibration formats of calibration.hpp. The first input byte
// picks the format:
//   0-2  an OpenCV camera file (loadOpenCvCamera) as .yml, .xml or .json;
//   3    EasyMocap: intri.yml, then kExtriSeparator, then extri.yml (loadEasyMocap);
//   4-5  calibration.toml (loadCalibrationToml) in metres or millimetres.
// The rest is the file(s).
#include <vector>

#include "fuzz_support.hpp"
#include "hulltrack/calibration.hpp"

namespace {
constexpr std::string_view kExtriSeparator = "\n==== extri.yml ====\n";
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  if (size < 1) return 0;
  const int selector = data[0] % 6;
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  const auto& dir = fuzz::scratchDir();
  fuzz::expectCleanError([&] {
    if (selector <= 2) {
      static const char* const kExtensions[] = {".yml", ".xml", ".json"};
      const auto path = dir / (std::string("camera") + kExtensions[selector]);
      fuzz::writeFile(path, body);
      loadOpenCvCamera(path, "camera").validate();
    } else if (selector == 3) {
      const std::size_t cut = body.find(kExtriSeparator);
      fuzz::writeFile(dir / "intri.yml", body.substr(0, cut));
      fuzz::writeFile(dir / "extri.yml", cut == std::string_view::npos
                                             ? std::string_view()
                                             : body.substr(cut + kExtriSeparator.size()));
      std::vector<std::string> warnings;
      loadEasyMocap(dir / "intri.yml", dir / "extri.yml", &warnings).validate();
    } else {
      const auto path = dir / "calibration.toml";
      fuzz::writeFile(path, body);
      loadCalibrationToml(path, selector == 4 ? 1.0 : 0.001).validate();
    }
  });
  return 0;
}
