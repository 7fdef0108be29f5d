#include "comap/dds/map_replica.hpp"

#include "comap/core/map_codec.hpp"
#include "comap/dds/convert.hpp"

namespace comap::dds {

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

}  // namespace comap::dds
