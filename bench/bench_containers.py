#!/usr/bin/python3
"""comap's container image against processes on the host: the same seeded
lockstep run (comap-sim, comap-mapping, comap-planner with coscan, gibson-small:1
and mp3d-middle:1) with each service in a container of comap:latest on a
bridge network of the benchmark's own, and as three processes on the host,
taking turns. Also the image's size and a container's start (podman run of
`comap --version`, start to exit).

The run's wall time is from starting the three services to the simulator's
log line that the episode is over (its spdlog time stamps, this machine's one
wall clock); it includes the services' start-up and discovery. On the host
the services use deploy/profiles/loopback.xml, as `comap up` starts them; in
the containers the image's lan.xml (UDP on the bridge, no shared memory
across containers): the rows say so. Needs root, podman and the image
(./dev image).

    bench_containers.py BIN_DIR [--repeats 3] [--scenes gibson-small:1,mp3d-middle:1]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import lockstep_run

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CONF = os.path.join(ROOT, "deploy", "podman", "containers.conf")
LOOPBACK = os.path.join(ROOT, "deploy", "profiles", "loopback.xml")
NETWORK = "comap-bench-containers"
IMAGE = "comap:latest"


def podman(*args, check=True):
    return subprocess.run(["podman", *args], check=check, capture_output=True, text=True).stdout.strip()


def run_once(bin_dir, scene, seed, domain, in_containers, workdir):
    """Seconds from the start of the services to the episode's end, and its steps."""
    commands = {}
    for name, argv in lockstep_run.services(scene, seed, domain).items():
        if in_containers:
            commands[name] = ["podman", "run", "--rm", "--name", f"{NETWORK}-{name}", "--network", NETWORK, IMAGE, *argv]
        else:
            commands[name] = [os.path.join(bin_dir, argv[0]), *argv[1:]]
    env = dict(os.environ, CONTAINERS_CONF=CONF) if in_containers else dict(os.environ, COMAP_DDS_PROFILE=LOOPBACK)
    try:
        return lockstep_run.timed_run(commands, workdir, str(domain), env=env)
    finally:
        if in_containers:
            for name in commands:
                podman("rm", "-f", "-t", "2", f"{NETWORK}-{name}", check=False)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bin_dir")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenes", default="gibson-small:1,mp3d-middle:1")
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()
    if os.geteuid() != 0:
        raise SystemExit("bench_containers.py runs podman as root")
    os.environ["CONTAINERS_CONF"] = CONF
    size = int(podman("image", "inspect", IMAGE, "--format", "{{.Size}}"))
    starts = []
    for _ in range(5):
        t = time.time()
        podman("run", "--rm", IMAGE, "comap", "--version")
        starts.append(time.time() - t)
    podman("network", "rm", "-f", NETWORK, check=False)
    podman("network", "create", "--subnet", "10.214.50.0/24", NETWORK)
    workdir = tempfile.mkdtemp(prefix="comap-bench-containers-")
    rows = []
    try:
        domain = 150
        for scene in args.scenes.split(","):
            times = {True: [], False: []}
            steps = {}
            for _ in range(args.repeats):
                for in_containers in (False, True):
                    domain += 1
                    s, n = run_once(args.bin_dir, scene, args.seed, domain, in_containers, workdir)
                    times[in_containers].append(s)
                    steps[in_containers] = n
            rows.append((scene, steps, times))
    finally:
        podman("network", "rm", "-f", NETWORK, check=False)
    print(f"image {IMAGE}: {size / 2**30:.2f} GiB; podman run of `comap --version`, start to exit: "
          f"median {statistics.median(starts):.2f} s of 5 ({', '.join(f'{s:.2f}' for s in starts)})")
    print()
    lockstep_run.print_table(rows, "host, containers", "host processes s (loopback.xml)",
                             "containers s (lan.xml on a bridge)", "containers / host", args.repeats, args.seed)

if __name__ == "__main__":
    main()
