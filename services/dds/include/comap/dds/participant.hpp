#pragma once
// A DDS domain participant on a comap profile, with typed writers and readers.
//
// Every comap process talks DDS through these: the participant is created
// from a Fast DDS XML profile (by default deploy/profiles/loopback.xml, which
// keeps every byte on 127.0.0.1), topics and types are registered once, and
// QoS comes from a few named presets matching DESIGN.md section 4.

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "comap/core/result.hpp"

namespace comap::dds {

/// The profile file used when none is given: $COMAP_DDS_PROFILE, else the
/// loopback profile installed beside the program (share/comap/profiles),
/// else the source tree's.
std::string default_profile_path();

/// The participant profile name every comap profile file defines.
inline constexpr const char* kParticipantProfile = "comap";

/// QoS presets (DESIGN.md section 4).
enum class Durability {
  kState,   ///< reliable, transient local, keep last 1 per instance: late joiners get the latest
  kStream,  ///< reliable, volatile, keep last `depth`: steady data every step
};

struct EndpointQos {
  Durability durability{Durability::kStream};
  int depth{0};  ///< samples kept per instance; 0: the preset's (1 for kState, 16 for kStream)
  /// Best effort instead of reliable (real-time sensor streams, where the
  /// next frame is worth more than a resent one). Readers and writers must agree.
  bool best_effort{false};
  /// Automatic liveliness with this lease in seconds (0: infinite). A
  /// reader's instances from a writer that stops asserting it lose liveliness
  /// once it expires: that is how a crashed robot or service is noticed.
  double liveliness_lease_s{0};
  /// Exclusive ownership with this strength (writers) or exclusive ownership
  /// at all (readers, any value >= 0): a reader follows only the strongest
  /// live writer of each instance. -1: shared.
  int ownership_strength{-1};
  /// The DDS partition of the endpoint's publisher or subscriber (empty: the
  /// default one). A reader's may be a pattern ("robot/*"). Per-robot topics
  /// keep each robot's samples in a partition of its own (topics.hpp), which
  /// DDS Security can grant to that robot alone.
  std::string partition{};
};

/// A fastddsgen type whose key computation cannot throw. The generated
/// getKey serializes the key into a buffer sized for 255-character strings
/// and throws past it, on whatever thread Fast DDS calls it from (a writer's
/// write, or a reader given a sample without a key hash by another vendor):
/// one over-long robot id ended the simulator. Such a key is refused instead.
template <class PubSub>
class KeySafe final : public PubSub {
 public:
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override {
    try {
      return PubSub::getKey(data, handle, force_md5);
    } catch (...) {
      return false;
    }
  }
};

class Participant final {
 public:
  /// Loads `profile_path` (empty: default_profile_path()) and joins `domain_id`.
  /// Throws comap::Exception naming the file or the domain when either fails;
  /// a missing profile is an error, never a silent fall back to all interfaces.
  Participant(std::uint32_t domain_id, const std::string& name, const std::string& profile_path = "");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// A participant's identity on the domain: its GUID prefix.
  using Prefix = std::array<std::uint8_t, 12>;
  static Prefix prefix_of(const eprosima::fastdds::dds::SampleInfo& info);
  /// True once discovery saw `prefix` leave the domain (removed, or dropped
  /// when its lease lapsed: a killed process).
  bool has_left(const Prefix& prefix) const;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  /// The participant's publisher and subscriber in `partition` (empty: the
  /// default partition), made on first use.
  eprosima::fastdds::dds::Publisher* publisher(const std::string& partition = "");
  eprosima::fastdds::dds::Subscriber* subscriber(const std::string& partition = "");
  std::uint32_t domain_id() const { return domain_id_; }

  /// The topic `name` of type PubSub, registering the type on first use.
  template <class PubSub>
  eprosima::fastdds::dds::Topic* topic(const std::string& name) {
    eprosima::fastdds::dds::TypeSupport type(new KeySafe<PubSub>());
    type.register_type(participant_);  // registering an already known type is a no-op
    return find_or_create_topic(name, type.get_type_name());
  }

  static eprosima::fastdds::dds::DataWriterQos writer_qos(const EndpointQos& qos);
  static eprosima::fastdds::dds::DataReaderQos reader_qos(const EndpointQos& qos);

 private:
  eprosima::fastdds::dds::Topic* find_or_create_topic(const std::string& name, const std::string& type_name);

  class Departures;

  std::uint32_t domain_id_;
  std::unique_ptr<Departures> departures_;  // before participant_: it outlives the participant's threads
  eprosima::fastdds::dds::DomainParticipant* participant_{nullptr};
  std::mutex partitions_mutex_;  // guards the two maps: endpoints may be made on any thread
  std::map<std::string, eprosima::fastdds::dds::Publisher*> publishers_;    // by partition
  std::map<std::string, eprosima::fastdds::dds::Subscriber*> subscribers_;  // by partition
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// A typed DataWriter. PubSub is a fastddsgen PubSubType.
template <class PubSub>
class Writer final {
 public:
  using Message = typename PubSub::type;

  Writer(Participant& participant, const std::string& topic_name, const EndpointQos& qos = {})
      : publisher_(participant.publisher(qos.partition)) {
    writer_ = publisher_->create_datawriter(participant.topic<PubSub>(topic_name), Participant::writer_qos(qos));
    if (!writer_) throw Exception(ErrorCode::kInternal, "cannot create a writer on topic '" + topic_name +
                                            "' (with DDS Security on: do this participant's permissions grant it?)");
  }
  ~Writer() { publisher_->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// False, and nothing sent, when the sample's key cannot be computed (a
  /// key string past fastddsgen's 255-character bound): Fast DDS would send
  /// it without an instance, and a reader in the same process asserts on it.
  bool write(const Message& m) {
    if (key_.m_isGetKeyDefined) {
      eprosima::fastrtps::rtps::InstanceHandle_t handle;
      if (!key_.getKey(const_cast<Message*>(&m), &handle)) return false;
    }
    return writer_->write(const_cast<Message*>(&m));
  }
  /// Disposes the instance with m's key (for keyed types: the thing is gone).
  bool dispose(const Message& m) {
    eprosima::fastrtps::rtps::InstanceHandle_t handle;
    if (!key_.getKey(const_cast<Message*>(&m), &handle)) return false;
    return writer_->dispose(const_cast<Message*>(&m), eprosima::fastrtps::rtps::InstanceHandle_t{}) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  int matched_readers() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  /// Polls until at least `count` readers match; false on timeout.
  bool wait_for_readers(int count, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (matched_readers() < count) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  /// Blocks until every matched reliable reader acknowledged every sample.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return writer_->wait_for_acknowledgments(to_duration(timeout)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

 private:
  static eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds d) {
    return eprosima::fastrtps::Duration_t(static_cast<double>(d.count()) / 1000.0);
  }

  eprosima::fastdds::dds::Publisher* publisher_;
  eprosima::fastdds::dds::DataWriter* writer_{nullptr};
  KeySafe<PubSub> key_;  // computes the key of a sample before it is written
};

/// A typed DataReader, read from the caller's own thread (no listener callbacks).
template <class PubSub>
class Reader final {
 public:
  using Message = typename PubSub::type;

  /// `listener` (optional, outliving the reader) hears the statuses in
  /// `listener_mask` on Fast DDS's threads; data stays with take() and Waiter.
  Reader(Participant& participant, const std::string& topic_name, const EndpointQos& qos = {},
         eprosima::fastdds::dds::DataReaderListener* listener = nullptr,
         eprosima::fastdds::dds::StatusMask listener_mask = eprosima::fastdds::dds::StatusMask::none())
      : subscriber_(participant.subscriber(qos.partition)) {
    reader_ = subscriber_->create_datareader(participant.topic<PubSub>(topic_name), Participant::reader_qos(qos),
                                             listener, listener_mask);
    if (!reader_) throw Exception(ErrorCode::kInternal, "cannot create a reader on topic '" + topic_name +
                                            "' (with DDS Security on: do this participant's permissions grant it?)");
  }
  ~Reader() { subscriber_->delete_datareader(reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the next valid sample, if any (disposals and unregistrations are skipped).
  std::optional<Message> take() {
    Message m;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) return m;
    return std::nullopt;
  }
  /// Waits up to `timeout` for a sample and takes it.
  std::optional<Message> take(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (auto m = take()) return m;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(static_cast<double>(left.count()) / 1000.0));
    }
  }

  /// The next sample with its info, valid data or not (a disposal or a lost
  /// writer shows as info.instance_state; data is empty then). Fast DDS 2.9
  /// has no get_key_value: keep your own map from info.instance_handle.
  struct Sample {
    std::optional<Message> data;
    eprosima::fastdds::dds::SampleInfo info;
  };
  std::optional<Sample> take_sample() {
    Sample s;
    Message m;
    if (reader_->take_next_sample(&m, &s.info) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      return std::nullopt;
    if (s.info.valid_data) s.data = std::move(m);
    return s;
  }

  /// Waits up to `timeout` until a sample may be there.
  void wait(std::chrono::milliseconds timeout) {
    reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(static_cast<double>(timeout.count()) / 1000.0));
  }

  /// Triggers when data is available (see Waiter).
  eprosima::fastdds::dds::StatusCondition& data_condition() {
    auto& c = reader_->get_statuscondition();
    c.set_enabled_statuses(eprosima::fastdds::dds::StatusMask::data_available());
    return c;
  }

  int matched_writers() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

 private:
  eprosima::fastdds::dds::Subscriber* subscriber_;
  eprosima::fastdds::dds::DataReader* reader_{nullptr};
};

/// Waits until any of several readers has data: a service whose step needs
/// messages from several topics sleeps until the next one comes, whichever
/// it is, instead of polling.
class Waiter final {
 public:
  template <class PubSub>
  void add(Reader<PubSub>& reader) {
    waitset_.attach_condition(reader.data_condition());
  }
  void wait(std::chrono::milliseconds timeout) {
    eprosima::fastdds::dds::ConditionSeq active;
    waitset_.wait(active, eprosima::fastrtps::Duration_t(static_cast<double>(timeout.count()) / 1000.0));
  }

 private:
  eprosima::fastdds::dds::WaitSet waitset_;
};

}  // namespace comap::dds
