#pragma once
// The rig file saveRig() writes, without its validation: saveRig() validates and calls it;
// tests call it to write a rig that saveRig() refuses (an implausible camera), so that the
// loaders' refusals are checked on the file format itself.
#include <filesystem>

#include "hulltrack/rig.hpp"

namespace hulltrack::detail {

// Writes `rig` to `path` (OpenCV FileStorage, the format by the extension). Throws
// hulltrack::Error naming the path when it cannot be written.
void writeRigFile(const Rig& rig, const std::filesystem::path& path);

}  // namespace hulltrack::detail
