// libFuzzer target: joint files (readJointFile). The first input byte picks JSON or CSV
// (by the extension, as the reader does); the rest is the file.
#include "fuzz_support.hpp"
#include "hulltrack/evaluation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  if (size < 1) return 0;
  const auto path = fuzz::scratchDir() / (data[0] % 2 ? "joints.csv" : "joints.json");
  fuzz::writeFile(path, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  fuzz::expectCleanError([&] { readJointFile(path); });
  return 0;
}
