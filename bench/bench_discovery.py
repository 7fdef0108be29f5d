#!/usr/bin/python3
"""Discovery across two hosts, with multicast and with the Fast DDS Discovery
Server: how long a fleet takes to assemble. Two network namespaces joined by
a veth pair stand for the hosts (as tests/two_hosts.hpp makes them; needs
root). Host A runs comap-sim (real time at 50 steps/s, no robots of its own,
mp3d-large:1); host B runs comap-mapping, comap-planner (greedy) and N
comap-robot processes, each a participant of its own. Every process starts
at once, on deploy/profiles/lan.xml; with the Discovery Server,
fast-discovery-server runs on host A, there is no multicast route, and every
participant is its client (ROS_DISCOVERY_SERVER).

The time measured runs from the start of the processes to the simulator's
log line that the last robot joined (its spdlog time stamps, this machine's
one wall clock): process start-up, discovery of the services and of every
robot, and up to a step (20 ms) of waiting for the simulator to take the
robot in. The start-up is the same in both modes.

    bench_discovery.py BIN_DIR [--robots 3,32] [--repeats 3]
"""
import argparse
import datetime
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "deploy", "profiles", "lan.xml")
SERVER = "/usr/bin/fast-discovery-server"
HOSTS = ("comap-bench-a", "comap-bench-b")
LINKS = ("cmbencha", "cmbenchb")
ADDRESSES = ("10.214.0.1", "10.214.0.2")


def sh(command):
    subprocess.run(command, shell=True, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


def make_hosts(multicast):
    remove_hosts()
    for ns in HOSTS:
        sh(f"ip netns add {ns}")
    sh(f"ip link add {LINKS[0]} type veth peer name {LINKS[1]}")
    for ns, link, address in zip(HOSTS, LINKS, ADDRESSES):
        sh(f"ip link set {link} netns {ns}")
        sh(f"ip -n {ns} addr add {address}/24 dev {link}")
        sh(f"ip -n {ns} link set {link} up")
        sh(f"ip -n {ns} link set lo up")
        if multicast:
            sh(f"ip -n {ns} route add 224.0.0.0/4 dev {link}")


def remove_hosts():
    for ns in HOSTS:
        subprocess.run(["ip", "netns", "delete", ns], stderr=subprocess.DEVNULL)
    # `ip netns add` made it a mount point; unmounted when empty (refused while a namespace is in it)
    subprocess.run(["umount", "/run/netns"], stderr=subprocess.DEVNULL)


def joined_times(log, day):
    """The wall-clock times of the simulator's "robot ... joined" lines."""
    times = []
    for line in open(log):
        m = re.match(r"\[(\d\d):(\d\d):(\d\d)\.(\d\d\d)\].*robot '\S+' joined", line)
        if m:
            h, mi, s, ms = (int(g) for g in m.groups())
            times.append(datetime.datetime.combine(day, datetime.time(h, mi, s, ms * 1000)).timestamp())
    return times


def assemble(bin_dir, robots, server, work):
    """Seconds from starting every process to the last robot's joining."""
    make_hosts(multicast=not server)
    env = dict(os.environ, COMAP_DDS_PROFILE=PROFILE)
    env.pop("ROS_DISCOVERY_SERVER", None)
    if server:
        env["ROS_DISCOVERY_SERVER"] = f"{ADDRESSES[0]}:11811"
    processes = []

    def start(host, name, argv):
        log = open(os.path.join(work, name + ".log"), "w")
        processes.append(subprocess.Popen(["ip", "netns", "exec", HOSTS[host]] + argv, env=env, stdout=log,
                                          stderr=subprocess.STDOUT))

    domain = ["--domain", "7"]
    try:
        if server:
            start(0, "server", [SERVER, "-i", "0", "-l", ADDRESSES[0], "-p", "11811"])
            time.sleep(0.5)  # the server listens before the clients look for it
        t0 = time.time()
        day = datetime.date.today()
        start(0, "sim", [f"{bin_dir}/comap-sim", *domain, "--scene", "mp3d-large:1", "--robots", "0", "--mode", "realtime",
                         "--rate-hz", "50", "--seed", "1"])
        start(1, "mapping", [f"{bin_dir}/comap-mapping", *domain, "--best-effort"])
        start(1, "planner", [f"{bin_dir}/comap-planner", *domain, "--planner", "greedy", "--realtime"])
        for k in range(robots):
            start(1, f"robot-{k}", [f"{bin_dir}/comap-robot", *domain, "--id", f"r{k}", "--log-level", "warn"])
        sim_log = os.path.join(work, "sim.log")
        deadline = time.time() + 180
        while time.time() < deadline:
            joined = joined_times(sim_log, day)
            if len(joined) >= robots:
                return max(joined) - t0
            time.sleep(0.2)
        raise SystemExit(f"bench_discovery: {len(joined_times(sim_log, day))} of {robots} robots joined in 180 s "
                         f"(logs in {work})")
    finally:
        for p in reversed(processes):
            p.terminate()
        for p in processes:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        remove_hosts()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bin_dir")
    parser.add_argument("--robots", default="3,32", help="fleet sizes, comma-separated")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if os.geteuid() != 0:
        sys.exit("bench_discovery: network namespaces need root")
    if not os.path.exists(SERVER):
        sys.exit(f"bench_discovery: no {SERVER} (fastdds-tools; ./dev installs it)")
    bin_dir = os.path.abspath(args.bin_dir)
    print("A fleet assembling across two hosts (network namespaces, a veth pair), lan.xml; seconds from starting\n"
          "every process to the last robot's joining, median and range of the repeats\n")
    print("| robots (comap-robot processes) | multicast discovery | Discovery Server, no multicast route | ratio |")
    print("|---|---|---|---|")
    for robots in (int(n) for n in args.robots.split(",")):
        medians = []
        cells = []
        for server in (False, True):
            times = []
            for _ in range(args.repeats):
                work = tempfile.mkdtemp(prefix="comap-bench-discovery-")
                times.append(assemble(bin_dir, robots, server, work))
                shutil.rmtree(work, ignore_errors=True)
            times.sort()
            medians.append(times[len(times) // 2])
            cells.append(f"{medians[-1]:.2f} ({times[0]:.2f}-{times[-1]:.2f})")
        print(f"| {robots} | {cells[0]} | {cells[1]} | {medians[1] / medians[0]:.2f} |", flush=True)


if __name__ == "__main__":
    main()
