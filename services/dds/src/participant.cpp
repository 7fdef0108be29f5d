#include "comap/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>

#include "comap/core/paths.hpp"

namespace comap::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

std::string default_profile_path() {
  if (const char* env = std::getenv("COMAP_DDS_PROFILE"); env && *env) return env;
  // An installed comap's own (share/comap/profiles), else the source tree's.
  const auto found = find_shared_file("profiles/loopback.xml", COMAP_DEFAULT_PROFILE);
  return found.empty() ? COMAP_DEFAULT_PROFILE : found.string();
}

/// The participants discovery saw leave, heard on Fast DDS's discovery thread.
class Participant::Departures final : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    if (info.status != Status::REMOVED_PARTICIPANT && info.status != Status::DROPPED_PARTICIPANT) return;
    Prefix p;
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = info.info.m_guid.guidPrefix.value[i];
    std::lock_guard lock(mutex_);
    left_.insert(p);
  }
  bool has_left(const Prefix& p) const {
    std::lock_guard lock(mutex_);
    return left_.count(p) > 0;
  }

 private:
  mutable std::mutex mutex_;
  std::set<Prefix> left_;
};

Participant::Prefix Participant::prefix_of(const fdds::SampleInfo& info) {
  Prefix p;
  const auto& guid = info.sample_identity.writer_guid();
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = guid.guidPrefix.value[i];
  return p;
}

bool Participant::has_left(const Prefix& prefix) const { return departures_->has_left(prefix); }

namespace {

/// Loads the profile file `path` into Fast DDS once per process and returns
/// the name its participant profile has there. Fast DDS keeps the profiles of
/// a process in one registry by name, where a second file's "comap" (and its
/// transport ids) would be refused and the first file's used in its place:
/// two participants of one process with different profiles (a test's
/// stranger beside its fleet, two secure identities) would get the same. So
/// each file's names get a suffix of their own before Fast DDS reads it, and
/// none is the default.
std::string load_profile(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::string> loaded;  // canonical path -> profile name
  static int attempts = 0;  // a file Fast DDS refused may have left some of its names behind
  const std::string key = std::filesystem::weakly_canonical(path).string();
  std::lock_guard lock(mutex);
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;

  std::ifstream in(path);
  std::stringstream text;
  if (!(text << in.rdbuf())) throw Exception(ErrorCode::kIoError, "DDS profile '" + path + "': cannot read it");
  const std::string suffix = "@" + std::to_string(attempts++);
  const std::regex profile_name(std::string("profile_name\\s*=\\s*\"") + kParticipantProfile + "\"");
  std::string xml = text.str();
  if (!std::regex_search(xml, profile_name))
    throw Exception(ErrorCode::kNotFound, "DDS profile '" + path + "': defines no participant profile named '" +
                                              kParticipantProfile + "'");
  xml = std::regex_replace(xml, profile_name, std::string("profile_name=\"") + kParticipantProfile + suffix + "\"");
  // A default profile's settings are where Fast DDS starts every profile it
  // reads later: a secure file's properties would pass to every profile
  // loaded after it (a participant without security would be given the
  // first one's identity). No file is made the default.
  xml = std::regex_replace(xml, std::regex("is_default_profile\\s*=\\s*\"true\""), "is_default_profile=\"false\"");
  xml = std::regex_replace(xml, std::regex("<transport_id>\\s*([^<\\s]+)\\s*</transport_id>"),
                           "<transport_id>$1" + suffix + "</transport_id>");
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_string(xml.c_str(), xml.size()) !=
      ReturnCode_t::RETCODE_OK)
    throw Exception(ErrorCode::kParseError, "DDS profile '" + path + "': Fast DDS could not parse it");
  return loaded[key] = kParticipantProfile + suffix;
}

}  // namespace

Participant::Participant(std::uint32_t domain_id, const std::string& name, const std::string& profile_path)
    : domain_id_(domain_id), departures_(std::make_unique<Departures>()) {
  const std::string path = profile_path.empty() ? default_profile_path() : profile_path;
  if (!std::filesystem::is_regular_file(path))
    throw Exception(ErrorCode::kNotFound, "DDS profile '" + path + "': no such file");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const std::string profile = load_profile(path);
  if (domain_id > 232)  // the RTPS port formula overflows past 232
    throw Exception(ErrorCode::kInvalidArgument, "DDS domain id must be in [0, 232], got " + std::to_string(domain_id));

  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw Exception(ErrorCode::kNotFound, "DDS profile '" + path + "': defines no participant profile named '" +
                                              kParticipantProfile + "'");
  qos.name(name);
  participant_ = factory->create_participant(domain_id, qos, departures_.get(), fdds::StatusMask::none());
  if (!participant_)
    throw Exception(ErrorCode::kInternal, "cannot join DDS domain " + std::to_string(domain_id) + " with profile '" +
                                              path + "'");
  publisher();  // the default partition's, made now: a participant that cannot make them fails at its start
  subscriber();
}

namespace {

/// The entity of `made` in `partition`, made by `create(qos)` on first use:
/// a publisher or a subscriber of the participant.
template <class Entity, class Qos, class Create>
Entity* in_partition(std::map<std::string, Entity*>& made, const std::string& partition, Qos qos, Create create,
                     const char* what) {
  if (Entity* e = made[partition]) return e;
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  Entity* e = create(qos);
  if (!e) {
    made.erase(partition);
    throw Exception(ErrorCode::kInternal, std::string("cannot create a DDS ") + what + " in partition '" + partition + "'");
  }
  return made[partition] = e;
}

}  // namespace

fdds::Publisher* Participant::publisher(const std::string& partition) {
  std::lock_guard lock(partitions_mutex_);
  return in_partition(publishers_, partition, fdds::PUBLISHER_QOS_DEFAULT,
                      [&](const fdds::PublisherQos& q) { return participant_->create_publisher(q); }, "publisher");
}

fdds::Subscriber* Participant::subscriber(const std::string& partition) {
  std::lock_guard lock(partitions_mutex_);
  return in_partition(subscribers_, partition, fdds::SUBSCRIBER_QOS_DEFAULT,
                      [&](const fdds::SubscriberQos& q) { return participant_->create_subscriber(q); }, "subscriber");
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::find_or_create_topic(const std::string& name, const std::string& type_name) {
  if (auto it = topics_.find(name); it != topics_.end()) return it->second;
  fdds::Topic* topic = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (!topic) throw Exception(ErrorCode::kInternal, "cannot create topic '" + name + "' of type " + type_name);
  topics_.emplace(name, topic);
  return topic;
}

namespace {

// Writer and reader QoS carry the same three policies under the same names.
template <class Qos>
Qos with_preset(Qos qos, const EndpointQos& q) {
  qos.reliability().kind = q.best_effort ? fdds::BEST_EFFORT_RELIABILITY_QOS : fdds::RELIABLE_RELIABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  const bool state = q.durability == Durability::kState;
  qos.durability().kind = state ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().depth = q.depth > 0 ? q.depth : state ? 1 : 16;
  if (q.liveliness_lease_s > 0) {
    qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(q.liveliness_lease_s);
    // Assert well inside the lease, so that a live writer never lapses.
    qos.liveliness().announcement_period = eprosima::fastrtps::Duration_t(q.liveliness_lease_s / 4);
  }
  if (q.ownership_strength >= 0) qos.ownership().kind = fdds::EXCLUSIVE_OWNERSHIP_QOS;
  // Fast DDS keeps 10 instances per endpoint by default: a keyed topic with
  // one instance per robot would silently drop the eleventh robot.
  // (Fast DDS 2.9 takes no samples at all with LENGTH_UNLIMITED here.)
  constexpr int kMaxInstances = 1024;
  qos.resource_limits().max_instances = kMaxInstances;
  qos.resource_limits().max_samples_per_instance = qos.history().depth;
  qos.resource_limits().max_samples = kMaxInstances * qos.history().depth;
  return qos;
}

}  // namespace

fdds::DataWriterQos Participant::writer_qos(const EndpointQos& q) {
  fdds::DataWriterQos qos = with_preset(fdds::DATAWRITER_QOS_DEFAULT, q);
  if (q.ownership_strength >= 0) qos.ownership_strength().value = static_cast<std::uint32_t>(q.ownership_strength);
  return qos;
}

fdds::DataReaderQos Participant::reader_qos(const EndpointQos& q) { return with_preset(fdds::DATAREADER_QOS_DEFAULT, q); }

}  // namespace comap::dds
