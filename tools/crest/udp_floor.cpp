#include "crest/udp_floor.hpp"

#include <utility>
#include <vector>

#include "common/errors.hpp"
#include "runtime/supervisor.hpp"

namespace crest::cli {

std::filesystem::path FloorExecutable() {
  const std::filesystem::path self = runtime::SelfExecutable();
  for (const std::filesystem::path& p :
       {self.parent_path() / "crest-udp-floor", self.parent_path() / "bench" / "crest-udp-floor"})
    if (std::filesystem::exists(p)) return p;
  throw InvalidSpec("crest-udp-floor is not beside " + self.string() +
                    " (it is built with crest; --no-floor runs without the floor)");
}

std::string FloorProcesses(const runtime::DeploySpec& spec) {
  const std::vector<std::pair<std::string, std::string>> roles = {
      {"plant_emulator", "emulator"},
      {"encoder_acquisition", "encoder"},
      {"reset_controller", "controller"},
      {"actuator_output", "actuator"},
      {"frequency_identifier", "identifier"}};
  std::string out;
  std::vector<bool> placed(roles.size(), false);
  for (const runtime::HostSpec& h : spec.hosts)
    for (const runtime::ProcessSpec& p : h.processes) {
      std::string group;
      for (const std::string& c : p.components)
        for (size_t i = 0; i < roles.size(); ++i)
          if (c == roles[i].first && !placed[i])
            group += (group.empty() ? "" : "+") + roles[i].second, placed[i] = true;
      if (!group.empty()) out += (out.empty() ? "" : ",") + group;
    }
  for (size_t i = 0; i < roles.size(); ++i)
    if (!placed[i]) out += (out.empty() ? "" : ",") + roles[i].second;
  return out;
}

}  // namespace crest::cli
