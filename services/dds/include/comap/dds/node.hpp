#pragma once
// What every comap service process shares: its command-line options
// (--domain, --config, --set, --profile, --health-every, --log-level), the
// effective config logged at start (at debug), a clean stop on SIGINT and SIGTERM, and
// its health: a keyed ServiceHealth instance on services/health (alive while
// the process is, with a short liveliness lease) and a log line every N steps.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/dds/inbound.hpp"
#include "comap/dds/participant.hpp"
#include "comap/msg/healthPubSubTypes.h"

namespace CLI {
class App;
class Validator;
}

namespace comap::dds {

struct NodeArgs {
  std::uint32_t domain{0};
  std::string config_file;             ///< empty: the compiled defaults (config/default.yaml)
  std::vector<std::string> overrides;  ///< key.path=value
  std::string profile;                 ///< empty: default_profile_path()
  int health_every{100};               ///< steps between health lines
  std::string log_level{"info"};

  /// Adds the options above to `app`.
  void add_to(CLI::App& app);
  /// The config file with the overrides applied; throws comap::Exception naming the bad key.
  Config load_config() const;
};

/// The check of a --seed option: CLI11 alone would wrap "-5" to 2^64 - 5 and
/// take a value beyond 64 bits as 2^64 - 1. Fails with seed_problem()'s text.
CLI::Validator seed_validator();

/// The check of a floating-point option, ahead of its CLI::Range: the range
/// lets "nan" through (every comparison with NaN is false).
CLI::Validator finite_number();

/// The check of an integer option with a lower bound, in the config's words
/// ("expected an integer >= 0, got 'x'"); CLI::NonNegativeNumber's message
/// spells out the largest double as its upper bound.
CLI::Validator integer_at_least(int lo);

/// A service's main once its options are parsed: logs as `name` at
/// args.log_level, installs the stop handlers, keeps freed memory, loads the
/// config, lets `adjust` apply the service's own options to it (and check
/// them), logs the effective config at debug, and returns `run(config)`. Whatever is
/// thrown on the way is logged as one error line, and the exit code is 1.
int run_node(const std::string& name, const NodeArgs& args, const std::function<int(const Config&)>& run,
             const std::function<void(Config&)>& adjust = {});


/// Installs SIGINT and SIGTERM handlers (once per process) that make
/// stop_requested() true; a service polls it in its loop and returns.
void install_stop_handlers();
bool stop_requested();
/// Makes stop_requested() true, as a signal would (for tests and in-process use).
void request_stop();

/// The service's health on services/health plus a periodic log line. The
/// sample carries the process's start time (wall clock) and its restart
/// count, which a supervising launcher passes in $COMAP_RESTARTS.
class Health final {
 public:
  /// `rejections` (optional, outliving this) are published by reason with every sample.
  Health(Participant& participant, std::string service, std::string kind, int log_every_steps,
         const Rejections* rejections = nullptr);
  ~Health();
  /// Publishes the health sample (at once when the state changed, at most
  /// five times a second when only the step or the rejections did)
  /// and logs it every log_every_steps steps.
  void report(std::uint32_t episode, std::uint32_t step, const std::string& state, std::uint64_t rejected,
              const std::string& detail);
  /// The last report again with `rejected`, if that changed (rate limited
  /// as report): a message refused after a service's last step, or between
  /// two of its reports, is counted on services/health all the same.
  void update_rejected(std::uint64_t rejected);

 private:
  void publish();

  std::unique_ptr<Writer<msg::ServiceHealthPubSubType>> writer_;
  const Rejections* rejections_;
  msg::ServiceHealth last_;     // as last reported
  msg::ServiceHealth written_;  // as last published
  int log_every_;
  std::int64_t last_write_ms_{0};
  std::uint32_t last_logged_step_{0};
};

}  // namespace comap::dds
