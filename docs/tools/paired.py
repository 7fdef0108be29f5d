#!/usr/bin/env python3
"""Spread and paired differences of the steps in comap eval's results.json files.

  docs/tools/paired.py RESULTS.json [RESULTS.json ...]           mean ± s.d. per planner and bin
  docs/tools/paired.py --vs A:FILE_A B:FILE_B                     A against B on the same episodes

The paired form matches episodes by (scene, episode index): comap eval starts
episode e of a scene from the same spawns for every planner and every run
with the same --seed, so two runs (two models, say) pair up too. It prints,
per size bin, the mean of steps_A / steps_B - 1 with a 95 % confidence
interval (normal approximation, 1.96 s.d. / sqrt(n)). Bins are the suite's
(gibson-like: 35 and 70 m², mp3d-like: 100 and 300 m²), then all episodes."""
import json
import statistics as st
import sys


def bins(suite):
    """The suite's size bins, then all episodes together."""
    edges = (100, 300) if suite == "mp3d-like" else (35, 70)
    return [(0, edges[0], "small"), (edges[0], edges[1], "middle"), (edges[1], float("inf"), "large"),
            (0, float("inf"), "all")]


def load(path):
    try:
        with open(path) as f:
            d = json.load(f)
        return d, d["config"]["eval"].get("suite", "")
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"{path}: not a results.json of comap eval ({e})")


def spread(path):
    d, suite = load(path)
    print(f"{path}:")
    for p in d["config"]["eval"]["planners"]:
        cells = []
        for lo, hi, name in bins(suite):
            e = [x for x in d["episodes"] if x["planner"] == p and lo <= x["scene_area_m2"] < hi]
            if not e:
                cells.append(f"{name} -")
                continue
            s = [x["steps"] for x in e]
            c = [x["coverage_pct"] for x in e]
            cells.append(f"{name} {st.mean(c):.1f} % in {st.mean(s):.1f} ± {st.pstdev(s):.1f} (n={len(e)})")
        print(f"  {p}: " + " | ".join(cells))


def episodes(spec):
    planner, _, path = spec.partition(":")
    d, suite = load(path)
    return {(x["scene"], x["episode"]): x for x in d["episodes"] if x["planner"] == planner}, suite


def paired(a_spec, b_spec):
    a, suite = episodes(a_spec)
    b, _ = episodes(b_spec)
    cells = []
    for lo, hi, name in bins(suite):
        r = [a[k]["steps"] / b[k]["steps"] - 1 for k in a if k in b and lo <= a[k]["scene_area_m2"] < hi]
        if len(r) < 2:
            cells.append(f"{name} -")
            continue
        m, ci = st.mean(r), 1.96 * st.stdev(r) / len(r) ** 0.5
        cells.append(f"{name} {100 * m:+.1f} % [{100 * (m - ci):+.1f}, {100 * (m + ci):+.1f}] (n={len(r)})")
    print(f"{a_spec} vs {b_spec}: " + " | ".join(cells))


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
    elif args[0] == "--vs" and len(args) == 3:
        paired(args[1], args[2])
    else:
        for path in args:
            spread(path)
