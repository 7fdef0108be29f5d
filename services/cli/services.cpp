#include "services.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <thread>

#include "comap/core/result.hpp"

namespace comap::cli {

namespace fs = std::filesystem;

std::string program_dir() { return fs::read_symlink("/proc/self/exe").parent_path().string(); }

ChildProcess::ChildProcess(const std::string& name, const std::string& program, const std::vector<std::string>& args,
                           const std::string& log_path, const std::vector<std::string>& env, bool append_log)
    : name_(name), log_path_(log_path) {
  const std::string path = program.find('/') == std::string::npos ? program_dir() + "/" + program : program;
  if (access(path.c_str(), X_OK) != 0)
    throw Exception(ErrorCode::kNotFound, "service program '" + path + "' not found (build it with ./dev build)");
  if (!log_path.empty()) fs::create_directories(fs::path(log_path).parent_path());
  std::vector<std::string> argv_s{path};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  // Built before the fork: after it, in a process with threads, only
  // async-signal-safe calls are allowed, and setenv is not one.
  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    const auto key = entry.substr(0, entry.find('=') + 1);
    if (std::none_of(env.begin(), env.end(), [&](const std::string& v) { return v.rfind(key, 0) == 0; }))
      env_s.push_back(entry);
  }
  env_s.insert(env_s.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw Exception(ErrorCode::kInternal, "cannot start '" + name + "': fork failed");
  if (pid_ == 0) {
    if (!log_path.empty()) {
      const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | (append_log ? O_APPEND : O_TRUNC), 0644);
      if (fd >= 0) dup2(fd, STDOUT_FILENO), dup2(fd, STDERR_FILENO), close(fd);
    }
    execve(path.c_str(), argv.data(), envp.data());
    _exit(127);
  }
}

ChildProcess::ChildProcess(ChildProcess&& o) noexcept
    : name_(std::move(o.name_)),
      log_path_(std::move(o.log_path_)),
      pid_(o.pid_),
      exit_code_(o.exit_code_),
      signal_(o.signal_) {
  o.pid_ = -1;
}

ChildProcess& ChildProcess::operator=(ChildProcess&& o) noexcept {
  if (this == &o) return *this;
  if (pid_ > 0) stop(std::chrono::milliseconds(2000));
  name_ = std::move(o.name_);
  log_path_ = std::move(o.log_path_);
  pid_ = o.pid_;
  exit_code_ = o.exit_code_;
  signal_ = o.signal_;
  o.pid_ = -1;
  return *this;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0) stop(std::chrono::milliseconds(2000));
}

bool ChildProcess::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == 0) return true;
  exit_code_ = r == pid_ ? (WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)) : -1;
  signal_ = r == pid_ && WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  pid_ = -1;
  return false;
}

std::string ChildProcess::describe_exit() const {
  if (signal_ == 0) return "exited with code " + std::to_string(exit_code_);
  const char* abbrev = sigabbrev_np(signal_);
  return "killed by signal " + std::to_string(signal_) + (abbrev ? std::string(" (SIG") + abbrev + ")" : "");
}

int ChildProcess::stop(std::chrono::milliseconds grace) {
  if (!running()) return exit_code_;
  kill(pid_, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (running() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (running()) {
    kill(pid_, SIGKILL);
    while (running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return exit_code_;
}

void ChildProcess::kill_hard() {
  if (!running()) return;
  kill(pid_, SIGKILL);
  while (running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

std::vector<std::string> service_args(const ServiceSpec& r, const std::string& name) {
  std::vector<std::string> args{"--domain", std::to_string(r.domain), "--config", r.config_file, "--log-level",
                                r.log_level};
  if (!r.profile.empty()) args.insert(args.end(), {"--profile", r.profile});
  const bool realtime = r.mode == "realtime";
  if (name == "mapping") {
    if (realtime) args.push_back("--best-effort");
    if (!r.mapping_state.empty()) {
      args.insert(args.end(), {"--state", r.mapping_state});
      if (realtime) args.insert(args.end(), {"--state-every", "1"});
    }
  } else if (name == "planner") {
    args.insert(args.end(), {"--planner", r.planner, "--local-planner", r.local_planner, "--seed", std::to_string(r.seed)});
    if (realtime) args.push_back("--realtime");
  } else if (name == "sim") {
    args.insert(args.end(), {"--scene", r.scene, "--seed", std::to_string(r.seed), "--robots", std::to_string(r.robots),
                             "--max-steps", std::to_string(r.max_steps), "--episodes", std::to_string(r.episodes),
                             "--mode", r.mode, "--rate-hz", std::to_string(r.rate_hz)});
    if (r.first_episode > 0) args.insert(args.end(), {"--episode", std::to_string(r.first_episode)});
  } else {
    throw Exception(ErrorCode::kInvalidArgument, "no service named '" + name + "' (mapping, planner, sim)");
  }
  return args;
}

std::vector<ServiceLaunch> service_launches(const ServiceSpec& r) {
  const std::string dir = r.program_dir.empty() ? program_dir() : r.program_dir;
  std::vector<ServiceLaunch> out;
  for (const char* name : {"mapping", "planner", "sim"}) {
    const std::string program = std::string(name) == "planner" ? "comap-planner" : "comap-" + std::string(name);
    out.push_back({name, dir + "/" + program, r.log_dir + "/" + name + ".log",
                   [r, name = std::string(name)] { return service_args(r, name); }});
  }
  return out;
}

std::vector<ChildProcess> start_services(const ServiceSpec& r) {
  std::vector<ChildProcess> out;
  for (const auto& l : service_launches(r)) out.emplace_back(l.name, l.program, l.args(), l.log_path);
  return out;
}

Supervisor::Supervisor(std::vector<ServiceLaunch> services, RestartPolicy policy,
                       std::function<void(const std::string&)> log)
    : policy_(policy), log_(std::move(log)) {
  for (auto& l : services) {
    services_.emplace_back();
    services_.back().launch = std::move(l);
  }
}

void Supervisor::launch(Service& s) {
  // The first start writes a new log; a restart appends to it, so that the
  // crash's last lines stay beside the next run's first.
  s.process.emplace(s.launch.name, s.launch.program, s.launch.args(), s.launch.log_path,
                    std::vector<std::string>{"COMAP_RESTARTS=" + std::to_string(s.restarts)}, s.restarts > 0);
  s.started = std::chrono::steady_clock::now();
}

void Supervisor::start() {
  for (auto& s : services_) launch(s);
}

std::optional<std::string> Supervisor::poll() {
  using namespace std::chrono;
  const auto now = steady_clock::now();
  const double window_s = duration<double>(policy_.window).count();
  for (auto& s : services_) {
    if (s.process) {
      const pid_t pid = s.process->pid();
      if (s.process->running()) continue;
      s.last_exit = s.process->describe_exit();
      s.process.reset();
      if (!policy_.enabled)
        return s.launch.name + " " + s.last_exit + " (see " + s.launch.log_path + "); restarts are off (--no-restart)";
      while (!s.recent_exits.empty() && now - s.recent_exits.front() > policy_.window) s.recent_exits.pop_front();
      s.recent_exits.push_back(now);
      const int n = static_cast<int>(s.recent_exits.size());
      if (n > policy_.max_restarts) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s exited %d times within %.0f s (the last time: %s); giving up (see %s)",
                      s.launch.name.c_str(), n, window_s, s.last_exit.c_str(), s.launch.log_path.c_str());
        return std::string(buf);
      }
      // Immediate the first time, then doubling: a service that dies at
      // once is not restarted in a tight loop.
      const milliseconds delay =
          n == 1 ? milliseconds(0) : std::min(policy_.max_delay, policy_.backoff * (1 << std::min(n - 2, 20)));
      s.restart_at = now + delay;
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s (pid %d) %s after %.1f s up; restart %d (%d within %.0f s) after %.2f s",
                    s.launch.name.c_str(), static_cast<int>(pid), s.last_exit.c_str(),
                    duration<double>(now - s.started).count(), s.restarts + 1, n, window_s,
                    duration<double>(delay).count());
      s.pending_line = buf;
    }
    if (!s.process && now >= s.restart_at) {
      ++s.restarts;
      launch(s);
      log_(s.pending_line + ": pid " + std::to_string(s.process->pid()));
    }
  }
  return std::nullopt;
}

void Supervisor::stop() {
  for (auto it = services_.rbegin(); it != services_.rend(); ++it)
    if (it->process) it->process->stop();
}

}  // namespace comap::cli
