#include "runtime/component.hpp"

#include <algorithm>

namespace crest::runtime {

namespace {

int Count(const std::vector<std::string>& list, const std::string& topic) {
  return static_cast<int>(std::count(list.begin(), list.end(), topic));
}

}  // namespace

bool ComponentContext::WriterInProcess(const std::string& topic) const {
  for (const std::string& c : process_.components)
    if (c != name_ && Count(TopicsOf(c).publishes, topic)) return true;
  return false;
}

int ComponentContext::ExternalReaders(const std::string& topic) const {
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (Count(TopicsOf(c).subscribes, topic) && !Count(process_.components, c)) ++n;
  if (run_.with_launcher && Count(TopicsOf("launcher").subscribes, topic)) ++n;
  return n;
}

int ComponentContext::ExpectedReaders(const std::string& topic) const {
  if (topic == "component_status") return 0;  // best effort health: nobody has to listen
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (c != name_ && Count(TopicsOf(c).subscribes, topic)) ++n;
  if (run_.with_launcher && Count(TopicsOf("launcher").subscribes, topic)) ++n;
  return n;
}

int ComponentContext::ExpectedWriters(const std::string& topic) const {
  if (topic == "component_status") return 0;
  int n = 0;
  for (const std::string& c : deploy_.Components())
    if (c != name_ && Count(TopicsOf(c).publishes, topic)) ++n;
  if (topic == "controller_config" && run_.expect_config) ++n;
  return n;
}

}  // namespace crest::runtime
