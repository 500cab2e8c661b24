// `hulltrack devices`: lists the Vulkan devices and says which one hulltrack would pick.
#include <fmt/core.h>

#include "cli/commands.hpp"
#include "hulltrack/gpu.hpp"

namespace hulltrack::cli {

void addDevicesCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("devices", "List Vulkan devices and the one hulltrack picks");
  auto device = std::make_shared<std::string>();
  cmd->add_option("--device", *device,
                  "Device to pick: name substring or index (default: best; env HULLTRACK_DEVICE)");
  cmd->callback([=] {
    for (const GpuDeviceInfo& d : listGpuDevices())
      fmt::print("[{}] {} ({}, Vulkan {})\n", d.index, d.name, d.type, d.api_version);
    const auto ctx = GpuContext::create({*device, false});
    fmt::print("hulltrack uses [{}] {}\n", ctx->device().index, ctx->device().name);
  });
}

}  // namespace hulltrack::cli
