// libFuzzer target: the BVH reader. The input is BVH text for parseBvh; what it accepts
// must be a skeleton the rest of the library can use, so the rest pose, the first and
// last frames and the joint-role recognition run on it too.
#include <sstream>

#include "fuzz_support.hpp"
#include "hulltrack/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hulltrack;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  fuzz::expectCleanError([&] {
    const Bvh bvh = parseBvh(in, "fuzz.bvh", 0.05644);
    forwardKinematics(bvh, restPose(bvh));
    if (bvh.frameCount() > 0) {
      forwardKinematics(bvh, framePose(bvh, 0));
      forwardKinematics(bvh, framePose(bvh, bvh.frameCount() - 0.5));
    }
    const JointRoles roles = recogniseJointRoles(bvh);
    roles.positions(forwardKinematics(bvh, restPose(bvh)));
  });
  return 0;
}
