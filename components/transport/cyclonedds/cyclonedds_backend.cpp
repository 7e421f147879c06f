#include "transport/cyclonedds/cyclonedds_backend.hpp"

#include <arpa/inet.h>
#include <dds/dds.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <mutex>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "common/errors.hpp"
#include "crest.h"
#include "transport/bus.hpp"
#include "transport/wire_fields.hpp"

namespace crest::transport {
namespace {

// Field-by-field conversion between the plain structs and idlc's C structs, with compile-time
// checks that the IDL and messages.hpp agree on every field's type and array size.
template <typename T, typename W>
requires(!std::is_array_v<W>) void CycOut(const T& in, W& out) {
  static_assert(std::is_same_v<W, wire::WireType<T>>, "a field's type differs from the IDL's");
  out = wire::WireValue(in);
}
template <typename T, size_t N, typename W, size_t M>
void CycOut(const std::array<T, N>& in, W (&out)[M]) {
  static_assert(N == M && std::is_same_v<W, T>,
                "an array field's type or size differs from the IDL's");
  std::memcpy(out, in.data(), sizeof(out));
}
// The wire string borrows the message's buffer for the duration of the write.
void CycOut(const std::string& in, char*& out) { out = const_cast<char*>(in.c_str()); }

template <typename W, typename T>
requires(!std::is_array_v<W>) void CycIn(const W& in, T& out) { wire::FromWireValue(in, out); }
template <typename W, size_t M, typename T, size_t N>
void CycIn(const W (&in)[M], std::array<T, N>& out) {
  std::memcpy(out.data(), in, sizeof(in));
}
void CycIn(char* in, std::string& out) { out = in ? in : ""; }

#define CREST_CYC_OUT(name) CycOut(in.name, out.name);
#define CREST_CYC_IN(name) CycIn(in.name, out.name);
#define CREST_CYC_CONVERSION(Name)                                                  \
  [[maybe_unused]] void ToWire(const messages::Name& in, crest_msg_##Name& out) {   \
    CREST_WIRE_FIELDS_##Name(CREST_CYC_OUT)                                         \
  }                                                                                 \
  [[maybe_unused]] void FromWire(const crest_msg_##Name& in, messages::Name& out) { \
    CREST_WIRE_FIELDS_##Name(CREST_CYC_IN)                                          \
  }
CREST_WIRE_MESSAGES(CREST_CYC_CONVERSION)
#undef CREST_CYC_CONVERSION
#undef CREST_CYC_OUT
#undef CREST_CYC_IN

dds_duration_t ToCyclone(const std::optional<std::chrono::nanoseconds>& d) {
  return d ? static_cast<dds_duration_t>(d->count()) : DDS_INFINITY;
}

dds_qos_t* ToCyclone(const QosPolicy& p) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, p.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_SECS(1));
  dds_qset_history(q, p.keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST, p.depth);
  if (p.keep_all && p.max_samples > 0)
    dds_qset_resource_limits(q, p.max_samples, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  dds_qset_durability(q,
                      p.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  // No DDS deadline: crest keeps the watchdog itself (DeadlineWatch), on every vendor alike, so
  // that a reader never asks for a deadline a writer of the other vendor does not offer.
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, ToCyclone(p.liveliness_lease));
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

struct Listener {
  explicit Listener(std::optional<std::chrono::nanoseconds> period) : deadline(period) {}
  std::mutex mutex;
  std::condition_variable cv;
  uint64_t arrivals = 0;
  DeadlineWatch deadline;     // under mutex
  std::mutex callback_mutex;  // held while the callback runs
  std::function<void()> callback;
  std::atomic<uint64_t> liveliness_lost{0};
  std::atomic<int> matched{0};
};

void OnDataAvailable(dds_entity_t, void* arg) {
  auto* l = static_cast<Listener*>(arg);
  {
    std::lock_guard<std::mutex> lock(l->mutex);
    ++l->arrivals;
    l->deadline.Arrived(DeadlineWatch::Clock::now());
  }
  l->cv.notify_one();
  // Under its own lock, so that removing the callback waits for a running one; no copy, no
  // allocation per sample.
  std::lock_guard<std::mutex> lock(l->callback_mutex);
  if (l->callback) l->callback();
}
void OnLiveliness(dds_entity_t, const dds_liveliness_changed_status_t s, void* arg) {
  if (s.not_alive_count_change > 0)
    static_cast<Listener*>(arg)->liveliness_lost += static_cast<uint64_t>(s.not_alive_count_change);
}
void OnMatched(dds_entity_t, const dds_subscription_matched_status_t s, void* arg) {
  static_cast<Listener*>(arg)->matched = static_cast<int>(s.current_count);
}
// On the participant: its readers and writers inherit these (their own listeners leave them
// unset), each called with the endpoint.
void OnRequestedIncompatible(dds_entity_t reader, const dds_requested_incompatible_qos_status_t s,
                             void* arg) {
  static_cast<QosConflictLog*>(arg)->Add(static_cast<uint64_t>(reader), true, s.last_policy_id,
                                         s.total_count);
}
void OnOfferedIncompatible(dds_entity_t writer, const dds_offered_incompatible_qos_status_t s,
                           void* arg) {
  static_cast<QosConflictLog*>(arg)->Add(static_cast<uint64_t>(writer), false, s.last_policy_id,
                                         s.total_count);
}

template <typename Plain, typename Wire>
class CycloneWriter : public RawWriter {
 public:
  explicit CycloneWriter(dds_entity_t writer) : writer_(writer) {}
  ~CycloneWriter() override { dds_delete(writer_); }
  bool Write(const void* message) noexcept override {
    Wire wire{};
    ToWire(*static_cast<const Plain*>(message), wire);
    return dds_write(writer_, &wire) == DDS_RETCODE_OK;
  }
  int matched_readers() const noexcept override {
    dds_publication_matched_status_t s{};
    dds_get_publication_matched_status(writer_, &s);
    return static_cast<int>(s.current_count);
  }
  bool Acknowledged() const noexcept override {
    return dds_wait_for_acks(writer_, 0) == DDS_RETCODE_OK;
  }

 private:
  dds_entity_t writer_;
};

template <typename Plain, typename Wire>
class CycloneReader : public RawReader {
 public:
  CycloneReader(dds_entity_t reader, std::unique_ptr<Listener> listener,
                const dds_topic_descriptor_t* desc)
      : reader_(reader), listener_(std::move(listener)), desc_(desc) {}
  ~CycloneReader() override {
    dds_delete(reader_);
    // Strings taken into wire_ were allocated by Cyclone.
    dds_sample_free(&wire_, desc_, DDS_FREE_CONTENTS);
  }
  bool TakeNext(void* message, uint64_t* writer) noexcept override {
    void* samples[1] = {&wire_};
    dds_sample_info_t info;
    while (dds_take(reader_, samples, &info, 1, 1) == 1) {
      if (!info.valid_data) continue;
      *writer = info.publication_handle;
      FromWire(wire_, *static_cast<Plain*>(message));
      return true;
    }
    return false;
  }
  uint64_t arrivals() const noexcept override {
    std::lock_guard<std::mutex> lock(listener_->mutex);
    return listener_->arrivals;
  }
  bool WaitForData(uint64_t seen, std::chrono::nanoseconds timeout) noexcept override {
    std::unique_lock<std::mutex> lock(listener_->mutex);
    return listener_->cv.wait_for(lock, timeout, [&] { return listener_->arrivals != seen; });
  }
  ReaderEvents events() const noexcept override {
    std::lock_guard<std::mutex> lock(listener_->mutex);
    return {listener_->deadline.Missed(DeadlineWatch::Clock::now()),
            listener_->liveliness_lost.load(), listener_->matched.load()};
  }
  void SetDataCallback(std::function<void()> callback) override {
    std::lock_guard<std::mutex> lock(listener_->callback_mutex);
    listener_->callback = std::move(callback);
  }

 private:
  dds_entity_t reader_;
  std::unique_ptr<Listener> listener_;
  const dds_topic_descriptor_t* desc_;
  Wire wire_{};
};

// A process creates each Cyclone domain once, with the configuration of its first Bus.
struct Domains {
  std::mutex mutex;
  std::map<int, std::pair<dds_entity_t, int>> domains;  // id -> (entity, users)
};
Domains& GetDomains() {
  static Domains d;
  return d;
}

// Cyclone DDS's log (its warnings and errors) to stderr in crest's format, at most one line a
// second for each text with its port numbers left out: on a lost link it wrote
// "ddsi_udp_conn_write to udp/10.213.77.2:7410 failed with retcode -1" 319 times in 0.4 s and 2321
// in 15 s, one for each of the peer's ports (issue 37, item 5). So each peer address still gets its
// line a second; the lines held back are counted on the next one let through ("(and 41 more like
// it since)"), and said when the last participant goes.
class ThrottledLog {
 public:
  static ThrottledLog& Get() {
    static ThrottledLog log;
    return log;
  }
  // who: the first participant's name, which every line carries ("crest:emulator").
  void Install(const std::string& who) {
    std::call_once(installed_, [&] {
      who_ = who;
      dds_set_log_sink(&ThrottledLog::Sink, this);
    });
  }
  // What was held back and not said yet.
  void Flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [key, e] : texts_) {
      if (e.held == 0) continue;
      Say(e.level, "(" + std::to_string(e.held) + " more like \"" + e.last + "\" since)");
      e.held = 0;
    }
  }

 private:
  struct Entry {
    std::chrono::steady_clock::time_point said{};
    uint64_t held = 0;
    std::string last, level;  // the last text held back, and its level
  };
  static void Sink(void* self, const dds_log_data_t* d) {
    std::string_view text(d->message, d->size);  // the log sink's has no header
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
    const char* level = (d->priority & (DDS_LC_FATAL | DDS_LC_ERROR)) ? "error" : "warning";
    static_cast<ThrottledLog*>(self)->Write(std::string(text), level);
  }
  // The text with each ":<digits>" (a port) as ":*".
  static std::string KeyOf(const std::string& text) {
    std::string key;
    for (size_t i = 0; i < text.size(); ++i) {
      key += text[i];
      if (text[i] != ':' || i + 1 >= text.size() ||
          !std::isdigit(static_cast<unsigned char>(text[i + 1])))
        continue;
      key += '*';
      while (i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1]))) ++i;
    }
    return key;
  }
  void Say(const std::string& level, const std::string& text) const {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    std::tm tm{};
    localtime_r(&t, &tm);
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() %
        1000;
    std::fprintf(stderr, "[%02d:%02d:%02d.%03d] [cyclonedds %s] %s: %s\n", tm.tm_hour, tm.tm_min,
                 tm.tm_sec, static_cast<int>(ms), who_.c_str(), level.c_str(), text.c_str());
  }
  void Write(const std::string& text, const char* level) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (texts_.size() > 512) texts_.clear();  // a bound; a storm of distinct texts starts anew
    Entry& e = texts_[KeyOf(text)];
    if (e.said != std::chrono::steady_clock::time_point{} &&
        now - e.said < std::chrono::seconds(1)) {
      ++e.held;
      e.last = text;
      e.level = level;
      return;
    }
    Say(level,
        e.held > 0 ? text + " (and " + std::to_string(e.held) + " more like it since)" : text);
    e.said = now;
    e.held = 0;
  }
  std::once_flag installed_;
  std::string who_;
  std::mutex mutex_;
  std::map<std::string, Entry> texts_;  // by KeyOf
};

}  // namespace

std::string CycloneDdsDomainConfig(const BusOptions& o) {
  in_addr probe{};
  const bool is_address = inet_pton(AF_INET, o.network.interface.c_str(), &probe) == 1;
  std::ostringstream x;
  x << "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface "
    << (is_address ? "address" : "name") << "=\"" << o.network.interface << "\"/></Interfaces>"
    << "<AllowMulticast>" << (o.network.multicast ? "true" : "false")
    << "</AllowMulticast></General>"
    << "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</"
       "MaxAutoParticipantIndex>";
  if (!o.network.peers.empty()) {
    x << "<Peers>";
    for (const std::string& p : o.network.peers) x << "<Peer address=\"" << p << "\"/>";
    x << "</Peers>";
  }
  // A writer whose unacknowledged data passes the high watermark blocks in dds_write until acks
  // bring it under the low one. crest writes from listener callbacks, which Cyclone runs on its
  // receive thread, the very thread that would process those acks: the write then times out and
  // the sample is lost. Fast DDS readers acknowledge only when a heartbeat asks, so with the
  // default 30 kB initial watermark a Cyclone writer to a Fast reader stalled after ~280 samples.
  // 10 MB is about 5 s of a 20 kHz sample stream.
  x << "</Discovery><Internal><Watermarks><WhcHigh>10MB</WhcHigh><WhcHighInit>10MB</WhcHighInit>"
    << "<WhcAdaptive>false</WhcAdaptive></Watermarks></Internal>"
    << "<Tracing>";
  // CREST_CYCLONEDDS_TRACE=FILE: Cyclone's full protocol trace into FILE (%p: the process id).
  if (const char* trace = std::getenv("CREST_CYCLONEDDS_TRACE")) {
    std::string file = trace;
    if (const auto at = file.find("%p"); at != std::string::npos)
      file.replace(at, 2, std::to_string(getpid()));
    x << "<Verbosity>finest</Verbosity><OutputFile>" << file << "</OutputFile>";
  } else {
    // Warnings and errors reach stderr by the log sink alone (ThrottledLog), at most one line per
    // distinct text a second; the trace writes nothing.
    x << "<Verbosity>none</Verbosity><OutputFile>stderr</OutputFile>";
  }
  x << "</Tracing>";
  if (o.security) {
    // The builtin plugins, from where Debian's libddsc0debian installs them.
    const security::IdentityFiles& f = *o.security;
    const std::string lib = CREST_CYCLONEDDS_SECURITY_DIR;
    auto library = [&](const char* name, const char* init, const char* fini) {
      return "<Library path=\"" + lib + "/libdds_security_" + name + ".so\" initFunction=\"" +
             init + "\" finalizeFunction=\"" + fini + "\"/>";
    };
    x << "<Security><Authentication>"
      << library("auth", "init_authentication", "finalize_authentication")
      << "<IdentityCA>file:" << f.identity_ca.string() << "</IdentityCA>"
      << "<IdentityCertificate>file:" << f.certificate.string() << "</IdentityCertificate>"
      << "<PrivateKey>file:" << f.private_key.string() << "</PrivateKey></Authentication>"
      << "<AccessControl>" << library("ac", "init_access_control", "finalize_access_control")
      << "<PermissionsCA>file:" << f.permissions_ca.string() << "</PermissionsCA>"
      << "<Governance>file:" << f.governance.string() << "</Governance>"
      << "<Permissions>file:" << f.permissions.string() << "</Permissions></AccessControl>"
      << "<Cryptographic>" << library("crypto", "init_crypto", "finalize_crypto")
      << "</Cryptographic></Security>";
  }
  x << "</Domain></CycloneDDS>";
  return x.str();
}

namespace {

class CycloneDdsBackend : public BusBackend {
 public:
  CycloneDdsBackend(const BusOptions& o, QosTable qos)
      : domain_id_(o.domain_id), qos_(std::move(qos)) {
    ThrottledLog::Get().Install(o.participant_name);
    {
      Domains& d = GetDomains();
      std::lock_guard<std::mutex> lock(d.mutex);
      auto& slot = d.domains[domain_id_];
      if (slot.second == 0) {
        const std::string config = CycloneDdsDomainConfig(o);
        slot.first = dds_create_domain(static_cast<dds_domainid_t>(domain_id_), config.c_str());
        if (slot.first < 0) {
          d.domains.erase(domain_id_);
          throw InvalidSpec("bus: Cyclone DDS could not create domain " +
                            std::to_string(domain_id_) + ": " + dds_strretcode(slot.first));
        }
      }
      ++slot.second;
    }
    dds_qos_t* pq = dds_create_qos();
    dds_qset_entity_name(pq, o.participant_name.c_str());
    dds_listener_t* pl = dds_create_listener(conflicts_.get());
    dds_lset_requested_incompatible_qos(pl, OnRequestedIncompatible);
    dds_lset_offered_incompatible_qos(pl, OnOfferedIncompatible);
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain_id_), pq, pl);
    dds_delete_listener(pl);
    dds_delete_qos(pq);
    if (participant_ < 0)
      throw InvalidSpec(std::string("bus: Cyclone DDS could not create a participant: ") +
                        dds_strretcode(participant_));
    dds_qos_t* part = dds_create_qos();
    dds_qset_partition1(part, o.partition.c_str());
    publisher_ = dds_create_publisher(participant_, part, nullptr);
    subscriber_ = dds_create_subscriber(participant_, part, nullptr);
    dds_delete_qos(part);
  }

  ~CycloneDdsBackend() override {
    dds_delete(participant_);
    Domains& d = GetDomains();
    std::lock_guard<std::mutex> lock(d.mutex);
    auto it = d.domains.find(domain_id_);
    if (it != d.domains.end() && --it->second.second == 0) {
      dds_delete(it->second.first);
      d.domains.erase(it);
    }
    if (d.domains.empty()) ThrottledLog::Get().Flush();
  }

  QosPolicy Qos(TopicClass c) const override { return qos_.at(c); }
  std::vector<QosConflict> QosConflicts() const override { return conflicts_->Conflicts(); }

  std::unique_ptr<RawWriter> CreateWriter(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_CYC_WRITER(Name)                                                                  \
  case messages::MessageType::k##Name: {                                                        \
    dds_qos_t* q = ToCyclone(spec.qos);                                                         \
    const dds_entity_t w =                                                                      \
        dds_create_writer(publisher_, Topic(&crest_msg_##Name##_desc, spec.topic), q, nullptr); \
    dds_delete_qos(q);                                                                          \
    if (w < 0)                                                                                  \
      throw InvalidSpec("bus: Cyclone DDS could not create a writer for " + spec.topic + ": " + \
                        dds_strretcode(w));                                                     \
    conflicts_->Remember(static_cast<uint64_t>(w), spec.topic);                                 \
    return std::make_unique<CycloneWriter<messages::Name, crest_msg_##Name>>(w);                \
  }
      CREST_WIRE_MESSAGES(CREST_CYC_WRITER)
#undef CREST_CYC_WRITER
    }
    return nullptr;
  }

  std::unique_ptr<RawReader> CreateReader(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_CYC_READER(Name)                                                                  \
  case messages::MessageType::k##Name: {                                                        \
    auto listener = std::make_unique<Listener>(spec.qos.deadline);                              \
    dds_listener_t* l = dds_create_listener(listener.get());                                    \
    dds_lset_data_available(l, OnDataAvailable);                                                \
    dds_lset_liveliness_changed(l, OnLiveliness);                                               \
    dds_lset_subscription_matched(l, OnMatched);                                                \
    dds_qos_t* q = ToCyclone(spec.qos);                                                         \
    const dds_entity_t r =                                                                      \
        dds_create_reader(subscriber_, Topic(&crest_msg_##Name##_desc, spec.topic), q, l);      \
    dds_delete_qos(q);                                                                          \
    dds_delete_listener(l);                                                                     \
    if (r < 0)                                                                                  \
      throw InvalidSpec("bus: Cyclone DDS could not create a reader for " + spec.topic + ": " + \
                        dds_strretcode(r));                                                     \
    conflicts_->Remember(static_cast<uint64_t>(r), spec.topic);                                 \
    return std::make_unique<CycloneReader<messages::Name, crest_msg_##Name>>(                   \
        r, std::move(listener), &crest_msg_##Name##_desc);                                      \
  }
      CREST_WIRE_MESSAGES(CREST_CYC_READER)
#undef CREST_CYC_READER
    }
    return nullptr;
  }

 private:
  dds_entity_t Topic(const dds_topic_descriptor_t* desc, const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant_, desc, name.c_str(), nullptr, nullptr);
    if (t < 0)
      throw InvalidSpec("bus: Cyclone DDS could not create topic " + name + ": " +
                        dds_strretcode(t));
    topics_[name] = t;
    return t;
  }

  int domain_id_;
  QosTable qos_;
  // Before the participant, whose listener it is the argument of; after it in destruction.
  std::unique_ptr<QosConflictLog> conflicts_ = std::make_unique<QosConflictLog>();
  dds_entity_t participant_ = 0, publisher_ = 0, subscriber_ = 0;
  std::mutex mutex_;
  std::map<std::string, dds_entity_t> topics_;
};

}  // namespace

std::unique_ptr<BusBackend> CreateCycloneDdsBackend(const BusOptions& options, QosTable qos) {
  return std::make_unique<CycloneDdsBackend>(options, std::move(qos));
}

}  // namespace crest::transport
