#!/usr/bin/python3
"""Plots from a drc results file (reads results only):
  OUT_PREFIX_vs_dims.png  time per frame against volume size, log-log, one line per kernel
                          (median over views of each case's median; bars: min and max over the
                          repetitions of all views), one panel per thread count;
  OUT_PREFIX_threads.png  speedup of each thread count over 1 thread, per kernel and size.
Noisy records (their median's interval never settled) are drawn hollow; a speedup above the
number of threads used is impossible on its face: it is not plotted, but listed on stderr and
named in the figure. Every figure carries the commit and machine of its records in a footer.

Usage: tools/plot_runtime.py RESULTS.json OUT_PREFIX
Needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import os
import statistics
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drc_results  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, prefix = sys.argv[1], sys.argv[2]
    doc = drc_results.load(src)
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
            bars = ax.errorbar(xs, med, yerr=[lo, hi], marker="o", capsize=3, label=k)
            noisy = [(x, m) for x, m, (_, recs) in zip(xs, med, pts)
                     if any(r.get("noisy") for r in recs)]
            if noisy:
                ax.plot([x for x, _ in noisy], [m for _, m in noisy], "o", mfc="white",
                        mec=bars[0].get_color(), ms=8, ls="none")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("volume edge N (N^3 voxels)")
        ax.set_ylabel("time per frame [s]")
        ax.set_title(f"{doc['experiment']}: {th} thread{'s' if th > 1 else ''}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="hollow: noisy" if any(c.get("noisy") for c in cases) else None)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    drc_results.footer(fig, doc)
    fig.savefig(prefix + "_vs_dims.png", dpi=110)
    print(f"wrote {prefix}_vs_dims.png")

    if len(threads) > 1 and 1 in threads:
        fig, ax = plt.subplots(figsize=(7.5, 5.4))
        impossible = []
        for k in kernels:
            for th in threads:
                if th == 1:
                    continue
                xs, ys, hollow = [], [], []
                for (kk, tt, n), recs in sorted(groups.items(), key=lambda g: g[0][2]):
                    if kk != k or tt != th or (k, 1, n) not in groups:
                        continue
                    t1 = statistics.median(r["time"]["median_s"] for r in groups[(k, 1, n)])
                    tn = statistics.median(r["time"]["median_s"] for r in recs)
                    speedup = t1 / tn
                    if drc_results.impossible_speedup(speedup, th):
                        impossible.append((k, th, round(n ** (1 / 3)), speedup))
                        continue
                    xs.append(n ** (1 / 3))
                    ys.append(speedup)
                    hollow.append(any(r.get("noisy") for r in recs + groups[(k, 1, n)]))
                if xs:
                    line, = ax.plot(xs, ys, marker="o", label=f"{k}, {th} threads")
                    hx = [x for x, h in zip(xs, hollow) if h]
                    hy = [y for y, h in zip(ys, hollow) if h]
                    if hx:
                        ax.plot(hx, hy, "o", mfc="white", mec=line.get_color(), ms=8, ls="none")
            for th in threads:
                if th > 1:
                    ax.axhline(th, color="red", lw=0.6, ls=":")
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.set_xscale("log", base=2)
        ax.set_xlabel("volume edge N (N^3 voxels)")
        ax.set_ylabel("speedup over 1 thread")
        ax.set_title(f"{doc['experiment']}: thread scaling (red: the thread count)")
        ax.grid(True, alpha=0.3)
        ax.set_ylim(top=max(threads) + 0.25)
        ax.legend(fontsize=8, loc="lower right", title="hollow: noisy case", title_fontsize=7)
        bottom = 0.04
        if impossible:
            note = "not plotted, impossible (speedup > threads): " + ", ".join(
                f"{k} {th}t {n}^3 {s:.2f}x" for k, th, n, s in impossible)
            lines = textwrap.wrap(note, 110)
            bottom = 0.05 + 0.03 * len(lines)
            fig.text(0.01, bottom - 0.015, "\n".join(lines), fontsize=7, va="top", color="red")
            for k, th, n, s in impossible:
                print(f"plot_runtime: impossible speedup {s:.2f}x of {k} with {th} threads at "
                      f"{n}^3 (not plotted)", file=sys.stderr)
        fig.tight_layout(rect=(0, bottom, 1, 1))
        drc_results.footer(fig, doc)
        fig.savefig(prefix + "_threads.png", dpi=110)
        print(f"wrote {prefix}_threads.png")


if __name__ == "__main__":
    main()
