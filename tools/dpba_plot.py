#!/usr/bin/python3
"""Plot the convergence and the trajectories of a dpba run.

Usage:
    dpba_plot.py OUTPUT_DIR [--groundtruth FILE] [--out DIR] [--format png]
                 [--print-ate]

OUTPUT_DIR is the output folder of a run. The script reads
  convergence.csv           stage,iteration,wall_time_s,global_cost,local_cost,
                            rho,ate,cpu_time_s,local_iterations,
                            successful_local_steps,clusters_without_step,
                            consensus_rotation,consensus_translation_m (all
                            but the first five and cpu_time_s may be empty;
                            ate in m)
  trajectory_<stage>.tum    camera-to-world poses "t tx ty tz qx qy qz qw"
  map/groundtruth.tum       ground truth, unless --groundtruth is given
and writes into --out (default OUTPUT_DIR):
  convergence.<format>      cost (log scale) and, when the run has ground
                            truth, ATE per iteration and per CPU second
                            (dpba: time to solution)
  trajectory.<format>       top (x-y) and side (x-z) views of every stage,
                            Sim(3)-aligned to the ground truth (Umeyama) with
                            the ATE RMSE in the legend
Each estimated pose is paired with the ground-truth pose of the nearest
timestamp within 0.01 s, as in the ATE of the C++ evaluation.
--print-ate prints "stage rmse_m" lines to stdout.

Exit status: 0 success, 1 bad input, 2 usage error.
"""
import argparse
import csv
import glob
import math
import os
import sys
import tempfile

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:
    sys.exit("dpba_plot: error: %s; install matplotlib and numpy (Debian: python3-matplotlib)" % e)

HEADER = ["stage", "iteration", "wall_time_s", "global_cost", "local_cost", "rho", "ate",
          "cpu_time_s", "local_iterations", "successful_local_steps", "clusters_without_step",
          "consensus_rotation", "consensus_translation_m"]
# The columns that may be empty (NaN).
OPTIONAL = set(HEADER[5:]) - {"cpu_time_s"}
STAGE_ORDER = ["init", "pgo", "pba", "dpba"]
MAX_TIME_DIFFERENCE = 0.01  # s


class InputError(Exception):
    """Bad input: a missing or malformed file (exit status 1)."""


def read_convergence(path):
    """Returns {stage: {column: array}} of the numeric columns, in file order."""
    stages = {}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        for row in reader:
            where = "%s:%d" % (path, reader.line_num)
            if reader.line_num == 1 and row != HEADER:
                raise InputError("%s: header must be %s" % (where, ",".join(HEADER)))
            if reader.line_num == 1 or not row:
                continue
            if len(row) != len(HEADER):
                raise InputError("%s: %d fields, expected %d" % (where, len(row), len(HEADER)))
            if not row[0]:
                raise InputError("%s: empty stage" % where)
            columns = stages.setdefault(row[0], {k: [] for k in HEADER[1:]})
            for name, text in zip(HEADER[1:], row[1:]):
                try:
                    if name == "iteration":
                        value = int(text)
                    else:  # rho and ate may be empty
                        value = math.nan if name in OPTIONAL and not text.strip() else float(text)
                except ValueError:
                    raise InputError("%s: %s %r is not a number" % (where, name, text)) from None
                columns[name].append(value)
    if reader.line_num == 0:
        raise InputError("%s: empty file, expected the header %s" % (path, ",".join(HEADER)))
    return {stage: {k: np.array(v, dtype=float) for k, v in c.items()} for stage, c in stages.items()}


def read_tum(path):
    """Returns (timestamps (n,), positions (n, 3)) of a TUM trajectory."""
    stamps, positions = [], []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            try:
                values = [float(x) for x in line.split()]
            except ValueError:
                raise InputError("%s:%d: a field is not a number: %s" % (path, number, line)) from None
            if len(values) != 8:
                raise InputError("%s:%d: %d fields, expected 8 (timestamp tx ty tz qx qy qz qw)"
                                 % (path, number, len(values)))
            stamps.append(values[0])
            positions.append(values[1:4])
    return np.array(stamps), np.array(positions, dtype=float).reshape(-1, 3)


def associate(gt_stamps, est_stamps, max_diff=MAX_TIME_DIFFERENCE):
    """(gt indices, est indices): each stamp of the shorter trajectory paired
    with the nearest (lowest index on ties) stamp of the longer one."""
    swap = len(est_stamps) > len(gt_stamps)
    queries, targets = (gt_stamps, est_stamps) if swap else (est_stamps, gt_stamps)
    if len(queries) == 0 or len(targets) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    order = np.argsort(targets, kind="stable")
    sorted_stamps = targets[order]
    pos = np.searchsorted(sorted_stamps, queries, side="left")
    upper = order[np.minimum(pos, len(targets) - 1)]
    lower = order[np.searchsorted(sorted_stamps, sorted_stamps[np.maximum(pos - 1, 0)], side="left")]
    d_upper = np.where(pos < len(targets), np.abs(targets[upper] - queries), np.inf)
    d_lower = np.where(pos > 0, np.abs(targets[lower] - queries), np.inf)
    take_lower = (d_lower < d_upper) | ((d_lower == d_upper) & (lower < upper))
    best = np.where(take_lower, lower, upper)
    keep = np.where(take_lower, d_lower, d_upper) <= max_diff
    query_index = np.nonzero(keep)[0]
    return (query_index, best[keep]) if swap else (best[keep], query_index)


def umeyama_sim3(src, dst):
    """(s, R, t) minimising sum |dst - (s R src + t)|^2 (Umeyama 1991)."""
    mean_src, mean_dst = src.mean(axis=0), dst.mean(axis=0)
    src_c, dst_c = src - mean_src, dst - mean_dst
    var_src = (src_c ** 2).sum() / len(src)
    if not var_src > 0.0:
        raise ValueError("estimated positions coincide, scale is undetermined")
    u, d, vt = np.linalg.svd(dst_c.T @ src_c / len(src))
    signs = np.array([1.0, 1.0, -1.0 if np.linalg.det(u) * np.linalg.det(vt) < 0 else 1.0])
    rotation = u @ np.diag(signs) @ vt
    scale = d @ signs / var_src
    return scale, rotation, mean_dst - scale * rotation @ mean_src


def align(gt, est):
    """Returns (est positions aligned to gt, ATE RMSE in m)."""
    gt_index, est_index = associate(gt[0], est[0])
    if len(gt_index) < 3:
        raise ValueError("%d pose pairs within %g s; at least 3 are needed"
                         % (len(gt_index), MAX_TIME_DIFFERENCE))
    s, r, t = umeyama_sim3(est[1][est_index], gt[1][gt_index])
    aligned = s * est[1] @ r.T + t
    errors = np.linalg.norm(gt[1][gt_index] - aligned[est_index], axis=1)
    return aligned, float(np.sqrt(np.mean(errors ** 2)))


def save_atomic(fig, path, fmt):
    fd, temp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=".tmp_", suffix="." + fmt)
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format=fmt, dpi=120)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temp, 0o666 & ~umask)  # mkstemp creates files readable by the owner only
        os.replace(temp, path)
    except BaseException:
        os.unlink(temp)
        raise
    finally:
        plt.close(fig)
    print("wrote " + path)


def plot_convergence(stages, path, fmt):
    has_ate = any(np.isfinite(s["ate"]).any() for s in stages.values())
    rows = 2 if has_ate else 1
    fig, axes = plt.subplots(rows, 2, figsize=(13, 7 if has_ate else 4.5),
                             squeeze=False, constrained_layout=True)
    for column, (x_name, x_label) in enumerate([("iteration", "iteration"),
                                                 ("cpu_time_s", "CPU [s] (dpba: time to solution)")]):
        cost_ax = axes[0, column]
        for i, (stage, s) in enumerate(stages.items()):
            colour = "C%d" % i
            x = s[x_name]
            cost_ax.plot(x, np.where(s["global_cost"] > 0, s["global_cost"], np.nan),
                         "o-", color=colour, ms=3, label=stage + " global")
            if not np.allclose(s["local_cost"], s["global_cost"], rtol=1e-12, atol=0.0):
                cost_ax.plot(x, np.where(s["local_cost"] > 0, s["local_cost"], np.nan),
                             "s--", color=colour, ms=3, label=stage + " local")
            if has_ate and np.isfinite(s["ate"]).any():
                axes[1, column].plot(x, s["ate"] * 1e3, "o-", color=colour, ms=3, label=stage)
        cost_ax.set_yscale("log")
        cost_ax.set(title="Cost per " + x_name.split("_")[0], xlabel=x_label,
                    ylabel="cost, eq. (1) [grey level²]")
        if has_ate:
            axes[1, column].set(title="ATE per " + x_name.split("_")[0], xlabel=x_label,
                                ylabel="ATE RMSE [mm]")
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    save_atomic(fig, path, fmt)


def plot_trajectories(trajectories, gt, path, fmt, ates):
    fig, axes = plt.subplots(1, 2, figsize=(12, 6.5))
    curves = []
    if gt is not None:
        curves.append(("ground truth", gt[1], dict(color="black", ls="--", lw=1, zorder=3)))
    for i, (stage, est) in enumerate(trajectories.items()):
        label, positions = stage, est[1]
        if gt is not None:
            try:
                positions, ates[stage] = align(gt, est)
                label = "%s (ATE %.2f mm)" % (stage, ates[stage] * 1e3)
            except ValueError as e:
                print("dpba_plot: %s not aligned: %s" % (stage, e), file=sys.stderr)
                label = stage + " (unaligned)"
        curves.append((label, positions, dict(color="C%d" % i, lw=1.2)))
    for ax, (j, name) in zip(axes, [(1, "Top view (x-y)"), (2, "Side view (x-z)")]):
        for label, positions, style in curves:
            ax.plot(positions[:, 0], positions[:, j], label=label, **style)
        unit = "m" if gt is not None else "map units"
        ax.set(title=name, xlabel="x [%s]" % unit, ylabel="%s [%s]" % ("xyz"[j], unit))
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    fig.suptitle("Trajectories, Sim(3)-aligned to ground truth" if gt is not None
                 else "Trajectories (unaligned: no ground truth)")
    rows = math.ceil(len(curves) / 3)
    fig.tight_layout(rect=(0, 0.04 + 0.04 * rows, 1, 1))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3))
    save_atomic(fig, path, fmt)


def stage_key(stage):
    return (STAGE_ORDER.index(stage) if stage in STAGE_ORDER else len(STAGE_ORDER), stage)


def run(args):
    """Reads every input first, so that bad input writes no plot."""
    if not os.path.isdir(args.output_dir):
        raise InputError("%s: no such output directory" % args.output_dir)
    csv_path = os.path.join(args.output_dir, "convergence.csv")
    files = glob.glob(os.path.join(glob.escape(args.output_dir), "trajectory_*.tum"))
    names = {os.path.basename(p)[len("trajectory_"):-len(".tum")]: p for p in files}
    if not os.path.isfile(csv_path) and not names:
        raise InputError("%s: neither convergence.csv nor any trajectory_<stage>.tum" % args.output_dir)
    stages = read_convergence(csv_path) if os.path.isfile(csv_path) else None
    trajectories = {s: read_tum(names[s]) for s in sorted(names, key=stage_key)}
    gt_path = args.groundtruth or os.path.join(args.output_dir, "map", "groundtruth.tum")
    if args.groundtruth and not os.path.isfile(gt_path):
        raise InputError("%s: no such ground-truth file" % gt_path)
    gt = read_tum(gt_path) if os.path.isfile(gt_path) else None

    out = args.out or args.output_dir
    os.makedirs(out, exist_ok=True)
    if stages:
        plot_convergence(stages, os.path.join(out, "convergence." + args.format), args.format)
    else:
        print("dpba_plot: skipped the convergence plot: %s %s" % (
            csv_path, "has no rows" if stages is not None else "does not exist"), file=sys.stderr)
    ates = {}
    if trajectories:
        plot_trajectories(trajectories, gt, os.path.join(out, "trajectory." + args.format),
                          args.format, ates)
    else:
        print("dpba_plot: skipped the trajectory plot: no trajectory_<stage>.tum in %s"
              % args.output_dir, file=sys.stderr)
    if args.print_ate and gt is None:
        print("dpba_plot: no ATE without ground truth", file=sys.stderr)
    for stage, rmse in ates.items() if args.print_ate else ():
        print("%s %.9g" % (stage, rmse))


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Plot convergence and trajectories of a dpba run.",
        epilog="Exit status: 0 success, 1 bad input, 2 usage error.")
    parser.add_argument("output_dir", metavar="OUTPUT_DIR", help="output folder of a dpba run")
    parser.add_argument("--groundtruth", metavar="FILE",
                        help="ground truth in TUM format (default: OUTPUT_DIR/map/groundtruth.tum)")
    parser.add_argument("--out", metavar="DIR", help="folder of the plots (default: OUTPUT_DIR)")
    parser.add_argument("--format", default="png", choices=["png", "pdf", "svg"],
                        help="image format (default: png)")
    parser.add_argument("--print-ate", action="store_true",
                        help='print "stage rmse_m" for every aligned trajectory to stdout')
    args = parser.parse_args(argv)
    try:
        run(args)
    except (InputError, OSError) as e:
        print("dpba_plot: error: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
