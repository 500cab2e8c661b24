#pragma once
// The one exception type hulltrack throws at set-up time (file loading, option
// validation, GPU context creation). Per-frame hot paths report problems in their
// result structs instead of throwing.
#include <stdexcept>
#include <string>

namespace hulltrack {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hulltrack
