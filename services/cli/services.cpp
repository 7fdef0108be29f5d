#include "services.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "comap/core/result.hpp"

namespace comap::cli {

namespace fs = std::filesystem;

std::string program_dir() { return fs::read_symlink("/proc/self/exe").parent_path().string(); }

ChildProcess::ChildProcess(const std::string& name, const std::string& program, const std::vector<std::string>& args,
                           const std::string& log_path)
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
  pid_ = fork();
  if (pid_ < 0) throw Exception(ErrorCode::kInternal, "cannot start '" + name + "': fork failed");
  if (pid_ == 0) {
    if (!log_path.empty()) {
      const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) dup2(fd, STDOUT_FILENO), dup2(fd, STDERR_FILENO), close(fd);
    }
    execv(path.c_str(), argv.data());
    _exit(127);
  }
}

ChildProcess::ChildProcess(ChildProcess&& o) noexcept
    : name_(std::move(o.name_)), log_path_(std::move(o.log_path_)), pid_(o.pid_), exit_code_(o.exit_code_) {
  o.pid_ = -1;
}

ChildProcess& ChildProcess::operator=(ChildProcess&& o) noexcept {
  if (this == &o) return *this;
  if (pid_ > 0) stop(std::chrono::milliseconds(2000));
  name_ = std::move(o.name_);
  log_path_ = std::move(o.log_path_);
  pid_ = o.pid_;
  exit_code_ = o.exit_code_;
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
  pid_ = -1;
  return false;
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

std::vector<ChildProcess> start_services(const ServiceSpec& r) {
  std::vector<std::string> common{"--domain", std::to_string(r.domain), "--config", r.config_file, "--log-level",
                                  r.log_level};
  if (!r.profile.empty()) common.insert(common.end(), {"--profile", r.profile});
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), common.begin(), common.end());
    return extra;
  };
  std::vector<std::string> mapping_args = with({});
  std::vector<std::string> planner_args =
      with({"--planner", r.planner, "--local-planner", r.local_planner, "--seed", std::to_string(r.seed)});
  if (r.mode == "realtime") mapping_args.push_back("--best-effort"), planner_args.push_back("--realtime");
  const std::string dir = r.program_dir.empty() ? program_dir() : r.program_dir;
  std::vector<ChildProcess> out;
  out.emplace_back("mapping", dir + "/comap-mapping", mapping_args, r.log_dir + "/mapping.log");
  out.emplace_back("planner", dir + "/comap-planner", planner_args, r.log_dir + "/planner.log");
  out.emplace_back("sim", dir + "/comap-sim",
                   with({"--scene", r.scene, "--seed", std::to_string(r.seed), "--robots", std::to_string(r.robots),
                         "--max-steps", std::to_string(r.max_steps), "--episodes", std::to_string(r.episodes),
                         "--mode", r.mode, "--rate-hz", std::to_string(r.rate_hz)}),
                   r.log_dir + "/sim.log");
  return out;
}

}  // namespace comap::cli
