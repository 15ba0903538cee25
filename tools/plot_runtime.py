#!/usr/bin/python3
"""Plots from a drc results file (reads results only):
  OUT_PREFIX_vs_dims.png  time per frame against volume size, log-log, one line per kernel
                          (median over views of each case's median; bars: min and max over the
                          repetitions of all views), one panel per thread count;
  OUT_PREFIX_threads.png  speedup of each thread count over 1 thread, per kernel and size.

Usage: tools/plot_runtime.py RESULTS.json OUT_PREFIX
Needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import json
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, prefix = sys.argv[1], sys.argv[2]
    with open(src) as f:
        doc = json.load(f)
    cases = doc["cases"]
    if not cases:
        sys.exit(f"{src}: no cases")
    groups = {}
    for c in cases:
        n = c["dims"][0] * c["dims"][1] * c["dims"][2]
        key = (c["kernel"], c["threads_used"], n)
        groups.setdefault(key, []).append(c)
    kernels = sorted({k[0] for k in groups})
    threads = sorted({k[1] for k in groups})
    ctx = doc["context"]
    machine = f"{ctx.get('cpu')}, {ctx.get('cores')} cores, commit {ctx.get('git_commit', '')[:8]}"

    fig, axes = plt.subplots(1, len(threads), figsize=(6 * len(threads), 4.8), squeeze=False)
    for ax, th in zip(axes[0], threads):
        for k in kernels:
            pts = sorted((n, recs) for (kk, tt, n), recs in groups.items() if kk == k and tt == th)
            if not pts:
                continue
            xs = [n ** (1 / 3) for n, _ in pts]
            med = [statistics.median(r["time"]["median_s"] for r in recs) for _, recs in pts]
            lo = [m - min(r["time"]["min_s"] for r in recs) for m, (_, recs) in zip(med, pts)]
            hi = [max(r["time"]["max_s"] for r in recs) - m for m, (_, recs) in zip(med, pts)]
            ax.errorbar(xs, med, yerr=[lo, hi], marker="o", capsize=3, label=k)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("volume edge N (N^3 voxels)")
        ax.set_ylabel("time per frame [s]")
        ax.set_title(f"{doc['experiment']}: {th} thread{'s' if th > 1 else ''}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle(machine, fontsize=8)
    fig.tight_layout()
    fig.savefig(prefix + "_vs_dims.png", dpi=110)
    print(f"wrote {prefix}_vs_dims.png")

    if len(threads) > 1 and 1 in threads:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        for k in kernels:
            for th in threads:
                if th == 1:
                    continue
                xs, ys = [], []
                for (kk, tt, n), recs in sorted(groups.items(), key=lambda g: g[0][2]):
                    if kk != k or tt != th or (k, 1, n) not in groups:
                        continue
                    t1 = statistics.median(r["time"]["median_s"] for r in groups[(k, 1, n)])
                    tn = statistics.median(r["time"]["median_s"] for r in recs)
                    xs.append(n ** (1 / 3))
                    ys.append(t1 / tn)
                if xs:
                    ax.plot(xs, ys, marker="o", label=f"{k}, {th} threads")
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.set_xscale("log", base=2)
        ax.set_xlabel("volume edge N (N^3 voxels)")
        ax.set_ylabel("speedup over 1 thread")
        ax.set_title(f"{doc['experiment']}: thread scaling")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.suptitle(machine, fontsize=8)
        fig.tight_layout()
        fig.savefig(prefix + "_threads.png", dpi=110)
        print(f"wrote {prefix}_threads.png")


if __name__ == "__main__":
    main()
