#pragma once
// The comap services as child processes of the comap command: started with
// their arguments and a log file each, stopped with SIGTERM (SIGKILL after a
// grace period). Used by `comap up` and by `comap demo` over DDS.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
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
  ChildProcess(const std::string& name, const std::string& program, const std::vector<std::string>& args,
               const std::string& log_path);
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
  int exit_code() const { return exit_code_; }
  /// SIGTERM, then SIGKILL if it is still there after `grace`. Returns its exit code.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(5000));
  /// SIGKILL now (a crash, for fault tests).
  void kill_hard();

 private:
  std::string name_, log_path_;
  pid_t pid_{-1};
  int exit_code_{0};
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
  double rate_hz = 5.0;
  std::string log_dir;
  std::string log_level = "info";
  std::string program_dir;  ///< where comap-sim & co. are; empty: program_dir()
};

/// comap-mapping, comap-planner and comap-sim, in that order, each logging
/// to log_dir/<name>.log. Real-time mode makes the mapping and planning
/// services take the sensors best effort.
std::vector<ChildProcess> start_services(const ServiceSpec& spec);

}  // namespace comap::cli
