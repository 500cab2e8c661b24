#include <cstring>

#include "gpu/buffer.hpp"
#include "gpu/sequence.hpp"

namespace hulltrack::gpu {

std::unique_ptr<Buffer> makeDeviceBuffer(GpuContext& context, const void* data, std::size_t bytes) {
  auto device = std::make_unique<Buffer>(context, bytes, MemoryUse::DeviceOnly);
  Buffer staging(context, bytes, MemoryUse::Upload);
  std::memcpy(staging.mapped(), data, bytes);
  staging.flushHostWrites();
  Sequence seq(context);
  seq.begin();
  seq.copy(staging, *device, bytes);
  seq.barrier();
  seq.end();
  seq.run();
  return device;
}

}  // namespace hulltrack::gpu
