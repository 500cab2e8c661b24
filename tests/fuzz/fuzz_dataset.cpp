// libFuzzer target: dataset manifests (loadDataset). The input is the manifest, placed in
// the sandbox (fuzz_support.hpp), whose rig, frames and utrecht4 configs its paths may
// name. Manifests naming paths outside the sandbox are left out (they would read whatever
// the machine holds, /dev/zero included), as are the printf-pattern paths of
// isKnownBadPattern (issue 23, branch robust).
#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "hulltrack/dataset.hpp"

namespace {

bool pathsStayInside(const nlohmann::json& j) {
  using hulltrack::fuzz::isKnownBadPattern;
  using hulltrack::fuzz::leavesSandbox;
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    return !leavesSandbox(s) && !isKnownBadPattern(s);
  }
  if (j.is_structured())
    for (const auto& e : j)
      if (!pathsStayInside(e)) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  const std::string text(reinterpret_cast<const char*>(data), size);
  // The filter parses as the loader does; what it cannot parse goes to the loader as is.
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, false);
  if (!parsed.is_discarded() && !pathsStayInside(parsed)) return 0;
  const auto manifest = fuzz::sandbox() / "manifest.json";
  fuzz::writeFile(manifest, text);
  fuzz::expectCleanError([&] {
    const Dataset d = loadDataset(manifest);
    d.rig.validate();
  });
  return 0;
}
