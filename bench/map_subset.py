#!/usr/bin/env python3
"""A part of a dpba map, for testing where the cost's minimum comes from.

Usage: bench/map_subset.py MAP OUT_MAP [--rows LO HI] [--max-radius PX]
                           [--angular-speed LO HI --groundtruth GT.txt]
                           [--fraction F]

--rows keeps the observations whose host pixel and whose projection into
the target (at the map's poses) both lie in image rows [LO, HI): under a
rolling shutter the rows are exposed at different times, so a band of rows
sees the camera at nearly one time. --max-radius keeps those within PX of
the principal point, where the lens distortion is small. --angular-speed keeps the keyframes
where the ground truth (a TUM trajectory at 100 Hz) turns at LO to HI
deg/s, with the points they host and their observations. --fraction keeps
a random fraction F of the observations (seed 1), the control for a subset
of that size. OUT_MAP links the
images of MAP and has no loops.
"""
import argparse
import csv
import os
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tum_pose_error import quat_to_matrix, read_tum, speeds  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


def read_camera(map_dir):
    camera = {}
    for line in open(os.path.join(map_dir, "map.yaml")):
        key, _, value = line.strip().partition(":")
        if key in ("model", "width", "height", "intrinsics", "distortion"):
            camera[key] = value.strip()
    if camera["model"] not in ("radtan", "pinhole"):
        sys.exit("map_subset.py: only pinhole and radtan cameras")
    parse = lambda s: [float(x) for x in s.strip("[]").split(",") if x.strip()]
    k = parse(camera["intrinsics"])
    d = parse(camera["distortion"]) + [0.0] * 5
    return k, d[:5]


def distort(k, d, x, y):
    k1, k2, p1, p2, k3 = d
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return k[0] * xd + k[2], k[1] * yd + k[3]


def bearing(k, d, u, v):
    """Unit bearing of pixel (u, v), the distortion inverted by Newton."""
    target = np.array([(u - k[2]) / k[0], (v - k[3]) / k[1]])
    x = target.copy()
    for _ in range(20):
        f = np.array(distort([1, 1, 0, 0], d, x[0], x[1])) - target
        h = 1e-7
        jx = (np.array(distort([1, 1, 0, 0], d, x[0] + h, x[1])) - target - f) / h
        jy = (np.array(distort([1, 1, 0, 0], d, x[0], x[1] + h)) - target - f) / h
        x -= np.linalg.solve(np.column_stack([jx, jy]), f)
    ray = np.array([x[0], x[1], 1.0])
    return ray / np.linalg.norm(ray)


def inside(args, k, u, v):
    """Whether pixel (u, v) is in the --rows band and the --max-radius."""
    if args.rows and not args.rows[0] <= v < args.rows[1]:
        return False
    return not args.max_radius or np.hypot(u - k[2], v - k[3]) <= args.max_radius


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("map")
    parser.add_argument("out")
    parser.add_argument("--rows", type=float, nargs=2)
    parser.add_argument("--max-radius", type=float)
    parser.add_argument("--angular-speed", type=float, nargs=2)
    parser.add_argument("--groundtruth")
    parser.add_argument("--fraction", type=float)
    args = parser.parse_args()
    k, d = read_camera(args.map)
    frame_header, frames = read_csv(os.path.join(args.map, "frames.csv"))
    point_header, points = read_csv(os.path.join(args.map, "points.csv"))
    obs_header, observations = read_csv(os.path.join(args.map, "observations.csv"))

    if args.angular_speed:
        gt = read_tum(args.groundtruth)
        lo, hi = args.angular_speed
        frames = [f for f in frames if lo <= speeds(gt, float(f[1]))[0] < hi]
    # world_from_cam of each kept frame
    pose = {}
    for f in frames:
        t = np.array([float(x) for x in f[3:6]])
        pose[f[0]] = (quat_to_matrix(np.array([float(x) for x in f[6:10]])), t)
    points = [p for p in points if p[1] in pose]
    point_by_id = {p[0]: p for p in points}
    kept = []
    random = np.random.default_rng(1)
    for point_id, target in observations:
        if args.fraction and random.random() >= args.fraction:
            continue
        if point_id not in point_by_id or target not in pose:
            continue
        if args.rows or args.max_radius:
            _, host, u, v, inv_dist = point_by_id[point_id]
            u, v = float(u), float(v)
            rotation, centre = pose[host]
            world = rotation @ (bearing(k, d, u, v) / float(inv_dist)) + centre
            rotation, centre = pose[target]
            cam = rotation.T @ (world - centre)
            u_target, v_target = distort(k, d, cam[0] / cam[2], cam[1] / cam[2])
            if not all(inside(args, k, u, v) for u, v in
                       ((u, v), (u_target, v_target))):
                continue
        kept.append([point_id, target])

    os.makedirs(args.out, exist_ok=True)
    write_csv(os.path.join(args.out, "frames.csv"), frame_header, frames)
    write_csv(os.path.join(args.out, "points.csv"), point_header, points)
    write_csv(os.path.join(args.out, "observations.csv"), obs_header, kept)
    with open(os.path.join(args.map, "map.yaml")) as f, \
            open(os.path.join(args.out, "map.yaml"), "w") as out:
        out.writelines(line for line in f if not line.startswith("loops:"))
    shutil.copy(os.path.join(args.map, "groundtruth.tum"), args.out)
    images = os.path.join(args.out, "images")
    if not os.path.exists(images):
        os.symlink(os.path.abspath(os.path.join(args.map, "images")), images)
    print(f"map_subset.py: {len(frames)} frames, {len(points)} points, "
          f"{len(kept)} of {len(observations)} observations")


if __name__ == "__main__":
    sys.exit(main())
