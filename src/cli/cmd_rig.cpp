// `hulltrack rig`: writes the standard bench rig of DESIGN.md, or a ring of N cameras.
#include <fmt/core.h>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack::cli {

void addRigCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("rig", "Write the standard bench rig (or a ring of N cameras)");
  auto cameras = std::make_shared<int>(4);
  auto out = std::make_shared<std::string>();
  cmd->add_option("--cameras", *cameras, "Number of cameras on the ring")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--out", *out, "Rig file to write (.yml, .xml or .json)")->required();
  cmd->callback([=] {
    checkOutputFile(*out, "--out");
    const Rig rig = makeBenchRig(*cameras);
    saveRig(rig, *out);
    fmt::print("wrote {} cameras to {}\n", rig.size(), *out);
  });
}

}  // namespace hulltrack::cli
