#include "transport/qos_xml.hpp"

#include <tinyxml2.h>

#include <cstdlib>
#include <set>

#include "common/errors.hpp"
#include "common/text_file.hpp"

namespace crest::transport {
namespace {

using tinyxml2::XMLElement;

[[noreturn]] void Fail(const std::filesystem::path& file, const std::string& where,
                       const std::string& what) {
  throw InvalidSpec(file.string() + ": " + where + ": " + what);
}

std::string Text(const XMLElement* e) {
  return e && e->GetText() ? std::string(e->GetText()) : std::string();
}

// <sec>..</sec><nanosec>..</nanosec>; DURATION_INFINITE_SEC makes it infinite (nullopt).
std::optional<std::chrono::nanoseconds> Duration(const XMLElement* e,
                                                 const std::filesystem::path& file,
                                                 const std::string& where) {
  const std::string sec = Text(e->FirstChildElement("sec"));
  const std::string nsec = Text(e->FirstChildElement("nanosec"));
  if (sec == "DURATION_INFINITE_SEC" || nsec == "DURATION_INFINITE_NSEC") return std::nullopt;
  try {
    size_t a = 0, b = 0;
    const long long s = sec.empty() ? 0 : std::stoll(sec, &a);
    const long long n = nsec.empty() ? 0 : std::stoll(nsec, &b);
    if (a != sec.size() || b != nsec.size() || s < 0 || n < 0 || n >= 1000000000)
      throw std::invalid_argument("");
    return std::chrono::seconds(s) + std::chrono::nanoseconds(n);
  } catch (const std::exception&) {
    Fail(file, where, "duration sec = '" + sec + "', nanosec = '" + nsec + "' is not valid");
  }
}

QosPolicy ParseEntityQos(const XMLElement* q, const std::filesystem::path& file,
                         const std::string& where) {
  static const std::set<std::string> known{"reliability",     "history",  "durability",
                                           "resource_limits", "deadline", "liveliness"};
  QosPolicy p;
  for (const XMLElement* e = q->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string name = e->Name();
    if (!known.count(name)) Fail(file, where, "unknown QoS element <" + name + ">");
    const std::string kind = Text(e->FirstChildElement("kind"));
    if (name == "reliability") {
      if (kind == "RELIABLE_RELIABILITY_QOS")
        p.reliable = true;
      else if (kind == "BEST_EFFORT_RELIABILITY_QOS")
        p.reliable = false;
      else
        Fail(file, where, "reliability kind '" + kind + "'");
    } else if (name == "history") {
      if (kind == "KEEP_ALL_HISTORY_QOS") {
        p.keep_all = true;
      } else if (kind == "KEEP_LAST_HISTORY_QOS") {
        p.keep_all = false;
        const std::string depth = Text(e->FirstChildElement("depth"));
        p.depth = depth.empty() ? 1 : std::atoi(depth.c_str());
        if (p.depth < 1) Fail(file, where, "history depth '" + depth + "' must be >= 1");
      } else {
        Fail(file, where, "history kind '" + kind + "'");
      }
    } else if (name == "durability") {
      if (kind == "TRANSIENT_LOCAL_DURABILITY_QOS")
        p.transient_local = true;
      else if (kind == "VOLATILE_DURABILITY_QOS")
        p.transient_local = false;
      else
        Fail(file, where,
             "durability kind '" + kind + "' (crest uses VOLATILE or TRANSIENT_LOCAL)");
    } else if (name == "resource_limits") {
      const std::string max = Text(e->FirstChildElement("max_samples"));
      p.max_samples = max == "LENGTH_UNLIMITED" || max.empty() ? -1 : std::atoi(max.c_str());
      if (p.max_samples == 0)
        Fail(file, where, "resource_limits max_samples 0 (use LENGTH_UNLIMITED)");
    } else if (name == "deadline") {
      const XMLElement* period = e->FirstChildElement("period");
      if (!period) Fail(file, where, "deadline needs <period>");
      p.deadline = Duration(period, file, where + " deadline");
    } else if (name == "liveliness") {
      if (!kind.empty() && kind != "AUTOMATIC_LIVELINESS_QOS")
        Fail(file, where, "liveliness kind '" + kind + "' (crest uses AUTOMATIC)");
      const XMLElement* lease = e->FirstChildElement("lease_duration");
      if (!lease) Fail(file, where, "liveliness needs <lease_duration>");
      p.liveliness_lease = Duration(lease, file, where + " liveliness");
    }
  }
  // Resource limits only bound KEEP_ALL; under KEEP_LAST the depth does (the Fast DDS side reads
  // them the same way).
  if (!p.keep_all) p.max_samples = -1;
  return p;
}

}  // namespace

QosTable LoadDdsXmlQos(const std::filesystem::path& file, Mode mode) {
  tinyxml2::XMLDocument doc;
  const std::string text = ReadTextFile(file);
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    throw InvalidSpec(file.string() + ": cannot be read as XML: " + std::string(doc.ErrorStr()));
  }
  const XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "dds")
    Fail(file, "root", "the root element must be <dds>");
  const XMLElement* library = nullptr;
  for (const XMLElement* l = root->FirstChildElement("qos_library"); l;
       l = l->NextSiblingElement("qos_library"))
    if (l->Attribute("name") && std::string(l->Attribute("name")) == "crest") library = l;
  if (!library) Fail(file, "root", "no <qos_library name=\"crest\">");
  // Every profile is read and checked, whichever mode runs, so a typo in the other mode's profile
  // is caught too.
  QosTable table;
  auto read = [&](const std::string& name) {
    const XMLElement* profile = nullptr;
    for (const XMLElement* p = library->FirstChildElement("qos_profile"); p;
         p = p->NextSiblingElement("qos_profile"))
      if (p->Attribute("name") && name == p->Attribute("name")) profile = p;
    if (!profile) Fail(file, "library crest", "missing <qos_profile name=\"" + name + "\">");
    const XMLElement* w = profile->FirstChildElement("datawriter_qos");
    const XMLElement* r = profile->FirstChildElement("datareader_qos");
    if (!w || !r) Fail(file, "profile " + name, "needs both <datawriter_qos> and <datareader_qos>");
    const QosPolicy writer = ParseEntityQos(w, file, "profile " + name + " datawriter_qos");
    const QosPolicy reader = ParseEntityQos(r, file, "profile " + name + " datareader_qos");
    if (!(writer == reader)) {
      Fail(file, "profile " + name,
           "datawriter_qos (" + writer.Describe() + ") and datareader_qos (" + reader.Describe() +
               ") differ; crest uses one QoS per class");
    }
    return writer;
  };
  const QosPolicy lockstep = read(ProfileName(TopicClass::kSamples, Mode::kLockstep));
  const QosPolicy realtime = read(ProfileName(TopicClass::kSamples, Mode::kRealtime));
  table[TopicClass::kSamples] = mode == Mode::kLockstep ? lockstep : realtime;
  for (TopicClass c : {TopicClass::kConfiguration, TopicClass::kTelemetry, TopicClass::kHealth})
    table[c] = read(ProfileName(c, mode));
  return table;
}

std::filesystem::path DefaultQosDir() {
  if (const char* env = std::getenv("CREST_QOS_DIR")) return env;
  const std::filesystem::path source(CREST_SOURCE_QOS_DIR);
  if (std::filesystem::exists(source / "cyclonedds.xml")) return source;
  return CREST_INSTALLED_QOS_DIR;
}

}  // namespace crest::transport
