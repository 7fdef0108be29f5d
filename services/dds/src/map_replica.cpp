#include "comap/dds/map_replica.hpp"

#include "comap/core/map_codec.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/topics.hpp"

#include <chrono>

namespace comap::dds {

namespace {
std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Result<void> MapReplica::apply(const msg::MapPatch& m) {
  if (m.version() <= version_) return {};  // had it already (a snapshot covered it)
  if (m.version() != version_ + 1) {
    gap_ = true;
    return make_error(ErrorCode::kFailedPrecondition, "map/updates: version " + std::to_string(m.version()) +
                                                   " after " + std::to_string(version_) + "; waiting for a snapshot");
  }
  auto patch = from_msg(m);
  if (!patch) return patch.error();
  if (auto ok = apply_patch(map_, *patch); !ok) return ok.error();
  version_ = m.version();
  step_ = static_cast<int>(m.step());
  episode_ = m.episode();
  return {};
}

Result<void> MapReplica::apply(const msg::MapSnapshot& m) {
  if (m.version() <= version_ && !gap_) return {};
  auto snapshot = from_msg(m);
  if (!snapshot) return snapshot.error();
  if (snapshot->geometry != map_.geometry())
    return make_error(ErrorCode::kInvalidArgument, "map/snapshot version " + std::to_string(m.version()) +
                                                       ": its grid differs from this map's");
  auto map = decode_snapshot(*snapshot);
  if (!map) return map.error();
  map_ = std::move(*map);
  version_ = m.version();
  step_ = static_cast<int>(m.step());
  episode_ = m.episode();
  gap_ = false;
  return {};
}

MapFollower::MapFollower(Participant& p, const std::string& name, const GridGeometry& geometry, std::uint32_t episode)
    : name_(name),
      episode_(episode),
      replica_(geometry),
      patches_(std::make_unique<Reader<msg::MapPatchPubSubType>>(p, topics::kMapUpdates, topics::map_updates())),
      snapshots_(std::make_unique<Reader<msg::MapSnapshotPubSubType>>(p, topics::kMapSnapshot, topics::map_snapshot())),
      resync_(std::make_unique<Writer<msg::MapResyncRequestPubSubType>>(p, topics::kMapResync, topics::stream())) {}

MapFollower::~MapFollower() = default;

void MapFollower::expect(int step) {
  if (step <= expected_step_) return;
  expected_step_ = step;
  expected_since_ms_ = now_ms();
}

void MapFollower::poll(Rejections& rejected) {
  // A snapshot replaces the copy when it is newer or fills a gap (apply()
  // looks at the version before decoding anything). Another episode's map
  // is not refused: a newer one's may come before its sim/episode sample.
  while (auto s = take_checked(*snapshots_, rejected))
    if (s->episode() == episode_)
      if (auto ok = replica_.apply(*s); !ok) rejected.reject(reason::kBadMap, ok.error().message);
  while (auto p = take_checked(*patches_, rejected)) {
    if (p->episode() != episode_) continue;
    if (auto ok = replica_.apply(*p); !ok && !replica_.waiting_for_snapshot())
      rejected.reject(reason::kBadMap, ok.error().message);
  }
  // A copy with nothing in it asks as well: it may have joined after the
  // first patch and the snapshot went by (the mapping answers once it has a
  // map). So does one whose expected step is overdue.
  const std::int64_t now = now_ms();
  const bool overdue = replica_.step() < expected_step_ && now - expected_since_ms_ >= 500;
  if (replica_.waiting_for_snapshot() || replica_.version() == 0 || overdue) {
    if (now - last_request_ms_ >= 500) {
      msg::MapResyncRequest r;
      r.requester(name_);
      r.have_version(replica_.version());
      resync_->write(r);
      last_request_ms_ = now;
    }
  }
}

}  // namespace comap::dds
