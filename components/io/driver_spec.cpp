#include "io/driver_spec.hpp"

namespace crest::io {

std::optional<DriverSpec> ReadDriverSpec(StrictMap& m, const std::filesystem::path& file) {
  std::optional<StrictMap> d = m.OptionalMap("driver");
  if (!d) return std::nullopt;
  DriverSpec s;
  s.library = PathRelativeTo(file, d->String("library"));
  s.name = d->String("name");
  if (s.name.empty()) d->Fail("name", d->PathOf("name") + " is empty");
  s.source = d->source();
  s.options_path = d->PathOf("options");
  s.options = YAML::Node(YAML::NodeType::Map);
  if (std::optional<StrictMap> options = d->OptionalMap("options")) {
    // Read by the driver later (DriverSpec::Options): its keys are checked when the driver reads
    // them.
    s.options = options->node();
  }
  d->Finish();
  return s;
}

std::optional<DriverSpec> ReadDevice(StrictMap& m, const std::filesystem::path& file,
                                     std::string* device) {
  std::optional<DriverSpec> driver = ReadDriverSpec(m, file);
  if (driver && m.Has("device")) m.Fail("device", "give device or driver, not both");
  *device = driver ? driver->name : m.String("device", *device);
  return driver;
}

}  // namespace crest::io
