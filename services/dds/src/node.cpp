#include "comap/dds/node.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>

#include "comap/core/log.hpp"
#include "comap/core/memory.hpp"
#include "comap/dds/topics.hpp"

namespace comap::dds {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

/// $COMAP_RESTARTS as set by a launcher that restarts services (`comap up`);
/// 0 when unset. A value that is not a count is a launcher's bug: said, and 0.
std::uint32_t restarts_from_env() {
  const char* v = std::getenv("COMAP_RESTARTS");
  if (!v || !*v) return 0;
  char* end = nullptr;
  const unsigned long n = std::strtoul(v, &end, 10);
  if (*end != '\0' || v[0] == '-' || n > 1000000) {
    spdlog::warn("COMAP_RESTARTS='{}' is not a restart count; reporting 0 restarts", v);
    return 0;
  }
  return static_cast<std::uint32_t>(n);
}

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void NodeArgs::add_to(CLI::App& app) {
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->envname("COMAP_DOMAIN");
  app.add_option("--config", config_file, "YAML config (config/default.yaml lists every key)");
  app.add_option("--set", overrides, "override one config key, e.g. --set planning.global_period_steps=20");
  app.add_option("--profile", profile, "Fast DDS XML profile (default: $COMAP_DDS_PROFILE, else " + default_profile_path() + ")");
  app.add_option("--health-every", health_every, "steps between health lines in the log")->check(integer_at_least(1));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off");
}

CLI::Validator seed_validator() {
  return CLI::Validator([](std::string& text) { return seed_problem(text); }, "SEED");
}

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) {
        double v = 0;
        return CLI::detail::lexical_cast(text, v) && !std::isfinite(v) ? "expected a finite number, got '" + text + "'"
                                                                       : std::string();
      },
      "FINITE");
}

CLI::Validator integer_at_least(int lo) {
  return CLI::Validator(
      [lo](std::string& text) {
        std::int64_t v = 0;
        return CLI::detail::lexical_cast(text, v) && v >= lo
                   ? std::string()
                   : "expected an integer >= " + std::to_string(lo) + ", got '" + text + "'";
      },
      "INT>=" + std::to_string(lo));
}

Config NodeArgs::load_config() const {
  Config c = config_file.empty() ? Config{} : comap::load_config(config_file);
  for (const auto& o : overrides) apply_override(c, o);
  return c;
}

int run_node(const std::string& name, const NodeArgs& args, const std::function<int(const Config&)>& run,
             const std::function<void(Config&)>& adjust) {
  try {
    init_logging(name, args.log_level);
    install_stop_handlers();
    keep_freed_memory();
    Config config = args.load_config();
    if (adjust) adjust(config);
    // At debug: fifty lines at info would bury the line that matters (the
    // error, the start); `comap up` and `comap demo` write it beside the logs.
    spdlog::debug("effective config:\n{}", to_yaml(config));
    return run(config);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

void install_stop_handlers() {
  struct sigaction sa{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop.load(); }

void request_stop() { g_stop.store(true); }

Health::Health(Participant& participant, std::string service, std::string kind, int log_every_steps,
               const Rejections* rejections)
    : rejections_(nullptr), log_every_(log_every_steps) {
  writer_ = std::make_unique<Writer<msg::ServiceHealthPubSubType>>(participant, topics::kHealth, topics::presence());
  last_.service(std::move(service));
  last_.kind(std::move(kind));
  last_.pid(static_cast<std::int32_t>(getpid()));
  last_.state("starting");
  last_.restarts(restarts_from_env());
  last_.started_ms(static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                  std::chrono::system_clock::now().time_since_epoch())
                                                  .count()));
  publish();
  rejections_ = rejections;  // a member of the service that may not be constructed before this point
}

Health::~Health() {
  last_.state("stopped");
  writer_->dispose(last_);
}

void Health::report(std::uint32_t episode, std::uint32_t step, const std::string& state, std::uint64_t rejected,
                    const std::string& detail) {
  // Compared with what was last written, not last reported: a change held
  // back by the rate limit goes out with the next report.
  const bool state_changed = state != written_.state();
  const bool changed = state_changed || episode != written_.episode() || step != written_.step() ||
                       rejected != written_.rejected();
  last_.episode(episode);
  last_.step(step);
  last_.state(state);
  last_.rejected(rejected);
  last_.detail(detail);
  const std::int64_t t = now_ms();
  if (state_changed || (changed && t - last_write_ms_ >= 200)) {
    publish();
    last_write_ms_ = t;
  }
  if (step >= last_logged_step_ + static_cast<std::uint32_t>(log_every_) || (state == "done" && state_changed)) {
    spdlog::info("{} step {} {}: {}; {} rejected", last_.service(), step, state, detail, rejected);
    last_logged_step_ = step;
  }
}

void Health::publish() {
  if (rejections_) {
    last_.rejections().clear();
    for (const auto& [reason, n] : rejections_->by_reason()) {
      msg::RejectionCount c;
      c.reason(reason);
      c.count(n);
      last_.rejections().push_back(std::move(c));
    }
  }
  writer_->write(last_);
  written_ = last_;
}

void Health::update_rejected(std::uint64_t rejected) {
  if (last_.state().empty() || rejected == last_.rejected()) return;  // nothing reported yet, or nothing new
  report(last_.episode(), last_.step(), last_.state(), rejected, last_.detail());
}

}  // namespace comap::dds
