#!/usr/bin/python3
"""Tables and plots of the dpba benchmarks (bench/dpba_convergence.sh,
bench/dpba_memory.sh).

Usage:
    dpba_report.py convergence OUT NAME:L:SETTINGS...
        OUT/pba/result and OUT/NAME/result are runs of dpba_master (SETTINGS:
        the variant's dpba keys, comma-separated, for the table). Writes
        OUT/convergence.csv (one row per variant: outer iterations, ATE as a
        fraction of pgo's and of pba's, final global and local cost as
        fractions of pba's final cost, the time to solution (the slowest
        worker's local updates plus the consensus, summed; convergence.csv's
        cpu_time_s) over pba's CPU time to its end and to the first cost at
        or below dpba's final one, local LM iterations and successful steps
        per outer iteration, outer iterations with a cluster that made no
        step) and OUT/convergence.png (global cost over pba's final cost and
        ATE per outer iteration and per second of time to solution, pba's
        per CPU second beside them), and prints the CSV.
    dpba_report.py memory OUT NAME...
        OUT/NAME/L1/result is the central run on map NAME, OUT/NAME/L<k>/result
        dpba with k clusters (bench/dpba_memory.sh). Writes OUT/memory.csv
        (per map and L: peak RSS of the master, mean and largest worker, as
        ratios to the central run too, residuals per worker, time per outer
        iteration against one central LM iteration (both CPU time, Ceres'
        preprocessing left out of the central one), Ceres' preprocessing
        share, GNU time's check where OUT/NAME/L<k>/gnu_time.<rank>
        exist, and the master's base RSS, its peaks in the dpba setup and
        outer loop and the outer loop's over the base) and OUT/memory.png (peak RSS against L, as the paper's
        Fig. 2), and prints the CSV.

Exit status: 0 success, 1 bad input, 2 usage error.
"""
import csv
import glob
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    sys.exit("dpba_report: error: %s; install matplotlib (Debian: python3-matplotlib)" % e)


class InputError(Exception):
    """A missing or malformed benchmark output (exit status 1)."""


def load_metrics(run_dir):
    path = os.path.join(run_dir, "result", "metrics.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise InputError("%s: %s" % (path, e))


def load_convergence(run_dir, stage):
    """The rows of `stage` in the run's convergence.csv, numbers as floats
    (empty fields NaN)."""
    path = os.path.join(run_dir, "result", "convergence.csv")
    rows = []
    try:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if row["stage"] == stage:
                    rows.append({k: float(v) if v.strip() else float("nan")
                                 for k, v in row.items() if k != "stage"})
    except (OSError, KeyError, ValueError) as e:
        raise InputError("%s: %s" % (path, e))
    if not rows:
        raise InputError("%s: no %s rows" % (path, stage))
    return rows


def convergence(out, specs):
    central_dir = os.path.join(out, "pba")
    central = load_metrics(central_dir)
    pba_cost = central["stages"]["pba"]["final_cost"]
    pba_ate = central["ate"]["pba"]["rmse"]
    pgo_ate = central["ate"]["pgo"]["rmse"]
    pba_rows = load_convergence(central_dir, "pba")
    pba_cpu = pba_rows[-1]["cpu_time_s"]
    header = ["variant", "clusters", "settings", "outer_iterations", "ate_m",
              "ate_over_pgo", "ate_over_pba", "global_cost_over_pba",
              "local_cost_over_pba", "time_to_solution_s",
              "time_to_solution_over_pba_cpu",
              "time_to_solution_over_pba_cpu_to_that_cost",
              "local_iterations_per_outer", "successful_steps_per_outer",
              "iterations_with_a_frozen_cluster"]
    table = [header, ["pba", 1, "", int(central["stages"]["pba"]["iterations"]),
                      pba_ate, pba_ate / pgo_ate, 1.0, 1.0, 1.0, pba_cpu, 1.0,
                      1.0, "", "", ""]]
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    axes[0, 1].plot([r["cpu_time_s"] for r in pba_rows],
                    [r["global_cost"] / pba_cost - 1.0 for r in pba_rows],
                    "k--", label="pba")
    axes[1, 1].plot([r["cpu_time_s"] for r in pba_rows],
                    [r["ate"] * 1e3 for r in pba_rows], "k--", label="pba")
    for spec in specs:
        try:
            name, clusters, settings = spec.split(":")
        except ValueError:
            raise InputError("variant '%s' is not NAME:L:SETTINGS" % spec)
        run = os.path.join(out, name)
        metrics = load_metrics(run)
        dpba = metrics["stages"]["dpba"]
        ate = metrics["ate"]["dpba"]["rmse"]
        rows = load_convergence(run, "dpba")
        n = dpba["outer_iterations"]
        final_cost = dpba["final_global_cost"]
        tts = rows[-1]["cpu_time_s"]
        # pba's CPU time to the first cost at or below dpba's final one.
        to_cost = next((r["cpu_time_s"] for r in pba_rows if r["global_cost"] <= final_cost),
                       pba_cpu)
        table.append([name, clusters, settings.replace(",", " "), int(n), ate,
                      ate / pgo_ate, ate / pba_ate, final_cost / pba_cost,
                      dpba["final_local_cost"] / pba_cost, tts, tts / pba_cpu,
                      tts / to_cost if to_cost > 0 else "",
                      sum(r["local_iterations"] for r in rows) / len(rows),
                      sum(r["successful_local_steps"] for r in rows) / len(rows),
                      sum(1 for r in rows if r["clusters_without_step"] > 0)])
        for column, x in enumerate(("iteration", "cpu_time_s")):
            xs = [r[x] for r in rows]
            axes[0, column].plot(xs, [r["global_cost"] / pba_cost - 1.0 for r in rows],
                                 label=name)
            axes[1, column].plot(xs, [r["ate"] * 1e3 for r in rows], label=name)
    for column, label in enumerate(("outer iteration", "time to solution [s] (pba: CPU)")):
        axes[0, column].set_yscale("symlog", linthresh=1e-4)
        axes[0, column].axhline(0.0, color="k", lw=0.8)
        axes[0, column].set(xlabel=label, ylabel="global cost (eq. 1) / pba final cost - 1")
        axes[1, column].set(xlabel=label, ylabel="ATE RMSE [mm]")
        axes[1, column].axhline(pba_ate * 1e3, color="k", lw=0.8)
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    axes[1, 1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "convergence.png"), dpi=120)
    write_csv(os.path.join(out, "convergence.csv"), table)


def gnu_time_check(run_dir, metrics):
    """Largest relative difference between GNU time's maximum RSS and the
    process's own peak RSS over the ranks; "" without GNU time's files.
    The master is left out when it measured its stages apart: resetting the
    peak per stage (ResetPeakRss) resets the kernel's maximum RSS too, so
    GNU time sees only the last stage's."""
    per_stage = metrics.get("master_memory", {}).get("per_stage", False)
    diffs = []
    for path in glob.glob(os.path.join(run_dir, "gnu_time.*")):
        try:
            rank = int(path.rsplit(".", 1)[1])
            outside = int(open(path).read().split()[-1]) * 1024  # KiB
        except (OSError, ValueError, IndexError) as e:
            raise InputError("%s: %s" % (path, e))
        if rank == 0 and per_stage:
            continue
        inside = metrics["ranks"][rank]["peak_rss_bytes"]
        diffs.append(abs(outside - inside) / outside)
    return max(diffs) if diffs else ""


def master_stages(metrics):
    """The master's base RSS, its peaks in the dpba setup and outer loop and
    the outer loop's over the base, MB ("" where the run has no such stage
    or the kernel did not reset the peak per stage)."""
    mb = 1e6
    memory = metrics.get("master_memory", {})
    base = memory.get("base_rss_bytes")
    setup = memory.get("dpba_setup_peak_rss_bytes")
    loop = memory.get("dpba_outer_loop_peak_rss_bytes")
    if not memory.get("per_stage"):
        setup = loop = None
    return [base / mb if base else "", setup / mb if setup else "",
            loop / mb if loop else "", (loop - base) / mb if loop and base else ""]


def memory(out, names):
    mb = 1e6
    header = ["map", "clusters", "workers", "master_peak_rss_mb", "worker_mean_peak_rss_mb",
              "worker_max_peak_rss_mb", "worker_mean_observations", "master_over_central",
              "worker_mean_over_central", "worker_max_over_central", "s_per_iteration",
              "iteration_over_central", "ceres_preprocessor_share", "gnu_time_max_rel_diff",
              "master_base_rss_mb", "master_setup_peak_mb", "master_outer_loop_peak_mb",
              "master_outer_loop_over_base_mb"]
    table = [header]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for name in names:
        central_dir = os.path.join(out, name, "L1")
        central = load_metrics(central_dir)
        central_rss = central["ranks"][0]["peak_rss_bytes"]
        # CPU time, as the workers' (ranks may share cores).
        central_iteration = central["stages"]["pba"]["cpu_s_per_iteration"]
        table.append([name, 1, 0, central_rss / mb, "", "", central["map"]["observations"],
                      1.0, "", "", central_iteration, 1.0, "",
                      gnu_time_check(central_dir, central)] + master_stages(central))
        runs = []
        for run_dir in glob.glob(os.path.join(out, name, "L*")):
            L = int(os.path.basename(run_dir)[1:])
            if L > 1:
                runs.append((L, run_dir))
        rows = []
        for L, run_dir in sorted(runs):
            m = load_metrics(run_dir)
            workers = [r for r in m["ranks"] if r["role"] == "worker"]
            rss = [r["peak_rss_bytes"] for r in workers]
            mean = sum(rss) / len(rss)
            dpba = m["stages"]["dpba"]
            iteration = (dpba["slowest_local_update_cpu_s_per_iteration"] +
                         dpba["consensus_s_per_iteration"])
            row = [name, L, len(workers), m["ranks"][0]["peak_rss_bytes"] / mb, mean / mb,
                   max(rss) / mb, sum(r["observations"] for r in workers) / len(workers),
                   m["ranks"][0]["peak_rss_bytes"] / central_rss, mean / central_rss,
                   max(rss) / central_rss, iteration, iteration / central_iteration,
                   dpba["ceres_preprocessor_share"], gnu_time_check(run_dir, m)] + master_stages(m)
            rows.append(row)
            table.append(row)
        L = [r[1] for r in rows]
        line, = ax.plot(L, [r[4] for r in rows], "o-", label="%s: mean worker" % name)
        ax.plot(L, [r[5] for r in rows], "^:", color=line.get_color(),
                label="%s: largest worker" % name)
        ax.plot(L, [r[3] for r in rows], "s--", color=line.get_color(), label="%s: master" % name)
        ax.axhline(central_rss / mb, color=line.get_color(), lw=0.8,
                   label="%s: central pba" % name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ticks = sorted({row[1] for row in table[1:] if row[1] > 1})
    ax.set_xticks(ticks)
    ax.set_xticklabels([str(t) for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel("clusters L")
    ax.set_ylabel("peak RSS [MB]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "memory.png"), dpi=120)
    write_csv(os.path.join(out, "memory.csv"), table)


def write_csv(path, table):
    def text(v):
        return "%.6g" % v if isinstance(v, float) else str(v)
    lines = [",".join(text(v) for v in row) for row in table]
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)
    print("\n".join(lines))


def main(argv):
    if len(argv) >= 3 and argv[1] == "convergence":
        convergence(argv[2], argv[3:])
    elif len(argv) >= 4 and argv[1] == "memory":
        memory(argv[2], argv[3:])
    else:
        sys.stderr.write(__doc__)
        return 2
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except InputError as e:
        sys.exit("dpba_report: error: %s" % e)
