#pragma once
// The error of every calibration-file loader: "FILE: camera 'NAME': field 'FIELD': why",
// leaving out the parts that are empty.
#include <filesystem>
#include <string>

#include "hulltrack/error.hpp"

namespace hulltrack::detail {

[[noreturn]] inline void throwFileError(const std::filesystem::path& file,
                                        const std::string& camera, const std::string& field,
                                        const std::string& why) {
  std::string msg = file.string() + ": ";
  if (!camera.empty()) msg += "camera '" + camera + "': ";
  if (!field.empty()) msg += "field '" + field + "': ";
  throw Error(msg + why);
}

}  // namespace hulltrack::detail
