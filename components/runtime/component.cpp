#include "runtime/component.hpp"

#include <algorithm>
#include <stdexcept>

namespace crest::runtime {

// component_status is nobody's declared port (the host publishes it, best effort): no component
// waits for a reader or a writer of it.

const ComponentDeclaration& ComponentContext::declaration() const {
  return deploy_.catalog.Get(name_);
}

void ComponentContext::RequireDeclared(const std::string& topic, bool publish) const {
  const ComponentDeclaration& d = declaration();
  if (publish ? d.Publishes(topic) : d.Subscribes(topic)) return;
  throw std::logic_error(name_ + (publish ? " publishes " : " subscribes to ") + topic +
                         ", which its declaration (" + name_ + "_ports.hpp) does not list");
}

bool ComponentContext::WriterInProcess(const std::string& topic) const {
  for (const std::string& c : process_.components)
    if (c != name_ && deploy_.catalog.Get(c).Publishes(topic)) return true;
  return false;
}

int ComponentContext::ExternalReaders(const std::string& topic) const {
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (deploy_.catalog.Get(c).Subscribes(topic) &&
        std::find(process_.components.begin(), process_.components.end(), c) ==
            process_.components.end())
      ++n;
  if (run_.with_launcher && LauncherDeclaration().Subscribes(topic)) ++n;
  return n;
}

int ComponentContext::ExpectedReaders(const std::string& topic) const {
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (c != name_ && deploy_.catalog.Get(c).Subscribes(topic)) ++n;
  if (run_.with_launcher && LauncherDeclaration().Subscribes(topic)) ++n;
  return n;
}

int ComponentContext::ExpectedWriters(const std::string& topic) const {
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (c != name_ && deploy_.catalog.Get(c).Publishes(topic)) ++n;
  if (run_.expect_config && LauncherDeclaration().Publishes(topic)) ++n;
  return n;
}

int ComponentContext::AllowedWriters(const std::string& topic) const {
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (c != name_ && deploy_.catalog.Get(c).Publishes(topic)) ++n;
  // The launcher of the configuration host (ConfigurationHost), whether or not it sends anything:
  // the other hosts' launchers write nothing.
  if (run_.with_launcher && LauncherDeclaration().Publishes(topic)) ++n;
  return n;
}

}  // namespace crest::runtime
