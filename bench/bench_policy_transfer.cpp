// What Fast DDS does with a policy (the shipped model file, about 1.15 MB)
// on train/policy, with its QoS (reliable, transient local, keep last 1),
// over each profile: the time from a publication to two matched readers
// holding the whole policy, and from a late joiner's start (participant,
// reader) to its holding it; each alone and during a burst of experience
// (80 kB ExperienceBatch samples written back to back on train/experience
// to a reader). Counted around each transfer: the UDP datagrams sent, the
// bytes on the loopback, and the datagrams the kernel dropped because a
// socket's receive buffer was full (each one a repair by NACK for a
// reliable writer). Every policy received is checked byte for byte.
//
// Each profile runs in a process of its own (Fast DDS keeps the first
// profile named "comap" a process loads). Run as root, that process moves
// into a network namespace of its own first, so that those counters
// (/proc/net/snmp, /proc/net/dev) count its own traffic only; otherwise they
// count the machine's, and say so. All endpoints are in that process, with
// Fast DDS's intra-process delivery turned off, so every sample goes through
// the profile's transports.
//
//   build/bench/bench_policy_transfer [--repeats 10] [--profiles a.xml,b.xml]
#include <CLI/CLI.hpp>
#include <sched.h>
#include <unistd.h>

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "../tests/file_contents.hpp"
#include "comap/core/result.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/trainPubSubTypes.h"

namespace comap {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
namespace t = dds::topics;

constexpr std::uint32_t kDomain = 77;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

/// The kernel's UDP counters and the loopback's bytes sent, now.
struct Counters {
  double datagrams_out{0}, receive_buffer_drops{0}, loopback_bytes{0};

  static Counters now() {
    Counters c;
    std::ifstream snmp("/proc/net/snmp");
    std::string names, values;
    for (std::string line; std::getline(snmp, line);)
      if (line.rfind("Udp:", 0) == 0) (names.empty() ? names : values) = line;
    std::istringstream n(names), v(values);
    for (std::string name, value; n >> name && v >> value;) {
      if (name == "OutDatagrams") c.datagrams_out = std::stod(value);
      if (name == "RcvbufErrors") c.receive_buffer_drops = std::stod(value);
    }
    std::ifstream dev("/proc/net/dev");
    for (std::string line; std::getline(dev, line);) {
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::istringstream name(line.substr(0, colon)), fields(line.substr(colon + 1));
      std::string interface;
      name >> interface;
      if (interface != "lo") continue;
      double f = 0;
      for (int i = 0; i < 9 && fields >> f; ++i) c.loopback_bytes = f;  // the 9th field: bytes transmitted
    }
    return c;
  }
  Counters operator-(const Counters& o) const {
    return {datagrams_out - o.datagrams_out, receive_buffer_drops - o.receive_buffer_drops, loopback_bytes - o.loopback_bytes};
  }
};

/// Moves this process into a network namespace of its own, with its loopback up.
bool isolate_network(std::string& why_not) {
  if (::geteuid() != 0) {
    why_not = "not root";
    return false;
  }
  if (::unshare(CLONE_NEWNET) != 0) {
    why_not = "unshare(CLONE_NEWNET) failed";
    return false;
  }
  // Multicast on the loopback too, for a profile that discovers by it (lan.xml).
  for (const char* step : {"ip link set lo up", "ip link set lo multicast on", "ip route add 224.0.0.0/4 dev lo"})
    if (std::system(step) != 0) {
      why_not = std::string("'") + step + "' failed";
      return false;
    }
  return true;
}

/// Writes 80 kB experience samples back to back while it lives, to a reader of its own.
class ExperienceBurst final {
 public:
  explicit ExperienceBurst(const std::string& profile)
      : learner_(kDomain, "burst-learner", profile),
        worker_(kDomain, "burst-worker", profile),
        reader_(learner_, t::kExperience, t::experience()),
        writer_(worker_, t::kExperience, t::experience()) {
    writer_.wait_for_readers(1, 10s);
    thread_ = std::thread([this] {
      msg::ExperienceBatch batch;
      batch.worker_id("burst");
      batch.payload(std::vector<std::uint8_t>(80'000, 0x5a));
      while (!stop_) {
        batch.slot(batch.slot() + 1);
        writer_.write(batch);
        while (reader_.take()) ++taken_;
      }
    });
  }
  ~ExperienceBurst() {
    stop_ = true;
    thread_.join();
  }
  long taken() const { return taken_; }

 private:
  dds::Participant learner_, worker_;
  dds::Reader<msg::ExperienceBatchPubSubType> reader_;
  dds::Writer<msg::ExperienceBatchPubSubType> writer_;
  std::atomic<bool> stop_{false};
  std::atomic<long> taken_{0};
  std::thread thread_;
};

struct Row {
  std::vector<double> ms;
  Counters traffic;  // summed over the repeats
  int whole{0}, tries{0};
};

/// Publication to two readers matched beforehand.
Row to_matched_readers(const std::string& profile, const std::vector<std::uint8_t>& model, int repeats) {
  dds::Participant pub(kDomain, "learner", profile), a(kDomain, "planner-a", profile), b(kDomain, "planner-b", profile);
  dds::Writer<msg::PolicyUpdatePubSubType> writer(pub, t::kPolicy, t::policy());
  dds::Reader<msg::PolicyUpdatePubSubType> ra(a, t::kPolicy, t::policy()), rb(b, t::kPolicy, t::policy());
  if (!writer.wait_for_readers(2, 20s)) throw Exception(ErrorCode::kInternal, "the two readers never matched");
  Row row;
  msg::PolicyUpdate policy;
  policy.architecture("bench");
  policy.model(model);
  for (int k = 0; k < repeats; ++k) {
    std::this_thread::sleep_for(200ms);  // what the last round left in flight settles
    policy.version(static_cast<std::uint32_t>(k + 1));
    const Counters before = Counters::now();
    const auto t0 = Clock::now();
    writer.write(policy);
    double last = 0;
    for (auto* reader : {&ra, &rb}) {
      ++row.tries;
      const auto got = reader->take(30s);
      last = ms_since(t0);
      if (got && got->version() == policy.version() && got->model() == model) ++row.whole;
    }
    row.ms.push_back(last);
    writer.wait_for_acknowledgments(10s);
    const Counters d = Counters::now() - before;
    row.traffic.datagrams_out += d.datagrams_out;
    row.traffic.receive_buffer_drops += d.receive_buffer_drops;
    row.traffic.loopback_bytes += d.loopback_bytes;
  }
  return row;
}

/// A participant and reader that start after the policy was published.
Row to_late_joiners(const std::string& profile, const std::vector<std::uint8_t>& model, int repeats) {
  dds::Participant pub(kDomain, "learner", profile);
  dds::Writer<msg::PolicyUpdatePubSubType> writer(pub, t::kPolicy, t::policy());
  msg::PolicyUpdate policy;
  policy.version(1);
  policy.architecture("bench");
  policy.model(model);
  writer.write(policy);
  Row row;
  for (int k = 0; k < repeats; ++k) {
    std::this_thread::sleep_for(200ms);
    const Counters before = Counters::now();
    const auto t0 = Clock::now();
    {
      dds::Participant late(kDomain, "late-planner-" + std::to_string(k), profile);
      dds::Reader<msg::PolicyUpdatePubSubType> reader(late, t::kPolicy, t::policy());
      ++row.tries;
      const auto got = reader.take(30s);
      row.ms.push_back(ms_since(t0));
      if (got && got->model() == model) ++row.whole;
    }
    const Counters d = Counters::now() - before;
    row.traffic.datagrams_out += d.datagrams_out;
    row.traffic.receive_buffer_drops += d.receive_buffer_drops;
    row.traffic.loopback_bytes += d.loopback_bytes;
  }
  return row;
}

/// The table's rows for one profile, in this process.
void rows(const std::string& profile, int repeats) {
  std::string why_not;
  const bool isolated = isolate_network(why_not);
  if (!isolated) std::printf("(%s: not isolated, %s; the datagram and byte counts are the whole machine's)\n",
                             profile.c_str(), why_not.c_str());
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;  // through the transports, as between processes
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  const std::vector<std::uint8_t> model = testing::read_bytes(COMAP_SHIPPED_MODEL);
  if (model.empty()) throw Exception(ErrorCode::kNotFound, std::string(COMAP_SHIPPED_MODEL) + ": cannot read it");
  for (const bool burst : {false, true}) {
    for (const bool late : {false, true}) {
      std::optional<ExperienceBurst> experience;
      if (burst) experience.emplace(profile);
      const Row r = late ? to_late_joiners(profile, model, repeats) : to_matched_readers(profile, model, repeats);
      const long taken = experience ? experience->taken() : 0;
      experience.reset();
      const double n = static_cast<double>(r.ms.size());
      std::printf("| %s | %s%s | %d of %d | %.1f / %.1f | %.0f | %.2f | %.1f | %s |\n", fs::path(profile).filename().c_str(),
                  late ? "a late joiner's start -> it holds the policy" : "publication -> 2 matched readers hold it",
                  burst ? ", during an experience burst" : "", r.whole, r.tries, percentile(r.ms, 0.5),
                  percentile(r.ms, 0.9), r.traffic.datagrams_out / n, r.traffic.loopback_bytes / n / 1e6,
                  r.traffic.receive_buffer_drops / n, burst ? std::to_string(taken).c_str() : "-");
      std::fflush(stdout);
    }
  }
}

int run(int argc, char** argv) {
  int repeats = 10;
  std::vector<std::string> profiles = {std::string(COMAP_PROFILES_DIR) + "/loopback.xml",
                                       std::string(COMAP_PROFILES_DIR) + "/shm.xml"};
  bool rows_only = false;
  CLI::App app{"bench_policy_transfer: a 1.15 MB policy on train/policy, per Fast DDS profile"};
  app.add_option("--repeats", repeats, "transfers per case")->check(CLI::Range(1, 1000));
  app.add_option("--profiles", profiles, "Fast DDS XML profiles")->delimiter(',')->check(CLI::ExistingFile);
  app.add_flag("--rows-only", rows_only, "one profile's rows, in this process (what each profile's process runs)");
  CLI11_PARSE(app, argc, argv);
  if (rows_only) {
    if (profiles.size() != 1) throw Exception(ErrorCode::kInvalidArgument, "--rows-only takes one profile");
    rows(profiles.front(), repeats);
    return 0;
  }
  std::printf("A policy of %ju bytes (models/neuralcomapping.pt) on train/policy, %d transfers per case\n\n",
              static_cast<std::uintmax_t>(fs::file_size(COMAP_SHIPPED_MODEL)), repeats);
  std::printf("| profile | case | whole policies | time, median / p90 (ms) | UDP datagrams sent per transfer | loopback MB per transfer | receive-buffer drops per transfer | experience samples taken meanwhile |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const std::string& profile : profiles) {
    const std::string command = "'" + fs::read_symlink("/proc/self/exe").string() + "' --rows-only --repeats " +
                                std::to_string(repeats) + " --profiles '" + profile + "'";
    if (std::system(command.c_str()) != 0) throw Exception(ErrorCode::kInternal, "the run of " + profile + " failed");
  }
  std::printf("\nA late joiner's time includes its discovery of the learner. The counters include everything sent\n"
              "meanwhile: discovery, heartbeats, acknowledgements and, during a burst, the experience.\n");
  return 0;
}

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  try {
    return comap::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_policy_transfer: %s\n", e.what());
    return 1;
  }
}
