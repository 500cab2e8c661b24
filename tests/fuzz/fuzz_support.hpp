#pragma once
// Shared by the libFuzzer targets of tests/fuzz (README "Sanitizers and fuzzers").
//
// Each target feeds its input through a public loader and accepts exactly one way to
// fail: a hulltrack::Error. Any other exception is a finding (reported on stderr, then
// abort(), which libFuzzer records as a crash), as are the sanitizers' reports, a hang
// (-timeout) and memory past -rss_limit_mb.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>

#include "hulltrack/error.hpp"

namespace hulltrack::fuzz {

// A directory of this process's own, created on first use and removed at exit.
const std::filesystem::path& scratchDir();

// Writes `bytes` to `path` (binary, truncating).
void writeFile(const std::filesystem::path& path, std::string_view bytes);

// A read-only tree of small, valid inputs that paths in the fuzzed files may name
// (relative to its root), made once per process:
//   rig.yml                   makeBenchRig(4); cameras cam1..cam4
//   cam1..cam4/%06d.png       3 frames each (000000..000002), 16x12 BGR
//   cam1..cam4/background/    2 images
//   cam1..cam4/config.xml     the utrecht4 calibration layout (loadUtrechtCamera)
//   video.avi                 3 frames, 16x12, MJPG
//   mixed/                    two images of different sizes
//   gray/%d.pgm               2 single-channel frames
//   empty/, notes.txt, bad.png (not an image), truth/joints.json
const std::filesystem::path& sandbox();

// True when `path` leaves the sandbox: absolute, or holding a ".." component.
bool leavesSandbox(std::string_view path);

// True when `path` holds a '%' other than one "%d" / "%0Nd" (N of 1 or 2 digits).
// FrameSource::open hands such a path to snprintf as its format (issue 23: a crash or
// a hang for "%s", "%n", "%.0s"...); branch robust is making patterns exactly one
// %d/%0Nd and everything else a plain path. Until that lands, the fuzzers leave that
// class of input out so that they find what else is there; remove this filter then.
bool isKnownBadPattern(std::string_view path);

// Runs `load`; a hulltrack::Error is the clean refusal, anything else aborts.
template <class F>
void expectCleanError(F&& load) {
  try {
    load();
  } catch (const hulltrack::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FINDING: %s escaped instead of a hulltrack::Error: %s\n",
                 typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "FINDING: a non-std exception escaped\n");
    std::abort();
  }
}

}  // namespace hulltrack::fuzz
