#include "comap/training/experience.hpp"

#include <zlib.h>

#include <cmath>
#include <cstring>

#include "comap/core/result.hpp"

namespace comap::training {

namespace {

constexpr char kMagic[4] = {'C', 'M', 'X', 'P'};
constexpr std::size_t kHeaderSize = 4 + 4 + 8;
constexpr std::int64_t kChannelBytes = static_cast<std::int64_t>(neural::kCriticChannels) * neural::kPooledSize *
                                       neural::kPooledSize;
// Bounds far above any real episode's, so that a corrupt count fails as such
// instead of as an allocation of gigabytes.
constexpr std::uint64_t kMaxRawBytes = 1ULL << 31;
constexpr std::uint32_t kMaxSamples = 1U << 20;
constexpr std::uint32_t kMaxRobots = 1024;
constexpr std::uint32_t kMaxNodes = static_cast<std::uint32_t>(neural::kMaxPooledSide) * neural::kMaxPooledSide;

class Out {
 public:
  template <class T>
  void put(T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof v);
  }
  void put_bytes(const std::uint8_t* p, std::size_t n) { bytes.insert(bytes.end(), p, p + n); }
  void put_cells(const std::vector<neural::Cell>& cells) {
    put(static_cast<std::uint32_t>(cells.size()));
    for (const auto& c : cells) put(static_cast<std::int32_t>(c.row)), put(static_cast<std::int32_t>(c.col));
  }
  void put_channels(const torch::Tensor& t) {
    const torch::Tensor c = t.to(torch::kUInt8).contiguous();
    if (c.numel() != kChannelBytes)
      throw Exception(ErrorCode::kInvalidArgument, "a critic input of " + std::to_string(c.numel()) +
                                                       " values; expected " + std::to_string(kChannelBytes));
    put_bytes(c.data_ptr<std::uint8_t>(), static_cast<std::size_t>(kChannelBytes));
  }
  std::vector<std::uint8_t> bytes;
};

class In {
 public:
  In(const std::vector<std::uint8_t>& bytes, const std::string& what) : bytes_(bytes), what_(what) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  float get_finite(const char* field) {
    const float v = get<float>();
    if (!std::isfinite(v)) fail(std::string("a non-finite ") + field);
    return v;
  }
  std::uint32_t get_count(const char* field, std::uint32_t max) {
    const auto n = get<std::uint32_t>();
    if (n > max) fail(std::string(field) + " count " + std::to_string(n) + " is above " + std::to_string(max));
    return n;
  }
  std::vector<neural::Cell> get_cells(const char* field) {
    std::vector<neural::Cell> cells(get_count(field, kMaxNodes));
    for (auto& c : cells) c.row = get<std::int32_t>(), c.col = get<std::int32_t>();
    return cells;
  }
  torch::Tensor get_channels() {
    need(static_cast<std::size_t>(kChannelBytes));
    torch::Tensor t = torch::empty({neural::kCriticChannels, neural::kPooledSize, neural::kPooledSize}, torch::kUInt8);
    std::memcpy(t.data_ptr<std::uint8_t>(), bytes_.data() + at_, static_cast<std::size_t>(kChannelBytes));
    at_ += static_cast<std::size_t>(kChannelBytes);
    if (t.gt(1).any().item<bool>()) fail("a critic input value other than 0 and 1");
    return t;
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw Exception(ErrorCode::kParseError, what_ + ": " + why);
  }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) fail("the payload ends early (at byte " + std::to_string(at_) + " of its body)");
  }
  const std::vector<std::uint8_t>& bytes_;
  std::string what_;
  std::size_t at_{0};
};

}  // namespace

std::vector<std::uint8_t> encode_trace(const Trace& trace) {
  Out body;
  body.put(static_cast<std::int32_t>(trace.slot));
  body.put(static_cast<std::uint8_t>(trace.terminated));
  body.put(static_cast<std::int32_t>(trace.steps));
  body.put(trace.reward);
  body.put(trace.coverage_pct);
  body.put(static_cast<std::uint32_t>(trace.samples.size()));
  for (const Sample& s : trace.samples) {
    const neural::Graph& g = s.graph;
    body.put_cells(g.robots);
    body.put_cells(g.frontiers);
    body.put_cells(g.history_robots);
    body.put_cells(g.history_goals);
    body.put(static_cast<std::uint32_t>(g.distance.size()));
    body.put_bytes(reinterpret_cast<const std::uint8_t*>(g.distance.data()), g.distance.size() * sizeof(float));
    body.put(static_cast<std::uint32_t>(g.outside_window.size()));
    body.put_bytes(g.outside_window.data(), g.outside_window.size());
    body.put(static_cast<std::uint32_t>(s.actions.size()));
    for (const int a : s.actions) body.put(static_cast<std::int32_t>(a));
    body.put(static_cast<std::uint32_t>(s.teacher_actions.size()));
    for (const int a : s.teacher_actions) body.put(static_cast<std::int32_t>(a));
    body.put(s.log_prob);
    body.put_channels(s.channels);
  }
  body.put(static_cast<std::uint32_t>(trace.rewards.size()));
  for (const float r : trace.rewards) body.put(r);
  body.put(static_cast<std::uint32_t>(trace.periods.size()));
  for (const float p : trace.periods) body.put(p);
  body.put(static_cast<std::uint8_t>(trace.bootstrap_channels.defined()));
  if (trace.bootstrap_channels.defined()) body.put_channels(trace.bootstrap_channels);

  uLongf deflated = compressBound(static_cast<uLong>(body.bytes.size()));
  std::vector<std::uint8_t> out(kHeaderSize + deflated);
  std::memcpy(out.data(), kMagic, 4);
  const std::uint32_t version = kExperienceFormatVersion;
  const std::uint64_t raw = body.bytes.size();
  std::memcpy(out.data() + 4, &version, 4);
  std::memcpy(out.data() + 8, &raw, 8);
  // Level 1: the channels are long runs of zeros, which the fastest level
  // already shrinks some fortyfold; higher levels cost time for little more.
  if (compress2(out.data() + kHeaderSize, &deflated, body.bytes.data(), static_cast<uLong>(raw), 1) != Z_OK)
    throw Exception(ErrorCode::kInternal, "deflating an episode's experience failed");
  out.resize(kHeaderSize + deflated);
  return out;
}

Trace decode_trace(const std::vector<std::uint8_t>& payload, const std::string& what) {
  auto fail = [&](const std::string& why) { throw Exception(ErrorCode::kParseError, what + ": " + why); };
  if (payload.size() < kHeaderSize || std::memcmp(payload.data(), kMagic, 4) != 0)
    fail("not a comap experience payload (no 'CMXP' header)");
  std::uint32_t version;
  std::uint64_t raw;
  std::memcpy(&version, payload.data() + 4, 4);
  std::memcpy(&raw, payload.data() + 8, 8);
  if (version != kExperienceFormatVersion)
    fail("experience format version " + std::to_string(version) + ", expected " +
         std::to_string(kExperienceFormatVersion));
  if (raw > kMaxRawBytes) fail("a body of " + std::to_string(raw) + " bytes is above the bound of 2 GiB");
  std::vector<std::uint8_t> body(raw);
  uLongf got = static_cast<uLongf>(raw);
  if (uncompress(body.data(), &got, payload.data() + kHeaderSize, static_cast<uLong>(payload.size() - kHeaderSize)) !=
          Z_OK ||
      got != raw)
    fail("its deflated body is truncated or corrupt");

  In in(body, what);
  Trace t;
  t.slot = in.get<std::int32_t>();
  t.terminated = in.get<std::uint8_t>() != 0;
  t.steps = in.get<std::int32_t>();
  t.reward = in.get<double>();
  t.coverage_pct = in.get<double>();
  if (t.slot < 0 || t.steps < 0 || !std::isfinite(t.reward) || !std::isfinite(t.coverage_pct))
    in.fail("a negative slot or step count, or a non-finite reward or coverage");
  t.samples.resize(in.get_count("sample", kMaxSamples));
  for (std::size_t k = 0; k < t.samples.size(); ++k) {
    Sample& s = t.samples[k];
    neural::Graph& g = s.graph;
    g.robots = in.get_cells("robot");
    g.frontiers = in.get_cells("frontier");
    g.history_robots = in.get_cells("history robot");
    g.history_goals = in.get_cells("history goal");
    g.distance.resize(in.get_count("distance", kMaxRobots * kMaxNodes));
    for (float& d : g.distance) d = in.get_finite("distance");
    g.outside_window.resize(in.get_count("window mask", kMaxRobots * kMaxNodes));
    for (auto& m : g.outside_window) m = in.get<std::uint8_t>();
    const std::string sample = "sample " + std::to_string(k);
    try {
      neural::validate(g, sample.c_str());
    } catch (const Exception& e) {
      in.fail(e.what());
    }
    s.actions.resize(in.get_count("action", kMaxRobots));
    if (static_cast<int>(s.actions.size()) != g.robot_count()) in.fail(sample + ": not one action per robot");
    for (int& a : s.actions) {
      a = in.get<std::int32_t>();
      if (a < 0 || a >= g.frontier_count()) in.fail(sample + ": an action outside its robot's row");
    }
    s.teacher_actions.resize(in.get_count("teacher action", kMaxRobots));
    if (!s.teacher_actions.empty() && static_cast<int>(s.teacher_actions.size()) != g.robot_count())
      in.fail(sample + ": teacher actions, but not one per robot");
    for (int& a : s.teacher_actions) {
      a = in.get<std::int32_t>();
      if (a < -1 || a >= g.frontier_count()) in.fail(sample + ": a teacher action outside its robot's row");
    }
    s.log_prob = in.get_finite("log-probability");
    s.channels = in.get_channels();
  }
  t.rewards.resize(in.get_count("reward", kMaxSamples));
  if (t.rewards.size() > t.samples.size()) in.fail("more rewards than samples");
  for (float& r : t.rewards) r = in.get_finite("reward");
  t.periods.resize(in.get_count("period", kMaxSamples));
  if (t.periods.size() != t.rewards.size()) in.fail("not one period per reward");
  for (float& p : t.periods) {
    p = in.get_finite("period");
    if (p < 0) in.fail("a negative period");
  }
  if (in.get<std::uint8_t>() != 0) t.bootstrap_channels = in.get_channels();
  if (!in.done()) in.fail("bytes after the end of the episode");
  return t;
}

}  // namespace comap::training
