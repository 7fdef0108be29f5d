#pragma once
// The comap services as child processes of the comap command: started with
// their arguments and a log file each, stopped with SIGTERM (SIGKILL after a
// grace period), and under `comap up` restarted when they exit. Used by
// `comap up` and by `comap demo` over DDS.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace comap::cli {

/// The folder holding the comap programs (the one this executable is in).
std::string program_dir();

class ChildProcess final {
 public:
  /// Starts `program` (a name in program_dir(), or a path) with `args`;
  /// stdout and stderr go to `log_path`. Throws comap::Exception if it
  /// cannot start.
  /// `env` ("KEY=VALUE") is added to this process's environment;
  /// `append_log` appends to the log instead of starting it anew (a restart
  /// keeps the log of the run before).
  ChildProcess(const std::string& name, const std::string& program, const std::vector<std::string>& args,
               const std::string& log_path, const std::vector<std::string>& env = {}, bool append_log = false);
  ~ChildProcess();
  ChildProcess(ChildProcess&& other) noexcept;
  /// Stops the process this one holds, if any, and takes over `other`'s.
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }
  /// False once it has exited; exit_code() then says how.
  bool running();
  /// Its exit status, or 128 + the signal that ended it.
  int exit_code() const { return exit_code_; }
  /// How it ended, for a log line: "exited with code 1", "killed by signal 9 (SIGKILL)".
  std::string describe_exit() const;
  /// SIGTERM, then SIGKILL if it is still there after `grace`. Returns its exit code.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(5000));
  /// SIGKILL now (a crash, for fault tests).
  void kill_hard();

 private:
  std::string name_, log_path_;
  pid_t pid_{-1};
  int exit_code_{0};
  int signal_{0};  // the signal that ended it; 0: it exited
};

/// What the three services are started with.
struct ServiceSpec {
  std::uint32_t domain = 0;
  std::string profile;      ///< empty: the services' default (the loopback profile)
  std::string config_file;  ///< the effective config, written by the caller
  std::string scene, planner = "coscan", local_planner = "fmm", mode = "lockstep";
  std::uint64_t seed = 1;
  int robots = 3, max_steps = 0;
  int episodes = 1;  ///< one after another, the k-th with seed + k; 0: until stopped
  std::uint32_t first_episode = 0;  ///< the number of the simulator's first episode
  std::string mapping_state;        ///< the mapping service's --state file; empty: none
  double rate_hz = 5.0;
  std::string log_dir;
  std::string log_level = "info";
  std::string program_dir;  ///< where comap-sim & co. are; empty: program_dir()
};

/// How one service is started: its name, its program's path and its
/// arguments. `args` is asked again at every start, so that a restart can
/// start it otherwise (the simulator into a later episode).
struct ServiceLaunch {
  std::string name, program, log_path;
  std::function<std::vector<std::string>()> args;
};

/// The arguments of service `name` ("mapping", "planner" or "sim") for `spec`.
std::vector<std::string> service_args(const ServiceSpec& spec, const std::string& name);

/// comap-mapping, comap-planner and comap-sim, in that order, each logging
/// to log_dir/<name>.log. Real-time mode makes the mapping and planning
/// services take the sensors best effort. A mapping state file is written at
/// every step in real time, where no frames are kept to replay.
std::vector<ServiceLaunch> service_launches(const ServiceSpec& spec);
/// The launches above, started once.
std::vector<ChildProcess> start_services(const ServiceSpec& spec);

/// What `comap up` does when a service exits, as systemd's Restart=always
/// with StartLimitBurst: the first restart within `window` is immediate, each
/// later one waits twice as long as the one before (from `backoff`, at most
/// `max_delay`), and one more exit than `max_restarts` within `window` gives up.
struct RestartPolicy {
  bool enabled{true};
  int max_restarts{5};
  std::chrono::milliseconds window{60000};
  std::chrono::milliseconds backoff{250};
  std::chrono::milliseconds max_delay{5000};
};

/// Keeps services running: starts them, and restarts one that exits by the
/// policy. Each (re)start passes the service its restart count in
/// $COMAP_RESTARTS (its health on services/health carries it). Not thread
/// safe: one thread polls it.
class Supervisor final {
 public:
  /// `log` gets one line per restart, once it has restarted (how the
  /// service ended, how long it ran, the count, the delay, the new pid).
  Supervisor(std::vector<ServiceLaunch> services, RestartPolicy policy,
             std::function<void(const std::string&)> log);
  /// Starts every service, in order. Throws comap::Exception if one cannot start.
  void start();
  /// Restarts the services that exited whose delay is up. Returns why it
  /// gives up (a service exited too often, or exited and restarts are off);
  /// the caller then stops everything.
  std::optional<std::string> poll();
  /// Stops every service, in reverse order of start.
  void stop();

  struct Service {
    ServiceLaunch launch;
    std::optional<ChildProcess> process;
    int restarts{0};
    std::deque<std::chrono::steady_clock::time_point> recent_exits;  // within the window
    std::chrono::steady_clock::time_point started, restart_at;
    std::string last_exit;     // describe_exit() of the last exit
    std::string pending_line;  // the restart's log line, said once it has restarted
  };
  const std::vector<Service>& services() const { return services_; }

 private:
  void launch(Service& s);

  std::vector<Service> services_;
  RestartPolicy policy_;
  std::function<void(const std::string&)> log_;
};

}  // namespace comap::cli
