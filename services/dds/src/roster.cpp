#include "comap/dds/roster.hpp"

#include <mutex>

#include "comap/dds/convert.hpp"
#include "comap/dds/topics.hpp"

namespace comap::dds {

using eprosima::fastdds::dds::SampleInfo;

namespace {

template <class H>
std::array<std::uint8_t, 16> bytes_of(const H& handle) {
  std::array<std::uint8_t, 16> b;
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = handle.value[static_cast<int>(i)];
  return b;
}

}  // namespace

class FleetRoster::WriterWatch final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0) gone(status.last_publication_handle);
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change < 0) gone(status.last_publication_handle);
  }
  std::vector<Handle> take() {
    std::lock_guard lock(mutex_);
    return std::exchange(gone_, {});
  }

 private:
  void gone(const eprosima::fastrtps::rtps::InstanceHandle_t& writer) {
    std::lock_guard lock(mutex_);
    gone_.push_back(bytes_of(writer));
  }
  std::mutex mutex_;
  std::vector<Handle> gone_;
};

FleetRoster::FleetRoster(Participant& participant)
    : watch_(std::make_unique<WriterWatch>()),
      reader_(std::make_unique<Reader<msg::RobotInfoPubSubType>>(
          participant, topics::kRobots, topics::presence(), watch_.get(),
          eprosima::fastdds::dds::StatusMask::liveliness_changed() << eprosima::fastdds::dds::StatusMask::subscription_matched())) {}

FleetRoster::~FleetRoster() { reader_.reset(); }

std::vector<FleetRoster::Event> FleetRoster::poll(Rejections* rejected) {
  std::vector<Event> events;
  auto end = [&](const RobotId& id, Event::Kind kind) {
    auto a = alive_.find(id);
    if (a == alive_.end()) return;
    events.push_back({kind, id, a->second});
    alive_.erase(a);
    writer_of_.erase(id);
  };
  auto refuse = [&](const char* why, std::string message, const SampleInfo& info) {
    if (rejected) rejected->reject(why, std::move(message), sender_of(info));
  };
  while (auto s = reader_->take_sample()) {
    const Handle h = bytes_of(s->info.instance_handle);
    const Handle writer = bytes_of(s->info.publication_handle);
    if (s->data) {
      if (auto bad = check(*s->data)) {
        refuse(bad->reason.c_str(), bad->message, s->info);
        continue;
      }
      const RobotId id(s->data->robot_id());
      if (auto w = writer_of_.find(id); w != writer_of_.end() && w->second != writer) {
        refuse(reason::kRefused, "fleet/robots '" + id.str() + "': already in the fleet, announced by another writer",
               s->info);
        events.push_back({Event::Kind::kClaimed, id, *s->data});
        continue;
      }
      id_of_[h] = id;
      writer_of_[id] = writer;
      const bool is_new = !alive_.count(id);
      alive_[id] = *s->data;
      if (is_new) events.push_back({Event::Kind::kJoined, id, *s->data});
      continue;
    }
    auto it = id_of_.find(h);
    if (it == id_of_.end()) continue;  // an instance that ended before we saw it alive
    // Only the robot's own writer ends it here; its end without a word comes through watch_.
    if (auto w = writer_of_.find(it->second); w != writer_of_.end() && w->second != writer) {
      if (s->info.instance_state == eprosima::fastdds::dds::NOT_ALIVE_DISPOSED_INSTANCE_STATE)
        refuse(reason::kRefused, "fleet/robots '" + it->second.str() + "': disposed by a writer that did not announce it",
               s->info);
      continue;
    }
    const RobotId id = it->second;
    id_of_.erase(it);
    end(id, s->info.instance_state == eprosima::fastdds::dds::NOT_ALIVE_DISPOSED_INSTANCE_STATE ? Event::Kind::kLeft
                                                                                                  : Event::Kind::kLost);
  }
  for (const Handle& writer : watch_->take()) {
    std::vector<RobotId> lost;
    for (const auto& [id, w] : writer_of_)
      if (w == writer) lost.push_back(id);
    for (const RobotId& id : lost) end(id, Event::Kind::kLost);
  }
  return events;
}

}  // namespace comap::dds
