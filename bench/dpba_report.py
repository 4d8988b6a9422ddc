#!/usr/bin/python3
"""Tables and plots of the dpba benchmarks (bench/dpba_convergence.sh,
bench/dpba_memory.sh).

Usage:
    dpba_report.py convergence OUT NAME:L:BETA:GAUGE...
        OUT/pba/result and OUT/NAME/result are runs of dpba_master. Writes
        OUT/convergence.csv (one row per variant: ATE as a fraction of pgo's
        and of pba's, final global and local cost as fractions of pba's final
        cost, time per outer iteration) and OUT/convergence.png (global and
        local cost over pba's final cost per outer iteration, as the paper's
        Fig. 5), and prints the CSV.
    dpba_report.py memory OUT NAME...
        OUT/NAME/L1/result is the central run on map NAME, OUT/NAME/L<k>/result
        dpba with k clusters (bench/dpba_memory.sh). Writes OUT/memory.csv
        (per map and L: peak RSS of the master, mean and largest worker, as
        ratios to the central run too, residuals per worker, time per outer
        iteration against one central LM iteration (both CPU time, Ceres'
        preprocessing left out of the central one), Ceres' preprocessing
        share, and GNU time's check where OUT/NAME/L<k>/gnu_time.<rank>
        exist) and OUT/memory.png (peak RSS against L, as the paper's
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


def load_costs(run_dir, stage):
    """Global and local cost per outer iteration of `stage`."""
    path = os.path.join(run_dir, "result", "convergence.csv")
    rows = []
    try:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if row["stage"] == stage:
                    rows.append((int(row["iteration"]), float(row["global_cost"]),
                                 float(row["local_cost"])))
    except (OSError, KeyError, ValueError) as e:
        raise InputError("%s: %s" % (path, e))
    return rows


def convergence(out, specs):
    central = load_metrics(os.path.join(out, "pba"))
    pba_cost = central["stages"]["pba"]["final_cost"]
    pba_ate = central["ate"]["pba"]["rmse"]
    pgo_ate = central["ate"]["pgo"]["rmse"]
    header = ["variant", "clusters", "beta", "gauge", "outer_iterations", "ate_m",
              "ate_over_pgo", "ate_over_pba", "global_cost_over_pba",
              "local_cost_over_pba", "s_per_outer_iteration",
              "slowest_local_cpu_s", "consensus_s"]
    table = [header, ["pba", 1, "", "", central["stages"]["pba"]["iterations"],
                      pba_ate, pba_ate / pgo_ate, 1.0, 1.0, 1.0,
                      central["stages"]["pba"]["time_per_iteration_s"], "", ""]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for spec in specs:
        try:
            name, clusters, beta, gauge = spec.split(":")
        except ValueError:
            raise InputError("variant '%s' is not NAME:L:BETA:GAUGE" % spec)
        run = os.path.join(out, name)
        metrics = load_metrics(run)
        dpba = metrics["stages"]["dpba"]
        ate = metrics["ate"]["dpba"]["rmse"]
        n = dpba["outer_iterations"]
        table.append([name, clusters, beta, gauge, int(n), ate, ate / pgo_ate,
                      ate / pba_ate, dpba["final_global_cost"] / pba_cost,
                      dpba["final_local_cost"] / pba_cost, dpba["time_s"] / n,
                      dpba["slowest_local_update_cpu_s_per_iteration"],
                      dpba["consensus_s_per_iteration"]])
        costs = load_costs(run, "dpba")
        its = [c[0] for c in costs]
        axes[0].plot(its, [c[1] / pba_cost - 1.0 for c in costs], label=name)
        axes[1].plot(its, [c[2] / pba_cost - 1.0 for c in costs], label=name)
    for ax, title in zip(axes, ("global cost (eq. 1)", "local cost (eq. 7)")):
        ax.set_yscale("symlog", linthresh=1e-4)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("outer iteration")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("cost / pba final cost - 1")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "convergence.png"), dpi=120)
    write_csv(os.path.join(out, "convergence.csv"), table)


def gnu_time_check(run_dir, metrics):
    """Largest relative difference between GNU time's maximum RSS and the
    process's own peak RSS over the ranks; "" without GNU time's files."""
    diffs = []
    for path in glob.glob(os.path.join(run_dir, "gnu_time.*")):
        try:
            rank = int(path.rsplit(".", 1)[1])
            outside = int(open(path).read().split()[-1]) * 1024  # KiB
        except (OSError, ValueError, IndexError) as e:
            raise InputError("%s: %s" % (path, e))
        inside = metrics["ranks"][rank]["peak_rss_bytes"]
        diffs.append(abs(outside - inside) / outside)
    return max(diffs) if diffs else ""


def memory(out, names):
    mb = 1e6
    header = ["map", "clusters", "workers", "master_peak_rss_mb", "worker_mean_peak_rss_mb",
              "worker_max_peak_rss_mb", "worker_mean_observations", "master_over_central",
              "worker_mean_over_central", "worker_max_over_central", "s_per_iteration",
              "iteration_over_central", "ceres_preprocessor_share", "gnu_time_max_rel_diff"]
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
                      gnu_time_check(central_dir, central)])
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
                   dpba["ceres_preprocessor_share"], gnu_time_check(run_dir, m)]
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
