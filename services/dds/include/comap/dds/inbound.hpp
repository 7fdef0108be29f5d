#pragma once
// What a service reads from DDS enters through here, checked once: every
// string's length, every robot id (the rule of core/ids.hpp), every enum,
// count, size and number of every message type a service reads. A message
// that fails is dropped whole, counted under a short reason and logged (the
// first of each sender and reason at once, later ones as a count at most
// every 10 s), so that whatever a stranger on the domain sends, a service
// keeps serving and its log stays readable.
//
// What these checks cannot know (the episode a service is in, the robots of
// the fleet, which participant is the simulator) the services check next to
// them, with the same Rejections and the same reasons; see docs/inputs.md.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "comap/dds/participant.hpp"
#include "comap/msg/fleet.h"
#include "comap/msg/health.h"
#include "comap/msg/map.h"
#include "comap/msg/plan.h"
#include "comap/msg/sensor.h"
#include "comap/msg/sim.h"
#include "comap/msg/train.h"

namespace comap::dds {

/// Why an inbound message was dropped: short, stable codes, counted per
/// service on services/health.
namespace reason {
inline constexpr const char* kBadId = "bad_id";              ///< a robot id that breaks the id rule
inline constexpr const char* kTooLong = "too_long";          ///< a string or a sequence past its bound
inline constexpr const char* kNotFinite = "not_finite";      ///< a NaN or an infinite number
inline constexpr const char* kOutOfRange = "out_of_range";   ///< a number outside what it may be
inline constexpr const char* kBadEnum = "bad_enum";          ///< an enum value the IDL does not define
inline constexpr const char* kBadSize = "bad_size";          ///< an array whose size does not fit its header
inline constexpr const char* kBadMap = "bad_map";            ///< a map patch or snapshot that does not apply
inline constexpr const char* kStale = "stale";               ///< an episode or a step that is over
inline constexpr const char* kFuture = "future";             ///< an episode or a step that cannot have come yet
inline constexpr const char* kUnknownRobot = "unknown_robot";  ///< a robot that is not in the fleet
inline constexpr const char* kForeign = "foreign_sender";    ///< not from the participant this service follows
inline constexpr const char* kRefused = "refused";           ///< a well-formed request that cannot be granted
inline constexpr const char* kFailed = "failed";             ///< handling it threw or failed in a library
}  // namespace reason

/// The bound of every free-text field (scene names, reasons, request ids, ...).
inline constexpr std::size_t kMaxTextLength = 256;
/// The most robots one message may list (the readers keep 1024 instances).
inline constexpr std::size_t kMaxFleetSize = 1024;
/// The largest model file train/policy may carry (the actor's is about 1 MB).
inline constexpr std::size_t kMaxPolicyBytes = 64u << 20;
/// The most episodes a round may list (training.environments' bound), and
/// the largest config text it may carry.
inline constexpr std::size_t kMaxRoundTasks = 256;
inline constexpr std::size_t kMaxConfigText = 64u << 10;
/// The largest episode train/experience may carry (a long one deflates to a few MB).
inline constexpr std::size_t kMaxExperienceBytes = 64u << 20;

struct Rejection {
  std::string reason;   ///< one of reason::k*
  std::string message;  ///< names the topic, the sender's claimed robot or request, the field and the value
};

/// nullopt: well formed. Each names its topic in the message.
std::optional<Rejection> check(const msg::DepthFrame& m);
std::optional<Rejection> check(const msg::RobotPose& m);
std::optional<Rejection> check(const msg::SimTick& m);
std::optional<Rejection> check(const msg::EpisodeStatus& m);
std::optional<Rejection> check(const msg::ActionCommand& m);
std::optional<Rejection> check(const msg::PlannerStatus& m);
std::optional<Rejection> check(const msg::GoalAssignment& m);
std::optional<Rejection> check(const msg::MapPatch& m);
std::optional<Rejection> check(const msg::MapSnapshot& m);
std::optional<Rejection> check(const msg::MapResyncRequest& m);
std::optional<Rejection> check(const msg::RobotInfo& m);
std::optional<Rejection> check(const msg::SpawnRequest& m);
std::optional<Rejection> check(const msg::RemoveRequest& m);
std::optional<Rejection> check(const msg::FleetReply& m);
std::optional<Rejection> check(const msg::ServiceHealth& m);
std::optional<Rejection> check(const msg::PolicyUpdate& m);
std::optional<Rejection> check(const msg::TrainingRound& m);
std::optional<Rejection> check(const msg::ExperienceBatch& m);
std::optional<Rejection> check(const msg::RolloutWorkerStatus& m);
std::optional<Rejection> check(const msg::TrainingStatus& m);

/// A string for logs that cannot flood them: at most 40 characters, unprintable bytes as '?'.
std::string shown(const std::string& text);

/// The participant a sample came from, as a short hex string (for logs).
std::string sender_of(const eprosima::fastdds::dds::SampleInfo& info);

/// Counts and logs dropped messages.
class Rejections final {
 public:
  void reject(const Rejection& r, const std::string& sender = "");
  void reject(const char* reason, std::string message, const std::string& sender = "") {
    reject(Rejection{reason, std::move(message)}, sender);
  }
  std::uint64_t count() const { return count_; }
  std::uint64_t count(const std::string& reason) const;
  const std::map<std::string, std::uint64_t>& by_reason() const { return by_reason_; }

 private:
  struct Seen {
    std::uint64_t since_log{0};
    std::int64_t logged_ms{0};
  };
  std::uint64_t count_{0};
  std::map<std::string, std::uint64_t> by_reason_;
  std::map<std::pair<std::string, std::string>, Seen> seen_;  // (sender, reason)
};

/// Takes the next well-formed sample with its info (for the caller's own
/// checks: who sent it), dropping (and counting) the others.
template <class PubSub>
std::optional<typename Reader<PubSub>::Sample> take_checked_sample(Reader<PubSub>& reader, Rejections& rejected) {
  while (auto s = reader.take_sample()) {
    if (!s->data) continue;  // a disposal or an unregistration: no data to check
    if (auto bad = check(*s->data)) {
      rejected.reject(*bad, sender_of(s->info));
      continue;
    }
    return s;
  }
  return std::nullopt;
}

/// As take_checked_sample, the message alone.
template <class PubSub>
std::optional<typename PubSub::type> take_checked(Reader<PubSub>& reader, Rejections& rejected) {
  if (auto s = take_checked_sample(reader, rejected)) return std::move(s->data);
  return std::nullopt;
}

/// The participant a service takes a role's samples from (the simulator's
/// clock, episode, frames and poses; the planner's actions and status): the
/// first one heard, for as long as it stays on the domain; then whichever
/// is heard next (a restarted simulator or planner). Anyone else's samples
/// of that role are foreign: on a domain without DDS Security nothing else
/// tells a forged tick from the simulator's own.
class Authority final {
 public:
  Authority(Participant& participant, std::string role) : participant_(participant), role_(std::move(role)) {}
  /// True if `info` comes from the participant followed (adopting it if none is).
  bool accepts(const eprosima::fastdds::dds::SampleInfo& info);
  /// Checks `info` and counts a foreign sample in `rejected`; true: take it.
  bool admit(const eprosima::fastdds::dds::SampleInfo& info, Rejections& rejected, const std::string& what);

 private:
  Participant& participant_;
  std::string role_;
  std::optional<Participant::Prefix> followed_;
};

}  // namespace comap::dds
