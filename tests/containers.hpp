#pragma once
// Containers for tests of comap's image: a bridge network of the test's own
// (comap-test-PID on the bridge cmtPID, 10.213.N.0/24, the host at
// 10.213.N.1) and services run in
// containers of comap:latest on it, each in its own network namespace. The
// image must hold the programs of this build (its label comap.build, which
// ./dev image sets, against a digest of COMAP_BIN_DIR's programs), or the
// test would test other binaries. Needs root and podman (./dev installs it);
// podman runs with deploy/podman/containers.conf. Every container the test
// started and the network are removed when the object goes, also when the
// test fails.
#include <arpa/inet.h>
#include <fcntl.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace comap::testing {

class ContainerNetwork final {
 public:
  static constexpr const char* kImage = "comap:latest";

  /// Nothing, with `why_not` set, where this machine cannot run the image.
  static std::unique_ptr<ContainerNetwork> create(std::string& why_not) {
    if (::geteuid() != 0) {
      why_not = "podman runs as root here";
      return nullptr;
    }
    if (!std::filesystem::exists(podman())) {
      why_not = std::string("no ") + podman() + " (./dev installs podman)";
      return nullptr;
    }
    ::setenv("CONTAINERS_CONF", COMAP_CONTAINERS_CONF, 1);  // for this process's podman calls and its children's
    const std::string label = output(std::string(podman()) + " image inspect " + kImage +
                                     " --format '{{index .Labels \"comap.build\"}}' 2>/dev/null");
    const std::string built = output("cd " COMAP_BIN_DIR
                                     " && cat comap comap-sim comap-mapping comap-planner comap-robot comap-scene "
                                     "comap-trainer comap-rollout | sha256sum | cut -c1-16");
    if (label.empty()) {
      why_not = std::string("no image ") + kImage + ": ./dev image builds it (./dev test does, where podman runs)";
      return nullptr;
    }
    if (label != built) {
      why_not = std::string(kImage) + " holds other programs (comap.build " + label + ", this build " + built +
                "): ./dev image packages this build's";
      return nullptr;
    }
    auto net = std::unique_ptr<ContainerNetwork>(new ContainerNetwork);
    // One container test at a time, from here to the network's removal:
    // podman names a manifest's pods, ConfigMap volumes and claims after the
    // manifest alone.
    net->lock_ = ::open("/tmp/comap-test-podman.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (net->lock_ >= 0) ::flock(net->lock_, LOCK_EX);
    if (!net->set_up(why_not)) return nullptr;
    return net;
  }
  ~ContainerNetwork() {
    run(std::string(podman()) + " ps -aq --filter label=comap.test=" + tag_ + " | xargs -r " + podman() +
        " rm -f -t 2 >/dev/null 2>&1");
    run(std::string(podman()) + " network rm -f " + name_ + " >/dev/null 2>&1");
    std::filesystem::remove(profile_);
    if (lock_ >= 0) ::close(lock_);
  }
  ContainerNetwork(const ContainerNetwork&) = delete;
  ContainerNetwork& operator=(const ContainerNetwork&) = delete;

  const std::string& name() const { return name_; }
  /// The host's address on the network (the bridge's).
  const std::string& host_address() const { return host_; }
  /// A Fast DDS profile for this test's own participant: UDP on the bridge
  /// only, so that it meets the containers there and sends nothing elsewhere.
  const std::string& host_profile() const { return profile_; }

  /// The argv prefix that runs a program of the image in a container named
  /// for `service` on this network, with `shared` (a folder of the test's:
  /// its config, say) mounted read-only at the same path. The program's path
  /// in the image follows: image_bin() + "/comap-sim".
  /// `env`: KEY=VALUE settings of the container's environment; `address`:
  /// its fixed address on the network (address(k)), or any.
  std::vector<std::string> runner(const std::string& service, const std::string& shared,
                                  const std::vector<std::string>& env = {}, const std::string& address = {}) const {
    std::vector<std::string> argv{podman(), "run", "--rm", "--name", name_ + "-" + service, "--label",
                                  "comap.test=" + tag_, "--network", name_, "-v", shared + ":" + shared + ":ro"};
    for (const std::string& e : env) argv.insert(argv.end(), {"-e", e});
    if (!address.empty()) argv.insert(argv.end(), {"--ip", address});
    argv.push_back(kImage);
    return argv;
  }
  /// Address k on the network (1 is the host's; podman hands out the others
  /// from 2 up, so a fixed one is best taken from the top: 200 and above).
  std::string address(int k) const { return prefix_ + "." + std::to_string(k); }
  static const char* image_bin() { return "/opt/comap/bin"; }

  static const char* podman() { return "/usr/bin/podman"; }

 private:
  ContainerNetwork() : tag_(std::to_string(::getpid())), name_("comap-test-" + tag_) {
    profile_ = (std::filesystem::temp_directory_path() / (name_ + "-host.xml")).string();
  }

  bool set_up(std::string& why_not) {
    run(std::string(podman()) + " network rm -f " + name_ + " >/dev/null 2>&1");  // a crashed run's leftovers
    // One test at a time makes its network and bridge (podman names the
    // bridge "the next free cni-podmanN" by itself); a subnet another test
    // holds is refused, and the next one is tried.
    const int lock = ::open("/tmp/comap-test-podman-network.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    std::string said;
    for (int attempt = 0; attempt < 10; ++attempt) {
      prefix_ = "10.213." + std::to_string(100 + (::getpid() + attempt * 17) % 150);
      subnet_ = prefix_ + ".0/24";
      host_ = prefix_ + ".1";
      said = output(std::string(podman()) + " network create --subnet " + subnet_ + " --gateway " + host_ + " " +
                    name_ + " 2>&1");
      if (said == name_) break;
    }
    // The bridge and the host's address on it come with the first container,
    // and the bridge has a carrier only while a container is on it: some
    // seconds after the last one leaves it is NO-CARRIER, and Fast DDS
    // leaves out an interface that is not running, so a participant of the
    // test's started then has no interface at all ("All whitelist interfaces
    // were filtered out") and hears no container. The anchor stays on the
    // bridge for the network's life (the destructor removes it with the rest).
    const std::string anchor = said != name_ ? std::string()
                                             : output(std::string(podman()) + " run -d --name " + name_ +
                                                      "-anchor --network " + name_ + " --label comap.test=" + tag_ +
                                                      " " + kImage + " sleep infinity 2>&1");
    if (lock >= 0) ::close(lock);
    if (said != name_) {
      why_not = "podman network create failed: " + said;
      return false;
    }
    if (anchor.size() != 64) {  // podman run -d prints the container's id alone
      why_not = "the anchor container on " + name_ + " failed: " + anchor;
      return false;
    }
    for (int tries = 0; !has_running_address(host_); ++tries) {
      if (tries == 100) {
        why_not = "the host has no running interface with address " + host_ + " on " + name_ + "'s bridge";
        return false;
      }
      ::usleep(100'000);
    }
    std::ofstream(profile_) << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>bridge_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList><address>)" << host_ << R"(</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="comap" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>bridge_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
)";
    return true;
  }

  /// As Fast DDS looks for its whitelisted interfaces: running, with the address.
  static bool has_running_address(const std::string& address) {
    ifaddrs* list = nullptr;
    if (::getifaddrs(&list) != 0) return false;
    bool found = false;
    for (const ifaddrs* a = list; a && !found; a = a->ifa_next) {
      if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || !(a->ifa_flags & IFF_RUNNING)) continue;
      char text[INET_ADDRSTRLEN] = "";
      ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, text, sizeof text);
      found = address == text;
    }
    ::freeifaddrs(list);
    return found;
  }
  static int run(const std::string& command) { return std::system(command.c_str()); }
  static std::string output(const std::string& command) {
    std::string out;
    if (FILE* p = ::popen(command.c_str(), "r")) {
      char buf[256];
      while (std::fgets(buf, sizeof buf, p)) out += buf;
      ::pclose(p);
    }
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    return out;
  }

  std::string tag_, name_, prefix_, subnet_, host_, profile_;
  int lock_ = -1;  // held while the network lives
};

}  // namespace comap::testing
