#include "comap/dds/roster.hpp"

#include <mutex>

#include "comap/dds/convert.hpp"
#include "comap/dds/topics.hpp"

namespace comap::dds {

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

std::vector<FleetRoster::Event> FleetRoster::poll(std::vector<std::string>* refused) {
  std::vector<Event> events;
  auto end = [&](const RobotId& id, Event::Kind kind) {
    auto a = alive_.find(id);
    if (a == alive_.end()) return;
    events.push_back({kind, id, a->second});
    alive_.erase(a);
    writer_of_.erase(id);
  };
  while (auto s = reader_->take_sample()) {
    const Handle h = bytes_of(s->info.instance_handle);
    if (s->data) {
      auto id = robot_id_from_msg(s->data->robot_id(), "fleet/robots");
      if (!id) {
        if (refused) refused->push_back(id.error().message);
        continue;
      }
      id_of_[h] = *id;
      writer_of_[*id] = bytes_of(s->info.publication_handle);
      const bool is_new = !alive_.count(*id);
      alive_[*id] = *s->data;
      if (is_new) events.push_back({Event::Kind::kJoined, *id, *s->data});
      continue;
    }
    auto it = id_of_.find(h);
    if (it == id_of_.end()) continue;  // an instance that ended before we saw it alive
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
