#include "comap/plot/gnuplot.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "comap/core/result.hpp"

namespace comap::plot {
namespace {

namespace fs = std::filesystem;

/// A temporary file that is removed when it goes out of scope.
struct TempFile {
  std::string path;
  int fd{-1};
  explicit TempFile(const char* suffix) {
    std::string pattern = (fs::temp_directory_path() / "comap-plot-XXXXXX").string() + suffix;
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    fd = mkstemps(buf.data(), static_cast<int>(std::strlen(suffix)));
    if (fd < 0)
      throw Exception(ErrorCode::kIoError,
                      "cannot create a temporary file for gnuplot: " + std::string(std::strerror(errno)));
    path = buf.data();
  }
  ~TempFile() {
    if (fd >= 0) ::close(fd);
    std::error_code ec;
    fs::remove(path, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
};

std::string read_all(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

std::string gnuplot_program() {
  if (const char* env = std::getenv("COMAP_GNUPLOT"); env && *env) return env;
  return "gnuplot";
}

std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "''";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

void run_gnuplot(const std::string& script, const std::string& what) {
  const std::string program = gnuplot_program();
  TempFile script_file(".gp"), errors(".log");
  {
    std::ofstream f(script_file.path);
    f << script;
    if (!f) throw Exception(ErrorCode::kIoError, what + ": cannot write the gnuplot script '" + script_file.path + "'");
  }
  // The child reports a failed exec through a close-on-exec pipe: a successful
  // exec closes it empty, so the parent tells "not started" from "failed".
  int status_pipe[2];
  if (::pipe2(status_pipe, O_CLOEXEC) != 0)
    throw Exception(ErrorCode::kIoError, what + ": pipe: " + std::string(std::strerror(errno)));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(status_pipe[0]);
    ::close(status_pipe[1]);
    throw Exception(ErrorCode::kIoError, what + ": fork: " + std::string(std::strerror(errno)));
  }
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    const int null_in = ::open("/dev/null", O_RDONLY);
    if (null_in >= 0) ::dup2(null_in, STDIN_FILENO);
    ::dup2(errors.fd, STDOUT_FILENO);
    ::dup2(errors.fd, STDERR_FILENO);
    char* argv[] = {const_cast<char*>(program.c_str()), const_cast<char*>(script_file.path.c_str()), nullptr};
    ::execvp(argv[0], argv);
    const int err = errno;
    [[maybe_unused]] auto n = ::write(status_pipe[1], &err, sizeof err);
    ::_exit(127);
  }
  ::close(status_pipe[1]);
  int exec_errno = 0;
  ssize_t got;
  do got = ::read(status_pipe[0], &exec_errno, sizeof exec_errno);
  while (got < 0 && errno == EINTR);
  ::close(status_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (got == static_cast<ssize_t>(sizeof exec_errno))
    throw Exception(ErrorCode::kNotFound, what + ": cannot run '" + program + "' (" + std::strerror(exec_errno) +
                                              "): comap draws its figures with gnuplot; install the Debian package "
                                              "gnuplot-nox (./dev deps) or set COMAP_GNUPLOT to the program");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string messages = read_all(errors.path);
    while (!messages.empty() && (messages.back() == '\n' || messages.back() == ' ')) messages.pop_back();
    throw Exception(ErrorCode::kInternal,
                    what + ": '" + program + "' failed" +
                        (WIFEXITED(status) ? " with exit status " + std::to_string(WEXITSTATUS(status))
                                           : std::string(" (killed by a signal)")) +
                        (messages.empty() ? "" : ":\n" + messages));
  }
}

}  // namespace comap::plot
