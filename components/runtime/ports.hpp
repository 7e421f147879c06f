#pragma once
// What a component publishes and subscribes, declared once by the component itself
// (components/<name>/<name>_ports.hpp), and the catalog of the kinds a program knows. The deploy
// loader, the routing between the in-process and the DDS bus, the counts of peers a component
// waits for and the launcher all read these declarations; nothing else lists topics or kinds.
// ComponentContext refuses an endpoint its component did not declare.
//
// Every component also publishes and subscribes component_status (the host does it for it); the
// declarations leave it out.

#include <string>
#include <string_view>
#include <vector>

#include "transport/qos.hpp"

namespace crest::runtime {

// One input or output: the topic, its message type and its QoS class.
struct Port {
  std::string_view topic;
  messages::MessageType type;
  transport::TopicClass topic_class;
};

// The port of message type T on its default topic (MessageTraits<T>::kTopic).
template <typename T>
constexpr Port PortOf() {
  using Traits = transport::MessageTraits<T>;
  return Port{Traits::kTopic, Traits::kType, Traits::kClass};
}

struct ComponentDeclaration {
  std::string_view kind;  // as deploy files name it: "reset_controller"
  std::string_view what;  // one line for messages and --help
  std::vector<Port> publishes;
  std::vector<Port> subscribes;

  bool Publishes(std::string_view topic) const;
  bool Subscribes(std::string_view topic) const;
  bool Uses(std::string_view topic) const { return Publishes(topic) || Subscribes(topic); }
};

// The launcher's own endpoints (crest launch is a peer of every deployment it starts): it
// publishes controller updates and records loop signals, answers and responses.
const ComponentDeclaration& LauncherDeclaration();

// The component kinds a program knows, by their declarations (which must outlive the catalog:
// each component's is a function-local static).
class Catalog {
 public:
  Catalog() = default;
  explicit Catalog(std::vector<const ComponentDeclaration*> declarations);

  // nullptr for an unknown kind.
  const ComponentDeclaration* Find(std::string_view kind) const;
  // Throws InvalidSpec "unknown component 'x' (known: a, b, c)".
  const ComponentDeclaration& Get(std::string_view kind) const;
  std::vector<std::string> Kinds() const;
  std::string KindsText() const;  // "a, b, c"

 private:
  std::vector<const ComponentDeclaration*> declarations_;
};

}  // namespace crest::runtime
