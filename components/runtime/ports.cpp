#include "runtime/ports.hpp"

#include <algorithm>

#include "common/errors.hpp"

namespace crest::runtime {
namespace {

bool Has(const std::vector<Port>& ports, std::string_view topic) {
  return std::any_of(ports.begin(), ports.end(), [&](const Port& p) { return p.topic == topic; });
}

}  // namespace

bool ComponentDeclaration::Publishes(std::string_view topic) const { return Has(publishes, topic); }
bool ComponentDeclaration::Subscribes(std::string_view topic) const {
  return Has(subscribes, topic);
}

const ComponentDeclaration& LauncherDeclaration() {
  static const ComponentDeclaration d{
      "launcher",
      "crest launch: starts and supervises a host's processes, records the run",
      {PortOf<messages::ControllerConfig>()},
      {PortOf<messages::LoopSignals>(), PortOf<messages::ConfigStatus>(),
       PortOf<messages::FrequencyResponse>()}};
  return d;
}

Catalog::Catalog(std::vector<const ComponentDeclaration*> declarations)
    : declarations_(std::move(declarations)) {
  for (size_t i = 0; i < declarations_.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (declarations_[i]->kind == declarations_[j]->kind)
        throw InvalidSpec("component kind '" + std::string(declarations_[i]->kind) +
                          "' is declared twice");
}

const ComponentDeclaration* Catalog::Find(std::string_view kind) const {
  for (const ComponentDeclaration* d : declarations_)
    if (d->kind == kind) return d;
  return nullptr;
}

const ComponentDeclaration& Catalog::Get(std::string_view kind) const {
  if (const ComponentDeclaration* d = Find(kind)) return *d;
  throw InvalidSpec("unknown component '" + std::string(kind) + "' (known: " + KindsText() + ")");
}

std::vector<std::string> Catalog::Kinds() const {
  std::vector<std::string> kinds;
  for (const ComponentDeclaration* d : declarations_) kinds.emplace_back(d->kind);
  return kinds;
}

std::string Catalog::KindsText() const {
  std::string s;
  for (const ComponentDeclaration* d : declarations_)
    s += (s.empty() ? "" : ", ") + std::string(d->kind);
  return s;
}

}  // namespace crest::runtime
