#!/usr/bin/python3
"""What DDS Security costs a run: the same seeded lockstep run (comap-sim,
comap-mapping, comap-planner with coscan) as three processes on this host,
once on deploy/profiles/loopback.xml and once on the secure profiles that
deploy/security/make-fleet-security makes from it (PKI-DH authentication,
access control on every topic, discovery and data encrypted with AES-GCM,
submessages signed), taking turns.

The wall time is from starting the three services to the simulator's log
line that the episode is over (its spdlog time stamps, this machine's one
wall clock): start-up, discovery (with security: the authentication
handshakes) and every step's messages.

    bench_security.py BIN_DIR [--repeats 3] [--scenes gibson-small:1,mp3d-middle:1]
"""
import argparse
import fcntl
import os
import subprocess
import tempfile

import lockstep_run

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
LOOPBACK = os.path.join(ROOT, "deploy", "profiles", "loopback.xml")
MAKE_KEYS = os.path.join(ROOT, "deploy", "security", "make-fleet-security")


def lease_domain(first=150, last=200):
    """A DDS domain no test or benchmark of this machine holds: the flock
    that comap::dds::DomainLease takes, on the same file."""
    for d in range(first, last + 1):
        f = open(f"/tmp/comap-dds-domain-{d}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return d, f
        except OSError:
            f.close()
    raise SystemExit(f"every DDS domain in {first}..{last} is held")


def run_once(bin_dir, scene, seed, domain, profiles, workdir):
    """Seconds from the start of the services to the episode's end, and its steps."""
    commands = {name: [os.path.join(bin_dir, argv[0]), *argv[1:], "--profile", profiles[name]]
                for name, argv in lockstep_run.services(scene, seed, domain).items()}
    return lockstep_run.timed_run(commands, workdir, f"{domain}-{len(os.listdir(workdir))}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bin_dir")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenes", default="gibson-small:1,mp3d-middle:1")
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()
    workdir = tempfile.mkdtemp(prefix="comap-bench-security-")
    keys = os.path.join(workdir, "keys")
    subprocess.run([MAKE_KEYS, keys], check=True, stdout=subprocess.DEVNULL)
    plain = {name: LOOPBACK for name in ("sim", "mapping", "planner")}
    secure = {name: os.path.join(keys, name, "profile.xml") for name in plain}
    domain, lock = lease_domain()
    rows = []
    for scene in args.scenes.split(","):
        times = {False: [], True: []}
        steps = {}
        for _ in range(args.repeats):
            for with_security in (False, True):
                s, n = run_once(args.bin_dir, scene, args.seed, domain, secure if with_security else plain, workdir)
                times[with_security].append(s)
                steps[with_security] = n
        rows.append((scene, steps, times))
    lock.close()
    lockstep_run.print_table(rows, "plain, secure", "loopback.xml s", "secure profiles s",
                             "secure / plain", args.repeats, args.seed,
                             f", domain {domain}")

if __name__ == "__main__":
    main()
