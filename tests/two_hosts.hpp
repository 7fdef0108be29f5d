#pragma once
// Two hosts on this machine, for tests of runs across hosts: two network
// namespaces of the test's own, joined by a veth pair (10.213.0.1/24 and
// 10.213.0.2/24, multicast routed over it unless asked not to), nothing else
// in them but their loopback. A process started in one reaches the other only over that link,
// so whatever crosses it went over a network. Needs root (CAP_SYS_ADMIN and
// CAP_NET_ADMIN) and iproute2; removed, with the link and every address,
// when the object goes, also when the test fails. `ip netns add` makes
// /run/netns a mount point of its own; it is unmounted again when no
// namespace is left in it (in a chroot, such as the clean room, that mount
// would otherwise outlive the chroot; iproute2 makes it anew when needed).
#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace comap::testing {

class TwoHosts final {
 public:
  /// Nothing, with `why_not` set, where this machine cannot make them.
  /// Without `multicast`, no multicast route: a network where DDS's default
  /// discovery cannot work (and the Discovery Server must).
  static std::unique_ptr<TwoHosts> create(std::string& why_not, bool multicast = true) {
    if (::geteuid() != 0) {
      why_not = "network namespaces need root";
      return nullptr;
    }
    auto hosts = std::unique_ptr<TwoHosts>(new TwoHosts);
    if (!hosts->set_up(multicast, why_not)) return nullptr;
    return hosts;
  }
  ~TwoHosts() {
    for (const std::string& ns : namespaces_) run("ip netns delete " + ns);  // takes the veth pair with it
    run("umount /run/netns 2>/dev/null");  // refused while a namespace is still in it (another test's, say)
  }
  TwoHosts(const TwoHosts&) = delete;
  TwoHosts& operator=(const TwoHosts&) = delete;

  /// Host 0 or 1: its namespace, and its address on the link.
  const std::string& name(int host) const { return namespaces_[host]; }
  std::string address(int host) const { return host == 0 ? "10.213.0.1" : "10.213.0.2"; }
  /// The argv prefix that runs a program on `host` ("ip netns exec NS", which execs the program itself).
  std::vector<std::string> on(int host) const { return {"netns", "exec", namespaces_[host]}; }
  static const char* ip_program() { return "/usr/sbin/ip"; }
  /// Moves the calling thread onto `host`: the sockets it opens from then on,
  /// and the threads and processes it starts, are that host's. For a test
  /// whose own participant must be on one of the hosts.
  bool enter(int host) const {
    const int fd = ::open(("/run/netns/" + namespaces_[host]).c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    const bool ok = ::setns(fd, CLONE_NEWNET) == 0;
    ::close(fd);
    return ok;
  }
  /// Bytes `host` has sent over the link so far.
  std::uint64_t bytes_sent(int host) const {
    const std::string out = output("ip netns exec " + namespaces_[host] + " cat /sys/class/net/" + links_[host] +
                                   "/statistics/tx_bytes");
    return std::strtoull(out.c_str(), nullptr, 10);
  }

 private:
  TwoHosts() {
    const std::string tag = std::to_string(::getpid());
    namespaces_ = {"comap-" + tag + "-a", "comap-" + tag + "-b"};
    links_ = {"cm" + tag + "a", "cm" + tag + "b"};  // an interface name has at most 15 characters
  }

  bool set_up(bool multicast, std::string& why_not) {
    for (const std::string& ns : namespaces_) run("ip netns delete " + ns + " 2>/dev/null");  // a crashed run's leftovers
    std::vector<std::string> steps;
    for (const std::string& ns : namespaces_) steps.push_back("ip netns add " + ns);
    steps.push_back("ip link add " + links_[0] + " type veth peer name " + links_[1]);
    for (int h = 0; h < 2; ++h) {
      const std::string ns = namespaces_[h], link = links_[h];
      steps.push_back("ip link set " + link + " netns " + ns);
      steps.push_back("ip -n " + ns + " addr add " + address(h) + "/24 dev " + link);
      steps.push_back("ip -n " + ns + " link set " + link + " up");
      steps.push_back("ip -n " + ns + " link set lo up");
      if (multicast) steps.push_back("ip -n " + ns + " route add 224.0.0.0/4 dev " + link);  // DDS discovery's
    }
    for (const std::string& step : steps) {
      std::string said;
      if (run(step + " 2>&1", &said) != 0) {
        why_not = "'" + step + "' failed: " + said;
        return false;
      }
    }
    return true;
  }

  /// Runs `command` in a shell; its exit status, its output in `out`.
  static int run(const std::string& command, std::string* out = nullptr) {
    FILE* p = ::popen(command.c_str(), "r");
    if (!p) return -1;
    char buf[512];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;)
      if (out) out->append(buf, n);
    return ::pclose(p);
  }
  static std::string output(const std::string& command) {
    std::string out;
    run(command, &out);
    return out;
  }

  std::vector<std::string> namespaces_, links_;
};

}  // namespace comap::testing
