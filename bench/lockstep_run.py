"""One seeded lockstep run of comap's three services, timed the same way by
every benchmark that compares how they are started (bench_containers.py,
bench_security.py): from starting the services to the simulator's log line
that the episode is over, by the services' spdlog time stamps (this
machine's one wall clock), so start-up and discovery are in it."""
import datetime
import os
import re
import statistics
import subprocess
import time

STAMP = re.compile(r"^\[(\d\d):(\d\d):(\d\d)\.(\d{3})\]")


def services(scene, seed, domain):
    """The three services' argv (program first) for the run."""
    common = ["--domain", str(domain), "--log-level", "info"]
    return {
        "mapping": ["comap-mapping", *common],
        "planner": ["comap-planner", "--planner", "coscan", "--seed", str(seed), *common],
        "sim": ["comap-sim", "--scene", scene, "--seed", str(seed), *common],
    }


def seconds_of_day(line):
    m = STAMP.match(line)
    if not m:
        return None
    h, mi, s, ms = (int(g) for g in m.groups())
    return ((h * 60 + mi) * 60 + s) + ms / 1000.0


def timed_run(commands, workdir, tag, env=None, limit_s=600):
    """Starts each service's command (name -> argv), waits for the episode's
    end, stops them; the seconds it took and the episode's steps."""
    procs, logs = [], {}
    start = datetime.datetime.now()
    t0 = (start.hour * 60 + start.minute) * 60 + start.second + start.microsecond / 1e6
    for name, command in commands.items():
        logs[name] = os.path.join(workdir, f"{name}-{tag}.log")
        procs.append(subprocess.Popen(command, stdout=open(logs[name], "w"), stderr=subprocess.STDOUT, env=env))
    deadline = time.time() + limit_s
    end = steps = None
    while end is None and time.time() < deadline:
        time.sleep(0.2)
        with open(logs["sim"]) as f:
            for line in f:
                if "episode over at step" in line:
                    end = seconds_of_day(line)
                    steps = int(re.search(r"episode over at step (\d+)", line).group(1))
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
    if end is None:
        raise SystemExit(f"no episode end within {limit_s} s: see {logs['sim']}")
    return (end - t0) % 86400, steps


def print_table(rows, what, anchor, other, ratio, repeats, seed, extra=""):
    """The Markdown table of `rows` (scene, steps {False, True}, times
    {False, True}): the anchor's (False) and the other's (True) median
    seconds with every run in brackets, and other / anchor."""
    print(f"| scene | steps ({what}) | {anchor} | {other} | {ratio} |")
    print("|---|---|---|---|---|")
    for scene, steps, times in rows:
        a, o = statistics.median(times[False]), statistics.median(times[True])
        print(f"| {scene} | {steps[False]}, {steps[True]} | {a:.2f} ({', '.join(f'{t:.2f}' for t in times[False])}) | "
              f"{o:.2f} ({', '.join(f'{t:.2f}' for t in times[True])}) | {o / a:.2f} |")
    print(f"\nmedians of {repeats} runs each, taking turns; seed {seed}, coscan, lockstep{extra}")
