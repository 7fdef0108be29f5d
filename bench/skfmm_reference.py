#!/usr/bin/python3
"""scikit-fmm on a grid written by bench_fmm, the way the authors' planner calls it.

usage: skfmm_reference.py GRID.bin DIST.bin REPEATS
GRID.bin: int32 width, int32 height, int32 source x, int32 source y, then
width*height bytes of the passable mask (row-major, y rows). Writes float32
distances in cells (inf where unreachable) and prints the median time in ms.
"""
import sys
import time

import numpy as np
import skfmm


def main():
    grid, out, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
    raw = open(grid, "rb").read()
    w, h, sx, sy = np.frombuffer(raw[:16], dtype=np.int32)
    mask = np.frombuffer(raw[16:], dtype=np.uint8).reshape(h, w).astype(bool)
    phi = np.ones((h, w))
    phi[sy, sx] = 0  # the zero contour through the source's centre, as in the authors' code
    phi = np.ma.MaskedArray(phi, mask=~mask)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        d = skfmm.distance(phi, dx=1)
        times.append(time.perf_counter() - t0)
    dist = np.ma.filled(d.astype(np.float32), np.inf)
    dist[~mask] = np.inf
    dist.astype(np.float32).tofile(out)
    print(f"{sorted(times)[len(times) // 2] * 1e3:.3f}")


if __name__ == "__main__":
    main()
