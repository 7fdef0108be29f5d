#!/usr/bin/python3
"""The authors' way of building the map, re-run on frames written by bench_mapping.

usage: mapbuilder_reference.py DIR REPEATS

The NeuralCoMapping map builder (env/utils/map_builder.py, depth_utils.py;
read, not copied) projects each depth image to world points with numpy, bins
them into map cells by height (np.digitize over the height bands, one
np.bincount over cell x band in a window around the robot), adds the counts
to the map and thresholds them: a cell is occupied while it holds a point in
the obstacle band, explored once it holds any point below the band's top,
and a frame that sees a cell as floor only clears its earlier counts. There
is no free-space ray casting. Here it runs with comap's camera model, height
band and grid (cells by floor((p - origin) / resolution), where the authors
round on a grid of their own), so that its output can be compared with
comap's cell by cell. Left out: the authors' extra obstacle band below
-20 cm (the simulated floor is flat) and their masking of other robots.

DIR holds what bench_mapping wrote: meta.txt ("key value" lines),
depth.f32 (frames x height x width, metres, 0 = no return) and poses.f64
(frames x 4: x, y, theta, camera height). Writes occupied.u8 and
explored.u8 (grid rows of y) to DIR, and occupied_comap_rules.u8 from an
untimed run under comap's rules (a cross-check, not the authors' way; it
also reads robots.i32, each frame's robot index, and starts.f64, where the
robots stood at the start), and prints the median CPU time of
REPEATS runs over every frame in ms (CPU time, as bench_mapping times comap:
on a shared machine wall time also counts the other jobs), then the number
of points within range.
"""
import math
import os
import sys
import time

import numpy as np


def read_meta(path):
    meta = {}
    with open(path) as f:
        for line in f:
            key, value = line.split()
            meta[key] = float(value)
    return meta


class MapBuilder:
    def __init__(self, m, comap_rules=False):
        # comap_rules, for the untimed cross-check only: comap's three
        # departures from the authors' builder (see main).
        self.comap_rules = comap_rules
        self.surface_step_m = m["surface_step_m"]
        self.body_reach2 = (m["robot_radius_m"] + m["body_margin_m"]) ** 2
        self.body_top = m["robot_height_m"] + m["body_margin_m"]
        self.w, self.h = int(m["width"]), int(m["height"])
        self.fx, self.fy, self.cx, self.cy = m["fx"], m["fy"], m["cx"], m["cy"]
        self.range_m = m["range_m"]
        self.bands = np.array([m["band_lo"], m["band_hi"]])  # z bins: floor, obstacle, above the robot
        self.gw, self.gh = int(m["grid_width"]), int(m["grid_height"])
        self.res, self.ox, self.oy = m["resolution"], m["origin_x"], m["origin_y"]
        # The authors bin in a square window around the robot; this one is wide
        # enough that no point within range falls outside it.
        widest = max(self.cx, self.w - 1 - self.cx) / self.fx
        self.reach = int(math.ceil(self.range_m * math.hypot(1.0, widest) / self.res)) + 1
        u, v = np.meshgrid(np.arange(self.w, dtype=np.float64), np.arange(self.h, dtype=np.float64))
        self.xc = (u - self.cx) / self.fx
        self.yc = (v - self.cy) / self.fy
        self.counts = np.zeros((self.gh, self.gw, 3), dtype=np.int32)
        self.occupied = np.zeros((self.gh, self.gw), dtype=np.uint8)
        self.explored = np.zeros((self.gh, self.gw), dtype=np.uint8)

    def update(self, depth, pose, others=()):
        x, y, theta, cam_h = pose
        d = depth.astype(np.float64)
        valid = (d > 0) & (d <= self.range_m)
        c, s = math.cos(theta), math.sin(theta)
        # Camera (right, down, forward) to world, as comap's mapper does.
        wx = x + d * (c + self.xc * s)
        wy = y + d * (s - self.xc * c)
        wz = cam_h - d * self.yc
        if self.comap_rules:
            for ox, oy in others:
                valid &= ~((wz <= self.body_top) & ((wx - ox) ** 2 + (wy - oy) ** 2 <= self.body_reach2))
            ux, uy = c + self.xc * s, s - self.xc * c
            step = np.where((wz >= self.bands[0]) & (wz <= self.bands[1]), self.surface_step_m, 0.0) / np.hypot(ux, uy)
            wx, wy = wx + step * ux, wy + step * uy
        rx = int(math.floor((x - self.ox) / self.res))
        ry = int(math.floor((y - self.oy) / self.res))
        x1, x2 = max(0, rx - self.reach), min(self.gw, rx + self.reach + 1)
        y1, y2 = max(0, ry - self.reach), min(self.gh, ry + self.reach + 1)
        bx = np.floor((wx - self.ox) / self.res).astype(np.int64) - x1
        by = np.floor((wy - self.oy) / self.res).astype(np.int64) - y1
        bz = np.digitize(wz, self.bands)
        sx, sy = x2 - x1, y2 - y1
        valid &= (bx >= 0) & (bx < sx) & (by >= 0) & (by < sy)
        index = np.where(valid, (by * sx + bx) * 3 + bz, 0)
        flat = np.bincount(index.ravel(), weights=valid.ravel(), minlength=sx * sy * 3).reshape(sy, sx, 3)
        flat = flat.astype(np.int32)
        window = self.counts[y1:y2, x1:x2]
        if not self.comap_rules:
            window[(flat[:, :, 1] == 0) & (flat[:, :, 0] > 0)] = 0  # seen as floor only: earlier counts go
        window += flat
        self.occupied[y1:y2, x1:x2] = window[:, :, 1] > 0
        self.explored[y1:y2, x1:x2] = window[:, :, 0:2].sum(axis=2) > 0
        return int(valid.sum())


def main():
    folder, repeats = sys.argv[1], int(sys.argv[2])
    meta = read_meta(os.path.join(folder, "meta.txt"))
    frames = int(meta["frames"])
    h, w = int(meta["height"]), int(meta["width"])
    depth = np.fromfile(os.path.join(folder, "depth.f32"), dtype=np.float32).reshape(frames, h, w)
    poses = np.fromfile(os.path.join(folder, "poses.f64"), dtype=np.float64).reshape(frames, 4)
    robots = np.fromfile(os.path.join(folder, "robots.i32"), dtype=np.int32)
    starts = np.fromfile(os.path.join(folder, "starts.f64"), dtype=np.float64).reshape(-1, 2)
    if depth.shape[0] != frames or poses.shape[0] != frames or robots.shape[0] != frames:
        sys.exit(f"mapbuilder_reference: {folder} holds fewer than the {frames} frames meta.txt names")
    times = []
    for _ in range(repeats):
        builder = MapBuilder(meta)
        t0 = time.process_time()
        points = 0
        for i in range(frames):
            points += builder.update(depth[i], poses[i])
        times.append(time.process_time() - t0)
    builder.occupied.tofile(os.path.join(folder, "occupied.u8"))
    builder.explored.tofile(os.path.join(folder, "explored.u8"))
    # Untimed: the same frames under comap's rules (obstacle points stepped
    # into their surface, points on other robots' bodies, where they last
    # were seen, left out, occupied cells never cleared), to show that these
    # three make the difference between the two maps.
    cross = MapBuilder(meta, comap_rules=True)
    last = [tuple(p) for p in starts]
    for i in range(frames):
        r = robots[i]
        last[r] = (poses[i][0], poses[i][1])
        cross.update(depth[i], poses[i], [p for j, p in enumerate(last) if j != r])
    cross.occupied.tofile(os.path.join(folder, "occupied_comap_rules.u8"))
    print(f"{sorted(times)[len(times) // 2] * 1e3:.3f} {points}")


if __name__ == "__main__":
    main()
