#!/usr/bin/python3
"""Compare the solver rows of dpba_master runs side by side.

Usage:
    dpba_compare.py RUN_DIR [RUN_DIR...]

Each RUN_DIR is the output folder of a run (its metrics.json). Prints one
row per run for its solver stage (pba or dpba): ATE RMSE, final cost (eq. 1),
iterations (LM iterations for pba, outer iterations for dpba), the stage's
time and time per iteration, the master's and the largest worker's peak RSS,
and the ATE and cost as ratios to the first run's.

Exit status: 0 success, 1 bad input, 2 usage error.
"""
import json
import os
import sys

SOLVERS = ("dpba", "pba")


class InputError(Exception):
    """A missing or malformed run output (exit status 1)."""


def solver_row(run_dir):
    path = os.path.join(run_dir, "metrics.json")
    try:
        with open(path) as f:
            metrics = json.load(f)
        stages = metrics["stages"]
        solver = next((s for s in SOLVERS if s in stages), None)
        if solver is None:
            raise InputError("%s: no pba or dpba stage" % path)
        stage = stages[solver]
        if solver == "pba":
            cost = stage["final_cost"]
            iterations = stage["iterations"]
        else:
            cost = stage["final_global_cost"]
            iterations = stage["outer_iterations"]
        ate = metrics.get("ate", {}).get(solver, {}).get("rmse")
        ranks = metrics["ranks"]
        workers = [r["peak_rss_bytes"] for r in ranks if r["role"] == "worker"]
        return {
            "run": run_dir.rstrip("/"),
            "solver": solver,
            "ate": ate,
            "cost": cost,
            "iterations": int(iterations),
            "time": stage["time_s"],
            "master_rss": ranks[0]["peak_rss_bytes"],
            "worker_rss": max(workers) if workers else None,
        }
    except (OSError, ValueError) as e:
        raise InputError("%s: %s" % (path, e))
    except (KeyError, IndexError, TypeError) as e:
        raise InputError("%s: missing field %s" % (path, e))


def table(rows):
    first = rows[0]
    lines = ["  %-6s %12s %14s %6s %9s %11s %11s %11s %9s %10s" % (
        "solver", "ATE [mm]", "cost (eq. 1)", "iter.", "time [s]", "s/iter.",
        "master RSS", "worker RSS", "ATE/1st", "cost/1st")]
    for r in rows:
        mb = lambda b: "-" if b is None else "%.1f MB" % (b / 1e6)
        ate = "-" if r["ate"] is None else "%.4f" % (1e3 * r["ate"])
        ate_ratio = "-" if r["ate"] is None or not first["ate"] else "%.3f" % (r["ate"] / first["ate"])
        lines.append("  %-6s %12s %14.6e %6d %9.2f %11.3f %11s %11s %9s %10.4f" % (
            r["solver"], ate, r["cost"], r["iterations"], r["time"],
            r["time"] / max(r["iterations"], 1), mb(r["master_rss"]), mb(r["worker_rss"]),
            ate_ratio, r["cost"] / first["cost"]))
    for i, r in enumerate(rows):
        lines.append("  %d: %s" % (i + 1, r["run"]))
    return "\n".join(lines)


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        sys.stdout.write(__doc__)
        return 0 if len(argv) == 2 else 2
    if any(a.startswith("-") for a in argv[1:]):
        sys.stderr.write("dpba_compare: unknown option; run with --help\n")
        return 2
    print(table([solver_row(d) for d in argv[1:]]))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except InputError as e:
        sys.exit("dpba_compare: error: %s" % e)
