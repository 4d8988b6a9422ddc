#!/usr/bin/env python3
"""Where a trajectory's error against a TUM RGB-D ground truth comes from.

Usage: bench/tum_pose_error.py ESTIMATE.tum GROUNDTRUTH.txt [--offsets MS ...]

ESTIMATE.tum is a trajectory dpba wrote (camera-to-world, TUM format),
GROUNDTRUTH.txt the benchmark's motion capture at 100 Hz. Prints

- the ATE (Sim(3) Umeyama alignment, eq. 14) against the ground truth
  interpolated at each stamp + delta, for each offset delta (ms; default
  -40 to 40 in steps of 5): a clock offset between the motion capture and
  the camera shows as a minimum away from 0;
- the correlation of each keyframe's position error (at delta 0) with the
  ground truth's angular and linear speed there, and the mean error in
  quartiles of the angular speed: a rolling shutter or motion blur shows
  as errors growing with the speed;
- the coupling of the errors of consecutive keyframes' relative poses (in
  the first one's camera frame, the estimate scaled by the alignment):
  the correlation and the slope of the translation error across the view
  (x, y) against the rotation error about the other image axis. The
  points at distance Z stay where they are in the image under a shift
  dt_x = -Z dth_y or dt_y = Z dth_x; slopes of -Z and Z, Z near the
  scene's distance, say the error lies along that rotation-translation
  ambiguity.
"""
import argparse
import sys

import numpy as np


def read_tum(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            rows.append([float(x) for x in line.split()[:8]])
    a = np.array(rows)
    a[:, 4:8] /= np.linalg.norm(a[:, 4:8], axis=1, keepdims=True)
    return a[np.argsort(a[:, 0])]


def quat_to_matrix(q):  # x y z w
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def slerp(q0, q1, s):
    if np.dot(q0, q1) < 0:
        q1 = -q1
    d = np.clip(np.dot(q0, q1), -1.0, 1.0)
    angle = np.arccos(d)
    if angle < 1e-9:
        return q0
    return (np.sin((1 - s) * angle) * q0 + np.sin(s * angle) * q1) / np.sin(angle)


def interpolate(gt, t):
    """Position and world_from_cam rotation of the ground truth at t."""
    k = np.searchsorted(gt[:, 0], t)
    if k == 0 or k >= len(gt):
        return None
    t0, t1 = gt[k - 1, 0], gt[k, 0]
    s = (t - t0) / (t1 - t0)
    p = (1 - s) * gt[k - 1, 1:4] + s * gt[k, 1:4]
    q = slerp(gt[k - 1, 4:8], gt[k, 4:8], s)
    return p, quat_to_matrix(q)


def umeyama_sim3(source, target):
    """s, R, t minimising |target - (s R source + t)|."""
    mu_s, mu_t = source.mean(0), target.mean(0)
    xs, xt = source - mu_s, target - mu_t
    cov = xt.T @ xs / len(source)
    u, d, vt = np.linalg.svd(cov)
    sign = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        sign[2, 2] = -1
    rotation = u @ sign @ vt
    variance = (xs ** 2).sum() / len(source)
    scale = np.trace(np.diag(d) @ sign) / variance
    return scale, rotation, mu_t - scale * rotation @ mu_s


def pose_errors(estimate, gt, offset):
    """Per keyframe the position error (m) after the Sim(3) alignment of the
    positions and the rotation error (deg)."""
    pairs = [(row, interpolate(gt, row[0] + offset)) for row in estimate]
    pairs = [(row, g) for row, g in pairs if g is not None]
    source = np.array([row[1:4] for row, g in pairs])
    target = np.array([g[0] for row, g in pairs])
    s, rotation, t = umeyama_sim3(source, target)
    position = np.linalg.norm((s * (rotation @ source.T)).T + t - target, axis=1)
    # The rotations are aligned on their own (the chordal mean of
    # R_gt R_est^T): the positions span too little to fix the rotation.
    mean = sum(g[1] @ quat_to_matrix(row[4:8]).T for row, g in pairs)
    u, _, vt = np.linalg.svd(mean)
    rotation = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    angle = []
    for row, g in pairs:
        relative = g[1].T @ rotation @ quat_to_matrix(row[4:8])
        angle.append(np.degrees(np.arccos(np.clip((np.trace(relative) - 1) / 2,
                                                  -1, 1))))
    return position, np.array(angle)


def speeds(gt, t, half_window=0.02):
    """Angular (deg/s) and linear (m/s) speed of the ground truth at t."""
    before, after = interpolate(gt, t - half_window), interpolate(gt, t + half_window)
    if before is None or after is None:
        return np.nan, np.nan
    relative = before[1].T @ after[1]
    angle = np.degrees(np.arccos(np.clip((np.trace(relative) - 1) / 2, -1, 1)))
    return (angle / (2 * half_window),
            np.linalg.norm(after[0] - before[0]) / (2 * half_window))


def log_so3(rotation):
    angle = np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1))
    axis = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0],
                     rotation[1, 0] - rotation[0, 1]]) / 2
    return axis * (angle / np.sin(angle) if angle > 1e-9 else 1.0)


def relative_pose_errors(estimate, gt):
    """Per consecutive pair: rotation error (rad) and translation error of
    the second pose in the first's camera frame."""
    truth = [interpolate(gt, row[0]) for row in estimate]
    centres = estimate[:, 1:4]
    scale, _, _ = umeyama_sim3(centres, np.array([g[0] for g in truth]))
    rotations = [quat_to_matrix(row[4:8]) for row in estimate]
    rotation_errors, translation_errors = [], []
    for i in range(len(estimate) - 1):
        (centre_i, rotation_i), (centre_j, rotation_j) = truth[i], truth[i + 1]
        rotation_errors.append(log_so3((rotation_i.T @ rotation_j).T @
                                       rotations[i].T @ rotations[i + 1]))
        translation_errors.append(
            scale * rotations[i].T @ (centres[i + 1] - centres[i]) -
            rotation_i.T @ (centre_j - centre_i))
    return np.array(rotation_errors), np.array(translation_errors)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("estimate")
    parser.add_argument("groundtruth")
    parser.add_argument("--offsets", type=float, nargs="*",
                        default=list(range(-40, 45, 5)), help="ms")
    args = parser.parse_args()
    estimate, gt = read_tum(args.estimate), read_tum(args.groundtruth)
    print("offset_ms,ate_mm,rotation_rmse_deg")
    for offset in args.offsets:
        position, angle = pose_errors(estimate, gt, 1e-3 * offset)
        print(f"{offset:g},{1e3 * np.sqrt((position ** 2).mean()):.3f},"
              f"{np.sqrt((angle ** 2).mean()):.4f}")
    errors, angles = pose_errors(estimate, gt, 0.0)
    speed = np.array([speeds(gt, row[0]) for row in estimate])
    valid = np.isfinite(speed[:, 0])
    angular, linear = speed[valid, 0], speed[valid, 1]
    err, ang = errors[valid], angles[valid]
    print(f"corr(error, angular speed) {np.corrcoef(err, angular)[0, 1]:.3f}, "
          f"corr(error, linear speed) {np.corrcoef(err, linear)[0, 1]:.3f}, "
          f"corr(rotation error, angular speed) "
          f"{np.corrcoef(ang, angular)[0, 1]:.3f}")
    print("angular_speed_deg_s,keyframes,mean_error_mm,mean_rotation_error_deg")
    edges = np.quantile(angular, [0, 0.25, 0.5, 0.75, 1.0])
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (angular >= lo) & (angular <= hi)
        print(f"{lo:.0f}-{hi:.0f},{inside.sum()},{1e3 * err[inside].mean():.3f},"
              f"{ang[inside].mean():.4f}")
    rotation_errors, translation_errors = relative_pose_errors(estimate, gt)
    print("consecutive keyframes: RMS rotation error (deg) "
          f"{np.degrees(np.sqrt((rotation_errors ** 2).mean())):.3f}, RMS "
          f"translation error (mm) "
          f"{1e3 * np.sqrt((translation_errors ** 2).sum(1).mean()):.3f}")
    for name, rotation, translation in (
            ("dt_x against dth_y", rotation_errors[:, 1], translation_errors[:, 0]),
            ("dt_y against dth_x", rotation_errors[:, 0], translation_errors[:, 1])):
        slope = np.dot(rotation, translation) / np.dot(rotation, rotation)
        print(f"  {name}: correlation {np.corrcoef(rotation, translation)[0, 1]:.3f}, "
              f"slope {slope:.2f} m")


if __name__ == "__main__":
    sys.exit(main())
