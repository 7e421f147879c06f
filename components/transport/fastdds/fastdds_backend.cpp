#include "transport/fastdds/fastdds_backend.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <mutex>
#include <set>
#include <type_traits>

#include "common/errors.hpp"
#include "crestPubSubTypes.h"
#include "transport/bus.hpp"
#include "transport/wire_fields.hpp"

namespace crest::transport {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

// Field-by-field conversion between the plain structs and fastddsgen's classes, with compile-time
// checks that the IDL and messages.hpp agree on every field's type and array size.
#define CREST_FAST_OUT(name)                                                                 \
  static_assert(                                                                             \
      std::is_same_v<std::decay_t<decltype(out.name())>, wire::WireType<decltype(in.name)>>, \
      #name);                                                                                \
  out.name(wire::WireValue(in.name));
#define CREST_FAST_IN(name) wire::FromWireValue(in.name(), out.name);
#define CREST_FAST_CONVERSION(Name)                                                 \
  [[maybe_unused]] void ToWire(const messages::Name& in, crest::msg::Name& out) {   \
    CREST_WIRE_FIELDS_##Name(CREST_FAST_OUT)                                        \
  }                                                                                 \
  [[maybe_unused]] void FromWire(const crest::msg::Name& in, messages::Name& out) { \
    CREST_WIRE_FIELDS_##Name(CREST_FAST_IN)                                         \
  }
CREST_WIRE_MESSAGES(CREST_FAST_CONVERSION)
#undef CREST_FAST_CONVERSION
#undef CREST_FAST_OUT
#undef CREST_FAST_IN

std::optional<std::chrono::nanoseconds> ToDuration(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return std::nullopt;
  return std::chrono::seconds(d.seconds) + std::chrono::nanoseconds(d.nanosec);
}

template <typename Q>
QosPolicy ToPolicy(const Q& q) {
  QosPolicy p;
  p.reliable = q.reliability().kind == dds::RELIABLE_RELIABILITY_QOS;
  p.keep_all = q.history().kind == dds::KEEP_ALL_HISTORY_QOS;
  p.depth = p.keep_all ? 1 : q.history().depth;
  p.max_samples = p.keep_all ? q.resource_limits().max_samples : -1;
  p.transient_local = q.durability().kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  p.deadline = ToDuration(q.deadline().period);
  p.liveliness_lease = ToDuration(q.liveliness().lease_duration);
  return p;
}

// The IPv4 address of an interface name ("lo") or address on this host.
std::string InterfaceAddress(const std::string& interface) {
  if (const auto address = LocalInterfaceAddress(interface)) return *address;
  throw InvalidSpec("bus.network.interface = " + LocalInterfaceProblem(interface));
}

class Listener : public dds::DataReaderListener {
 public:
  Listener(std::optional<std::chrono::nanoseconds> period, QosConflictLog* conflicts)
      : deadline(period), conflicts_(conflicts) {}
  void on_requested_incompatible_qos(dds::DataReader* r,
                                     const dds::RequestedIncompatibleQosStatus& s) override {
    conflicts_->Add(reinterpret_cast<uint64_t>(r), true, s.last_policy_id,
                    static_cast<uint64_t>(s.total_count));
  }
  void on_data_available(dds::DataReader*) override {
    {
      std::lock_guard<std::mutex> lock(mutex);
      ++arrivals;
      deadline.Arrived(DeadlineWatch::Clock::now());
    }
    cv.notify_one();
    // Under its own lock, so that removing the callback waits for a running one; no copy, no
    // allocation per sample on the receive thread.
    std::lock_guard<std::mutex> lock(callback_mutex);
    if (callback) callback();
  }
  void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
    if (s.not_alive_count_change > 0)
      liveliness_lost += static_cast<uint64_t>(s.not_alive_count_change);
  }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    matched = s.current_count;
  }

  std::mutex mutex;
  std::condition_variable cv;
  uint64_t arrivals = 0;
  DeadlineWatch deadline;     // under mutex
  std::mutex callback_mutex;  // held while the callback runs
  std::function<void()> callback;
  std::atomic<uint64_t> liveliness_lost{0};
  std::atomic<int> matched{0};

 private:
  QosConflictLog* conflicts_;
};

// One for every writer of a participant: what it offers that a reader does not accept.
class WriterListener : public dds::DataWriterListener {
 public:
  explicit WriterListener(QosConflictLog* conflicts) : conflicts_(conflicts) {}
  void on_offered_incompatible_qos(dds::DataWriter* w,
                                   const dds::OfferedIncompatibleQosStatus& s) override {
    conflicts_->Add(reinterpret_cast<uint64_t>(w), false, s.last_policy_id,
                    static_cast<uint64_t>(s.total_count));
  }

 private:
  QosConflictLog* conflicts_;
};

template <typename Plain, typename Wire>
class FastWriter : public RawWriter {
 public:
  FastWriter(dds::Publisher* publisher, dds::DataWriter* writer)
      : publisher_(publisher), writer_(writer) {}
  ~FastWriter() override { publisher_->delete_datawriter(writer_); }
  bool Write(const void* message) noexcept override {
    ToWire(*static_cast<const Plain*>(message), wire_);
    return writer_->write(&wire_);
  }
  int matched_readers() const noexcept override {
    dds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  bool Acknowledged() const noexcept override {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0)) ==
           ReturnCode_t::RETCODE_OK;
  }

 private:
  dds::Publisher* publisher_;
  dds::DataWriter* writer_;
  Wire wire_;
};

template <typename Plain, typename Wire>
class FastReader : public RawReader {
 public:
  FastReader(dds::Subscriber* subscriber, dds::DataReader* reader,
             std::unique_ptr<Listener> listener)
      : subscriber_(subscriber), reader_(reader), listener_(std::move(listener)) {}
  // The reader goes first: its listener must outlive it.
  ~FastReader() override { subscriber_->delete_datareader(reader_); }
  bool TakeNext(void* message, uint64_t* writer) noexcept override {
    dds::SampleInfo info;
    while (reader_->take_next_sample(&wire_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // dispose or unregister notices carry no data
      // The writer's GUID (16 bytes) to one number: FNV-1a.
      uint64_t h = 14695981039346656037ull;
      for (int i = 0; i < 16; ++i) h = (h ^ info.publication_handle.value[i]) * 1099511628211ull;
      *writer = h;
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
    // Only the listener's own state: Fast DDS calls the listener with the reader's mutex held, so
    // asking the reader anything here (get_unread_count) under the listener's mutex deadlocks.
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
  dds::Subscriber* subscriber_;
  dds::DataReader* reader_;
  std::unique_ptr<Listener> listener_;
  Wire wire_;
};

class FastDdsBackend : public BusBackend {
 public:
  explicit FastDdsBackend(const BusOptions& o) : options_(o) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    const std::filesystem::path qos_file = o.qos_dir / "fastdds.xml";
    LoadProfiles(qos_file);

    dds::DomainParticipantQos pqos = dds::PARTICIPANT_QOS_DEFAULT;
    pqos.name(o.participant_name);
    pqos.transport().use_builtin_transports = false;
    const std::string address = InterfaceAddress(o.network.interface);
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back(address);
    udp->maxInitialPeersRange = 32;  // enough participants per host for mixed-vendor deployments
    pqos.transport().user_transports.push_back(udp);
    if (o.network.shared_memory) {
      pqos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    }
    auto& builtin = pqos.wire_protocol().builtin;
    // Start-up on one host: the default 5 announcements 100 ms apart, then one every 3 s, left
    // processes started a little later waiting seconds to discover each other.
    builtin.discovery_config.initial_announcements.count = 20;
    builtin.discovery_config.initial_announcements.period =
        eprosima::fastrtps::Duration_t(0, 100000000);
    builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(1, 0);
    for (const std::string& peer : o.network.peers) {
      Locator_t locator;
      if (!IPLocator::setIPv4(locator, peer))
        throw InvalidSpec("bus.network.peers: '" + peer + "' is not an IPv4 address");
      locator.port = 0;  // well-known ports of every participant id up to maxInitialPeersRange
      builtin.initialPeersList.push_back(locator);
    }
    if (!o.network.multicast) {
      // Explicit unicast metatraffic locators: no multicast discovery at all.
      Locator_t meta;
      IPLocator::setIPv4(meta, address);
      meta.port = 0;
      builtin.metatrafficUnicastLocatorList.push_back(meta);
      pqos.wire_protocol().default_unicast_locator_list.push_back(meta);
    }
    if (o.security) {
      // The builtin plugins, as participant properties (files as file:// URIs).
      const security::IdentityFiles& f = *o.security;
      auto& props = pqos.properties().properties();
      const auto uri = [](const std::filesystem::path& p) {
        return "file://" + std::filesystem::absolute(p).string();
      };
      props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
      props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.identity_ca));
      props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.certificate));
      props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key));
      props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
      props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                         uri(f.permissions_ca));
      props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance));
      props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions",
                         uri(f.permissions));
      props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    }
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(o.domain_id), pqos);
    if (!participant_)
      throw InvalidSpec("bus: Fast DDS could not create a participant on domain " +
                        std::to_string(o.domain_id) +
                        (o.security ? " with DDS-Security (its files were checked: see Fast DDS's "
                                      "log above)"
                                    : ""));

    dds::PublisherQos pub = dds::PUBLISHER_QOS_DEFAULT;
    pub.partition().push_back(o.partition.c_str());
    publisher_ = participant_->create_publisher(pub);
    dds::SubscriberQos sub = dds::SUBSCRIBER_QOS_DEFAULT;
    sub.partition().push_back(o.partition.c_str());
    subscriber_ = participant_->create_subscriber(sub);
    if (!publisher_ || !subscriber_)
      throw InvalidSpec("bus: Fast DDS could not create a publisher or subscriber");

    for (TopicClass c : {TopicClass::kSamples, TopicClass::kConfiguration, TopicClass::kTelemetry,
                         TopicClass::kHealth}) {
      const std::string profile = ProfileName(c, o.mode);
      dds::DataWriterQos w;
      dds::DataReaderQos r;
      if (publisher_->get_datawriter_qos_from_profile(profile, w) != ReturnCode_t::RETCODE_OK ||
          subscriber_->get_datareader_qos_from_profile(profile, r) != ReturnCode_t::RETCODE_OK) {
        throw InvalidSpec(qos_file.string() + ": missing data_writer or data_reader profile '" +
                          profile + "'");
      }
      // Realtime samples (best effort, keep last 1) between Fast DDS participants on one host go
      // by data-sharing (the reader takes from the writer's shared-memory history: no copy through
      // a transport), when shared memory is on and the participant is unsecured (Fast DDS does not
      // protect a data-sharing segment). Not lockstep's reliable, bounded KEEP_ALL samples: with
      // data-sharing Fast DDS 2.9 stalled the five-process lockstep loop at its first sample. A
      // one-hop ping-pong here, when it came: 21.7 us median against 29.5-37.0 without it (raw UDP
      // 9.3 in the same runs; 16.4 us since no entity has a DDS deadline). Everything else, and
      // every peer off the host or of the other vendor, goes by the transports; with UDP only
      // data-sharing stays off (else Fast DDS 2.9 sends every sample twice, ../DDS-NOTES.md).
      if (c == TopicClass::kSamples && o.mode == Mode::kRealtime && o.network.shared_memory &&
          !o.security) {
        w.data_sharing().automatic();
        r.data_sharing().automatic();
      } else {
        w.data_sharing().off();
        r.data_sharing().off();
      }
      if (!(ToPolicy(w) == ToPolicy(r))) {
        throw InvalidSpec(qos_file.string() + ": profile " + profile + ": data_writer (" +
                          ToPolicy(w).Describe() + ") and data_reader (" + ToPolicy(r).Describe() +
                          ") differ; crest uses one QoS per class");
      }
      policy_[c] = ToPolicy(w);
      if (c == TopicClass::kSamples && o.mode == Mode::kRealtime)
        policy_[c].deadline = RealtimeSamplesDeadline(o);
      // The deadline is crest's own watchdog (DeadlineWatch), not the entities' QoS.
      w.deadline().period = eprosima::fastrtps::c_TimeInfinite;
      r.deadline().period = eprosima::fastrtps::c_TimeInfinite;
      writer_qos_[c] = w;
      reader_qos_[c] = r;
    }
  }

  ~FastDdsBackend() override {
    if (participant_) {
      participant_->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }
  }

  QosPolicy Qos(TopicClass c) const override { return policy_.at(c); }
  std::vector<QosConflict> QosConflicts() const override { return conflicts_->Conflicts(); }

  std::unique_ptr<RawWriter> CreateWriter(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_FAST_WRITER(Name)                                                                   \
  case messages::MessageType::k##Name: {                                                          \
    dds::Topic* topic = GetTopic<crest::msg::Name##PubSubType>(spec.topic);                       \
    dds::DataWriter* w =                                                                          \
        publisher_->create_datawriter(topic, writer_qos_.at(spec.topic_class), &writer_listener_, \
                                      dds::StatusMask::offered_incompatible_qos());               \
    if (!w) throw InvalidSpec("bus: Fast DDS could not create a writer for " + spec.topic);       \
    conflicts_->Remember(reinterpret_cast<uint64_t>(w), spec.topic);                              \
    return std::make_unique<FastWriter<messages::Name, crest::msg::Name>>(publisher_, w);         \
  }
      CREST_WIRE_MESSAGES(CREST_FAST_WRITER)
#undef CREST_FAST_WRITER
    }
    return nullptr;
  }

  std::unique_ptr<RawReader> CreateReader(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_FAST_READER(Name)                                                                  \
  case messages::MessageType::k##Name: {                                                         \
    dds::Topic* topic = GetTopic<crest::msg::Name##PubSubType>(spec.topic);                      \
    auto listener = std::make_unique<Listener>(spec.qos.deadline, conflicts_.get());             \
    dds::DataReader* r = subscriber_->create_datareader(topic, reader_qos_.at(spec.topic_class), \
                                                        listener.get(), dds::StatusMask::all()); \
    if (!r) throw InvalidSpec("bus: Fast DDS could not create a reader for " + spec.topic);      \
    conflicts_->Remember(reinterpret_cast<uint64_t>(r), spec.topic);                             \
    return std::make_unique<FastReader<messages::Name, crest::msg::Name>>(subscriber_, r,        \
                                                                          std::move(listener));  \
  }
      CREST_WIRE_MESSAGES(CREST_FAST_READER)
#undef CREST_FAST_READER
    }
    return nullptr;
  }

 private:
  static void LoadProfiles(const std::filesystem::path& file) {
    static std::mutex mutex;
    static std::set<std::string> loaded;
    std::lock_guard<std::mutex> lock(mutex);
    if (loaded.count(file.string())) return;
    if (!std::filesystem::exists(file)) throw InvalidSpec(file.string() + ": QoS file not found");
    if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file.string()) !=
        ReturnCode_t::RETCODE_OK) {
      throw InvalidSpec(file.string() + ": Fast DDS rejected the profile file (see its log above)");
    }
    loaded.insert(file.string());
  }

  template <typename PubSubType>
  dds::Topic* GetTopic(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    dds::TypeSupport type(new PubSubType());
    type.register_type(participant_);
    dds::Topic* topic =
        participant_->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (!topic)
      throw InvalidSpec("bus: Fast DDS could not create topic " + name + " of type " +
                        type.get_type_name());
    topics_[name] = topic;
    return topic;
  }

  BusOptions options_;
  // The listeners' state (the participant is deleted in the destructor's body, before these).
  std::unique_ptr<QosConflictLog> conflicts_ = std::make_unique<QosConflictLog>();
  WriterListener writer_listener_{conflicts_.get()};
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, dds::Topic*> topics_;
  std::map<TopicClass, QosPolicy> policy_;  // as the profile says, the deadline included
  std::map<TopicClass, dds::DataWriterQos> writer_qos_;
  std::map<TopicClass, dds::DataReaderQos> reader_qos_;
};

}  // namespace

std::unique_ptr<BusBackend> CreateFastDdsBackend(const BusOptions& options) {
  return std::make_unique<FastDdsBackend>(options);
}

}  // namespace crest::transport
