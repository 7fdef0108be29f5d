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
import datetime
import os
import re
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CONF = os.path.join(ROOT, "deploy", "podman", "containers.conf")
LOOPBACK = os.path.join(ROOT, "deploy", "profiles", "loopback.xml")
NETWORK = "comap-bench-containers"
IMAGE = "comap:latest"
STAMP = re.compile(r"^\[(\d\d):(\d\d):(\d\d)\.(\d{3})\]")


def podman(*args, check=True):
    return subprocess.run(["podman", *args], check=check, capture_output=True, text=True).stdout.strip()


def stamp(line):
    m = STAMP.match(line)
    if not m:
        return None
    h, mi, s, ms = (int(g) for g in m.groups())
    return ((h * 60 + mi) * 60 + s) + ms / 1000.0


def run_once(bin_dir, scene, seed, domain, in_containers, workdir):
    """Seconds from the start of the services to the episode's end, and its steps."""
    services = {
        "mapping": ["comap-mapping"],
        "planner": ["comap-planner", "--planner", "coscan", "--seed", str(seed)],
        "sim": ["comap-sim", "--scene", scene, "--seed", str(seed)],
    }
    procs, logs = [], {}
    start = datetime.datetime.now()
    t0 = (start.hour * 60 + start.minute) * 60 + start.second + start.microsecond / 1e6
    for name, argv in services.items():
        argv = argv + ["--domain", str(domain), "--log-level", "info"]
        log = os.path.join(workdir, f"{name}-{domain}.log")
        logs[name] = log
        if in_containers:
            command = ["podman", "run", "--rm", "--name", f"{NETWORK}-{name}", "--network", NETWORK, IMAGE, *argv]
            env = dict(os.environ, CONTAINERS_CONF=CONF)
        else:
            command = [os.path.join(bin_dir, argv[0]), *argv[1:]]
            env = dict(os.environ, COMAP_DDS_PROFILE=LOOPBACK)
        procs.append(subprocess.Popen(command, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env))
    deadline = time.time() + 600
    end = steps = None
    while end is None and time.time() < deadline:
        time.sleep(0.2)
        with open(logs["sim"]) as f:
            for line in f:
                if "episode over at step" in line:
                    end = stamp(line)
                    steps = int(re.search(r"episode over at step (\d+)", line).group(1))
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
    if in_containers:
        for name in services:
            podman("rm", "-f", "-t", "2", f"{NETWORK}-{name}", check=False)
    if end is None:
        raise SystemExit(f"no episode end within 600 s: see {logs['sim']}")
    return (end - t0) % 86400, steps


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
    print("| scene | steps (host, containers) | host processes s (loopback.xml) | containers s (lan.xml on a bridge) | containers / host |")
    print("|---|---|---|---|---|")
    for scene, steps, times in rows:
        h, c = statistics.median(times[False]), statistics.median(times[True])
        print(f"| {scene} | {steps[False]}, {steps[True]} | {h:.2f} ({', '.join(f'{t:.2f}' for t in times[False])}) | "
              f"{c:.2f} ({', '.join(f'{t:.2f}' for t in times[True])}) | {c / h:.2f} |")
    print(f"\nmedians of {args.repeats} runs each, taking turns; seed {args.seed}, coscan, lockstep")


if __name__ == "__main__":
    main()
