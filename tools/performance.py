#!/usr/bin/python3
"""results/performance.md and its plots, from the results of one run of tools/performance.sh
(reads result files only; every number in the report is computed here from them).

Inputs (results/):
  performance.json        drc run configs/performance.json       64^3, 128^3 and the real scan: every kernel but raymarch
  performance_256.json    drc run configs/performance_256.json   256^3: fr_ray, fr_slice, full_scan, dda, volpack
  performance_512.json    drc run configs/performance_512.json   512^3: fr_slice, full_scan, volpack
  performance_1024.json   drc run configs/performance_1024.json  1024^3 spheres: fr_slice, volpack
  performance_bandwidth.json drc_bench --benchmark_filter=^bandwidth/  the read bound: wide vector loads
                          into 8 accumulators, 1 and 2 threads, working sets in L2, L3 and DRAM
                          (bench/memory_bench.cpp); best repetition. (performance_stream.json, the
                          byte-sum loop of earlier runs, is read only when the bandwidth file is absent.)
  performance_grain.json  drc run configs/performance_grain.json 512^3, grain 16/64/4096: the tile-size effect
  performance_skip.json   drc run configs/performance_skip.json  fr_slice with/without empty-space skipping, volpack
  performance_machine.json  load average and CPU of the run (tools/performance.sh)
Outputs (results/):
  performance.md, performance_time_vs_dims.png, performance_tests_per_s.png,
  performance_threads.png, performance_vs_volpack.png

Statistics: each case's time is the median of its repetitions (drc run); a (kernel, scene, dims,
threads) cell is the median over its views; "every direction" targets take the worst view.

Usage: /usr/bin/python3 tools/performance.py [RESULTS_DIR]   (Debian's matplotlib and numpy)
"""
import json
import math
import os
import statistics
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drc_results  # noqa: E402

PARTS = ["performance.json", "performance_256.json", "performance_512.json", "performance_1024.json"]
FR_KERNELS = ["fr_ray", "fr_slice", "full_scan"]
TARGET_SCENES = ["c60", "molecule", "spheres"]
REAL_SCAN = "brainsmall_mri"


def load(path):
    with open(path) as f:
        return json.load(f)


def edge(c):
    d = c["dims"]
    return round((d[0] * d[1] * d[2]) ** (1 / 3))


def dims_label(c):
    d = c["dims"]
    return f"{d[0]}x{d[1]}x{d[2]}" if len({*d}) > 1 else f"{d[0]}^3"


def major_axis(direction):
    m = max(abs(v) for v in direction)
    return "xyz"[[abs(v) for v in direction].index(m)]


def med(xs):
    xs = list(xs)
    return statistics.median(xs) if xs else float("nan")


def fmt_t(s):
    if s != s:
        return "—"
    if s < 1e-3:
        return f"{s * 1e6:.0f} µs"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def fmt_x(r):
    return "—" if r != r else f"{r:.2f}x"


class Results:
    def __init__(self, root):
        self.root = root
        self.parts = []
        self.cases = []
        for name in PARTS:
            p = os.path.join(root, name)
            if not os.path.exists(p):
                continue
            doc = load(p)
            self.parts.append((name, doc))
            self.cases.extend(doc["cases"])
        if not self.cases:
            sys.exit(f"{root}: none of {', '.join(PARTS)} holds cases")
        sp = os.path.join(root, "performance_skip.json")
        self.skip_doc = load(sp) if os.path.exists(sp) else None
        gp = os.path.join(root, "performance_grain.json")
        self.grain_cases = load(gp)["cases"] if os.path.exists(gp) else []
        self.bandwidth = self._bandwidth()  # (level, threads) -> best bytes/s
        self.stream = self._bound_by_n() if self.bandwidth else self._stream()
        mp = os.path.join(root, "performance_machine.json")
        self.machine = load(mp) if os.path.exists(mp) else {}

    def _bandwidth(self):
        p = os.path.join(self.root, "performance_bandwidth.json")
        if not os.path.exists(p):
            return {}
        out = {}
        for b in load(p)["benchmarks"]:
            if b.get("run_type") == "aggregate":
                continue  # the repetitions themselves; the best is the bound
            level = b.get("run_name", b["name"]).split("/")[1]
            th = int(b.get("threads", 1))
            out[(level, th)] = max(out.get((level, th), 0.0), b["bytes_per_second"])
        return out

    def bound(self, n, threads=1):
        """Read bound in voxels/s (uint8: bytes/s) for an n^3 working set: the level it fits in
        (L2 up to 512 KiB, L3 up to 16 MiB, DRAM beyond; bench/memory_bench.cpp's sizes)."""
        level = "L2" if n ** 3 <= 512 << 10 else ("L3" if n ** 3 <= 16 << 20 else "DRAM")
        return self.bandwidth.get((level, threads), float("nan"))

    def _bound_by_n(self):
        return {n: self.bound(n) for n in (64, 128, 256, 512, 1024)}

    def _stream(self):
        p = os.path.join(self.root, "performance_stream.json")
        if not os.path.exists(p):
            return {}
        out = {}
        for b in load(p)["benchmarks"]:
            if b.get("run_type") == "aggregate":
                continue  # the repetitions themselves; their median is taken here
            name = b.get("run_name", b["name"])
            n = int(name.split("/")[1])
            out.setdefault(n, []).append(b["voxels/s"])
        return {n: med(v) for n, v in out.items()}

    def select(self, **kw):
        out = []
        for c in self.cases:
            ok = True
            for k, v in kw.items():
                val = edge(c) if k == "edge" else (c["threads_used"] if k == "threads" else c[k])
                if val != v:
                    ok = False
                    break
            if ok:
                out.append(c)
        return out

    def cell(self, kernel, scene, n, threads=1, key=lambda c: c["time"]["median_s"], agg=med):
        cs = self.select(kernel=kernel, scene=scene, edge=n, threads=threads)
        return agg(key(c) for c in cs) if cs else float("nan")


def v_tested(c):
    v = c["visits"]
    return v["tested"] if "tested" in v else v["total"]  # schema 1: total


def v_proven_empty(c):
    v = c["visits"]
    return v["proven_empty"] if "proven_empty" in v else v.get("skipped", 0)  # schema 1: skipped


def tests_per_s(c):
    """Voxels decided per second: tested, plus proven empty without a test (fr_slice's skipping);
    the two together are the voxels in front of each hit, the same count for every FR kernel."""
    v = c["visits"]
    decided = v["decided"] if "decided" in v else v["total"] + v.get("skipped", 0)  # schema 1
    return decided / c["time"]["median_s"]


def first_image_s(c):
    """The first image after a threshold change (timing.threshold_change: what the kept
    preparation allows + one frame); without that block, the preparation from nothing + the first
    frame, which overstates it for kernels whose preparation serves every threshold."""
    t = c.get("threshold_change")
    if t is not None:
        return t["prepare_s"] + t["first_frame_s"]
    return c["prepare_s"] + c["first_frame_s"]


def plot_kernels(R):
    return [k for k in ["fr_ray", "fr_slice", "full_scan", "dda", "dda_f64", "volpack"] if R.select(kernel=k)]


def save(fig, out, name, R):
    fig.tight_layout()
    drc_results.footer(fig, [d for _, d in R.parts])
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name


def log_axes(ax, ylog=True):
    ax.set_xscale("log", base=2)
    if ylog:
        ax.set_yscale("log")
    ax.set_xlabel("N (N^3 voxels)")
    ax.grid(True, which="both", alpha=0.3)


def plot_time_vs_dims(R, out):
    """Time per frame vs dims, log-log, one panel per scene, 1 thread."""
    scenes = [s for s in TARGET_SCENES + ["cloud_fill0.2"] if R.select(scene=s)]
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 4), squeeze=False)
    for ax, s in zip(axes[0], scenes):
        for k in plot_kernels(R):
            ns = sorted({edge(c) for c in R.select(kernel=k, scene=s, threads=1)})
            if ns:
                ax.plot(ns, [R.cell(k, s, n) for n in ns], marker="o", label=k)
        log_axes(ax)
        ax.set_title(f"{s}, 1 thread")
    axes[0][0].set_ylabel("time per frame [s] (median over 12 views)")
    axes[0][0].legend(fontsize=8)
    return save(fig, out, "performance_time_vs_dims.png", R)


def plot_tests_per_s(R, out):
    """Voxel tests per second vs dims (1 thread), with the streaming-read bound."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k in [k for k in plot_kernels(R) if k != "volpack"]:
        ns = sorted({edge(c) for c in R.select(kernel=k, threads=1)})
        ys = [med(tests_per_s(c) for c in R.select(kernel=k, edge=n, threads=1)) for n in ns]
        ax.plot(ns, ys, marker="o", label=k)
    if R.stream:
        ns = sorted(R.stream)
        ax.plot(ns, [R.stream[n] for n in ns], "k--", label="read bound, vector loads (voxels/s)")
    log_axes(ax)
    ax.set_ylabel("voxels tested or skipped per second, 1 thread")
    ax.set_title("voxels decided/s (median over scenes and views); volpack reports no count")
    ax.legend(fontsize=8)
    return save(fig, out, "performance_tests_per_s.png", R)


def median_ratio_by_dims(R, k, ratio, **sel):
    """(dims, median over scenes of ratio(scene, n)) for kernel k, skipping missing cells (NaN)."""
    ns, ys = [], []
    for n in sorted({edge(c) for c in R.select(kernel=k, **sel)}):
        rs = [r for s in {c["scene"] for c in R.select(kernel=k, edge=n, **sel)}
              for r in [ratio(s, n)] if r == r]
        if rs:
            ns.append(n)
            ys.append(med(rs))
    return ns, ys


def plot_threads(R, out):
    """Speedup of 2 threads over 1 per kernel and dims (median over scenes)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    dropped = []
    for k in plot_kernels(R):
        ns, ys = median_ratio_by_dims(R, k, lambda s, n: R.cell(k, s, n, 1) / R.cell(k, s, n, 2))
        # A speedup above the 2 threads is impossible on this hardware: not plotted, named below.
        keep = [(n, y) for n, y in zip(ns, ys) if not drc_results.impossible_speedup(y, 2)]
        dropped += [f"{k} {n}^3 {y:.2f}x" for n, y in zip(ns, ys)
                    if drc_results.impossible_speedup(y, 2)]
        if keep:
            ax.plot([n for n, _ in keep], [y for _, y in keep], marker="o", label=k)
    if dropped:
        print("performance: impossible 2-thread speedups (> 2x), not plotted: " + ", ".join(dropped),
              file=sys.stderr)
        ax.set_title(textwrap.fill("not plotted, above the 2 threads (impossible): " + ", ".join(dropped),
                                   110), fontsize=7, loc="left")
    ax.axhline(1.8, color="red", lw=0.8, ls="--", label="target 1.8x")
    ax.axhline(1.0, color="grey", lw=0.8)
    log_axes(ax, ylog=False)
    ax.set_ylabel("speedup, 2 threads over 1 (median over scenes)")
    ax.legend(fontsize=8)
    return save(fig, out, "performance_threads.png", R)


def plot_vs_volpack(R, out):
    """Each kernel's time per frame over VolPack's, per dims (median over scenes, 1 thread)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k in [k for k in plot_kernels(R) if k != "volpack"]:
        ns, ys = median_ratio_by_dims(R, k, lambda s, n: R.cell(k, s, n) / R.cell("volpack", s, n),
                                      threads=1)
        if ns:
            ax.plot(ns, ys, marker="o", label=k)
    ax.axhline(0.5, color="red", lw=0.8, ls="--", label="target 0.5x")
    ax.axhline(1.0, color="grey", lw=0.8)
    log_axes(ax)
    ax.set_ylabel("time per frame / VolPack's (1 thread)")
    ax.legend(fontsize=8)
    return save(fig, out, "performance_vs_volpack.png", R)


PLOTS = [plot_time_vs_dims, plot_tests_per_s, plot_threads, plot_vs_volpack]


def plots(R, out):
    return [plot(R, out) for plot in PLOTS]


def verdict(ok):
    return "**met**" if ok else "**missed**"


def speedup_verdict(x, threads, target):
    """A speedup above the threads used is no result (the hardware cannot give it): flagged."""
    if drc_results.impossible_speedup(x, threads):
        return "**impossible** (above the threads used)"
    return verdict(x >= target)


def report_skip(R, L):
    doc = R.skip_doc
    cs = doc["cases"]
    c0 = drc_results.contexts(doc)[0]
    L.append("## Empty-space skipping: fr_slice with and without, beside VolPack (`configs/performance_skip.json`)")
    L.append("")
    L.append(f"A separate run at commit `{c0.get('git_commit', '?')[:12]}` ({c0.get('date', '?')}), after fr_slice's "
             "empty-space skipping (`/sweep/skip`: the occupied box and bricks of the prepared max grid) landed; "
             "1 thread, the 12 views, medians over views. Skipping changes no bit of the image "
             "(tests/fr_slice_test.cpp); `visits.proven_empty` counts the voxels it proved empty without a test. "
             "Target 1 (fastest FR kernel <= 0.5x VolPack) and target 2 (time to first image <= 0.05x) with it:")
    L.append("")
    L.append("| scene | dims | fr_slice, no skipping | fr_slice, bbox+bricks | tests / skipped per frame | VolPack | ratio (skipping) | target 1 | first image: fr_slice / VolPack | target 2 |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    met1 = met2 = total = 0
    for s in TARGET_SCENES:
        for n in sorted({edge(c) for c in cs if c["scene"] == s}):
            def sel(kernel, skip=None):
                return [c for c in cs if c["scene"] == s and edge(c) == n and c["kernel"] == kernel
                        and (skip is None or c.get("skip") == skip)]
            off, on, vp = sel("fr_slice", "none"), [c for c in sel("fr_slice") if c.get("skip") != "none"], sel("volpack")
            if not (off and on and vp):
                continue
            t_off = med(c["time"]["median_s"] for c in off)
            t_on = med(c["time"]["median_s"] for c in on)
            t_vp = med(c["time"]["median_s"] for c in vp)
            tests = med(v_tested(c) for c in on)
            skipped = med(v_proven_empty(c) for c in on)
            fi = med(first_image_s(c) for c in on) / med(first_image_s(c) for c in vp)
            r = t_on / t_vp
            total += 1
            met1 += r <= 0.5
            met2 += fi <= 0.05
            L.append(f"| {s} | {n}^3 | {fmt_t(t_off)} | {fmt_t(t_on)} | {tests / 1e6:.2f} M / {skipped / 1e6:.1f} M | "
                     f"{fmt_t(t_vp)} | {fmt_x(r)} | {verdict(r <= 0.5)} | {fi:.3f}x | {verdict(fi <= 0.05)} |")
    L.append("")
    if total:
        main_skipped = sum(v_proven_empty(c) for c in R.select(kernel="fr_slice"))
        L.append(f"With skipping, target 1 holds in {met1} of {total} cells and target 2 in {met2} of {total}; " +
                 ("the sweeps below ran fr_slice with its default, skipping on." if main_skipped else
                  "the sweeps below (run before skipping landed) are fr_slice without it."))
        L.append("")


def coverage(R, L):
    """What each part of the run covers, read from its cases: kernels, scenes, dims, threads."""
    L.append("What each part covers (from its cases; a kernel or size missing from a part was dropped from "
             "it to fit the run in its budget; raymarch, seconds per frame from 256^3 on, is in "
             "results/accuracy.md):")
    L.append("")
    L.append("| part | cases | kernels | scenes | dims | threads |")
    L.append("|---|---|---|---|---|---|")
    parts = list(R.parts) + ([("performance_skip.json", R.skip_doc)] if R.skip_doc is not None else [])
    for name, doc in parts:
        cs = doc["cases"]
        def distinct(key):
            out = []
            for c in cs:
                if key(c) not in out:
                    out.append(key(c))
            return out
        kernels = distinct(lambda c: c["kernel"])
        scenes = distinct(lambda c: c["scene"])
        dims = sorted(distinct(dims_label), key=lambda d: [int(x) for x in d.replace("^3", "").split("x")])
        threads = sorted(distinct(lambda c: c["threads_used"]))
        skips = distinct(lambda c: c.get("skip", "-"))
        extra = f" (skip: {', '.join(skips)})" if len(skips) > 1 else ""
        L.append(f"| `{name}` | {len(cs)} | {', '.join(kernels)}{extra} | {', '.join(scenes)} | "
                 f"{', '.join(dims)} | {', '.join(map(str, threads))} |")
    L.append("")
    files = {sc.get("label", sc.get("file")): sc["file"] for _, doc in parts
             for sc in doc.get("config", {}).get("setup", {}).get("scenes", [])
             if isinstance(sc, dict) and "file" in sc}
    if files:
        L.append("Volume files: " + ", ".join(f"{label} is `{f}`" for label, f in files.items()) + ".")
        L.append("")


def report(R, files):
    L = []
    ctx = drc_results.contexts(R.parts[0][1])[0]
    L.append("# Performance: the FR kernels, the baselines and the shear-warp peer, side by side")
    L.append("")
    L.append("Generated by `tools/performance.py` from one run of `tools/performance.sh` "
             "(the configs `configs/performance*.json` and `drc_bench --benchmark_filter=^bandwidth/`). "
             "Each case's time is the median of its repetitions; a cell is the median over the 12 views "
             "(paper12) unless it says \"worst view\". Times are per frame as the harness runs it: the cast "
             "and, for ray-space kernels, the warp onto the screen (normals and shading off for every "
             "kernel, so VolPack's own warp and the FR kernels' warp are both inside the frame).")
    L.append("")
    L.append("## Machine and run")
    L.append("")
    for name, doc in R.parts:
        c = drc_results.contexts(doc)[0]
        L.append(f"- `{name}`: {len(doc['cases'])} cases, commit `{c.get('git_commit', '?')[:12]}`"
                 f"{' (dirty)' if c.get('git_dirty') else ''}, {c.get('date', '?')}")
    L.append(f"- CPU {ctx.get('cpu')}, {ctx.get('cores')} cores, caches {ctx.get('caches')}, "
             f"{ctx.get('compiler')}, flags `{ctx.get('flags', '').strip()}`, oneTBB {ctx.get('tbb_version')}")
    if R.machine:
        L.append(f"- load average before/after the run: {R.machine.get('loadavg_before', '?')} / "
                 f"{R.machine.get('loadavg_after', '?')} (a shared machine: other jobs ran beside it)")
    if R.bandwidth:
        s = "; ".join(f"{lv}: {R.bandwidth.get((lv, 1), float('nan')) / 1e9:.1f} GB/s with 1 thread, "
                      f"{R.bandwidth.get((lv, 2), float('nan')) / 1e9:.1f} GB/s with 2"
                      for lv in ("L2", "L3", "DRAM"))
        L.append(f"- read bound (drc_bench bandwidth/: wide vector loads into 8 accumulators, best "
                 f"repetition; working sets 256 KiB, 4 MiB, 1 GiB): {s}. A uint8 voxel is a byte, so "
                 f"GB/s = G voxels/s; an n^3 volume is held to the level it fits in (L2 <= 512 KiB, "
                 f"L3 <= 16 MiB, DRAM beyond)")
    elif R.stream:
        s = ", ".join(f"{n}^3: {R.stream[n] / 1e9:.2f} G voxels/s ({R.stream[n] / 1e9:.2f} GB/s)"
                      for n in sorted(R.stream))
        L.append(f"- streaming-read bound (drc_bench stream/N, uint8, 1 thread, median): {s}")
    L.append("")
    coverage(R, L)

    # Time per frame table, 1 thread.
    kernels = [k for k in ["fr_ray", "fr_slice", "full_scan", "dda", "dda_f64", "volpack"] if R.select(kernel=k)]
    scenes = []
    for c in R.cases:
        if c["scene"] not in scenes:
            scenes.append(c["scene"])
    L.append("## Time per frame, 1 thread (median over views)")
    L.append("")
    L.append("| scene | dims | " + " | ".join(kernels) + " |")
    L.append("|---|---|" + "---|" * len(kernels))
    for s in scenes:
        for n in sorted({edge(c) for c in R.select(scene=s)}):
            d = dims_label(R.select(scene=s, edge=n)[0])
            L.append(f"| {s} | {d} | " + " | ".join(fmt_t(R.cell(k, s, n)) for k in kernels) + " |")
    L.append("")

    if R.skip_doc is not None:
        report_skip(R, L)

    # Targets.
    L.append("## Targets")
    L.append("")
    # T1: fastest FR kernel <= 0.5x VolPack.
    L.append("### 1. Fastest FR kernel <= 0.5x VolPack's time per frame (1 thread)")
    L.append("")
    L.append("| scene | dims | fastest FR kernel | its time | VolPack | ratio | verdict |")
    L.append("|---|---|---|---|---|---|---|")
    t1_all = []
    for s in TARGET_SCENES + [REAL_SCAN]:
        for n in sorted({edge(c) for c in R.select(scene=s, kernel="volpack")}):
            if s != REAL_SCAN and n not in (128, 256, 512):
                continue
            cands = [(R.cell(k, s, n), k) for k in FR_KERNELS if R.cell(k, s, n) == R.cell(k, s, n)]
            if not cands:
                continue
            t, k = min(cands)
            v = R.cell("volpack", s, n)
            r = t / v
            t1_all.append(r)
            d = dims_label(R.select(scene=s, edge=n)[0])
            L.append(f"| {s} | {d} | {k} | {fmt_t(t)} | {fmt_t(v)} | {fmt_x(r)} | {verdict(r <= 0.5)} |")
    if t1_all:
        met = sum(r <= 0.5 for r in t1_all)
        L.append("")
        L.append(f"{met} of {len(t1_all)} cells meet it; the worst ratio is {max(t1_all):.2f}x "
                 f"({max(t1_all) / 0.5:.1f} times the target), the best {min(t1_all):.2f}x.")
        skipped = sum(v_proven_empty(c) for c in R.select(kernel="fr_slice"))
        skip_note = ("fr_slice skipped no voxel in this run: no empty-space skipping at the run's commit"
                     if skipped == 0 else f"fr_slice's empty-space skipping proved {skipped} voxels empty "
                     "without a test over the whole run")
        L.append("")
        if skipped == 0:
            L.append("Why, from the same cases: what fr_slice tests per frame and the rate it would need to reach "
                     "0.5x VolPack's time. VolPack composites only the voxels its run-length encoding kept (opacity "
                     "> 0) and stops each pixel at opacity 0.95; the FR kernels test every voxel in front of each hit "
                     f"({skip_note}), so the gap is the empty space in front of the surfaces:")
        else:
            L.append("Why, from the same cases: what fr_slice tests per frame and the rate it would need to reach "
                     "0.5x VolPack's time. VolPack composites only the voxels its run-length encoding kept (opacity "
                     f"> 0) and stops each pixel at opacity 0.95; {skip_note}, so what it still tests are the voxels "
                     "of occupied bricks in front of each hit, and the frame also holds its single-threaded warp "
                     "onto the screen (the stage times in the records; see target 5):")
        L.append("")
        L.append("| scene | dims | fr_slice voxel tests per frame | of them empty (tests - hits) | its rate G tests/s | rate needed for 0.5x | VolPack |")
        L.append("|---|---|---|---|---|---|---|")
        for s in TARGET_SCENES + [REAL_SCAN]:
            for n in sorted({edge(c) for c in R.select(scene=s, kernel="volpack")}):
                cs = R.select(kernel="fr_slice", scene=s, edge=n, threads=1)
                if not cs or (s != REAL_SCAN and n not in (128, 256, 512)):
                    continue
                tests = med(v_tested(c) for c in cs)
                hits = med(c["rays"]["hit"] for c in cs)
                rate = med(tests_per_s(c) for c in cs)
                v = R.cell("volpack", s, n)
                need = tests / (0.5 * v)
                d = dims_label(cs[0])
                L.append(f"| {s} | {d} | {tests / 1e6:.1f} M | {100 * (tests - hits) / tests:.1f} % | "
                         f"{rate / 1e9:.2f} | {need / 1e9:.1f} | {fmt_t(v)} |")
    L.append("")

    # T2: time to first image.
    L.append("### 2. Time to first image after a threshold change <= 0.05x VolPack's")
    L.append("")
    measured = all("threshold_change" in c for c in R.select(kernel="volpack") + R.select(kernel="fr_slice"))
    if measured:
        L.append("Time to first image = `threshold_change.prepare_s` + `threshold_change.first_frame_s` "
                 "(`timing.threshold_change`: the kernel's preparation at another threshold is kept, then "
                 "the case's threshold takes what the kernel can keep of it and renders one frame; fr_slice: "
                 "its layout serves every threshold, so one frame; VolPack: a new classification + one "
                 "frame); fr_ray, which prepares nothing: `first_frame_s`. Median over views, 1 thread.")
    else:
        L.append("Time to first image = `prepare_s` + `first_frame_s` (fr_slice: its slice layout and first "
                 "frame; fr_ray: no preparation; VolPack: classification + first render), median over views, "
                 "1 thread. These records have no `threshold_change` block (`timing.threshold_change`), so "
                 "fr_slice's figure includes a layout that a threshold change would not rebuild.")
    L.append("")
    L.append("| scene | dims | fr_ray | fr_slice | VolPack | best FR / VolPack | verdict |")
    L.append("|---|---|---|---|---|---|---|")
    t2 = []
    for s in scenes:
        for n in sorted({edge(c) for c in R.select(scene=s, kernel="volpack")}):
            v = R.cell("volpack", s, n, key=first_image_s)
            fr = {k: R.cell(k, s, n, key=first_image_s) for k in ["fr_ray", "fr_slice"]}
            best = min(x for x in fr.values() if x == x) if any(x == x for x in fr.values()) else float("nan")
            r = best / v
            if r == r:
                t2.append(r)
            d = dims_label(R.select(scene=s, edge=n)[0])
            L.append(f"| {s} | {d} | {fmt_t(fr['fr_ray'])} | {fmt_t(fr['fr_slice'])} | {fmt_t(v)} | "
                     f"{fmt_x(r)} | {verdict(r <= 0.05)} |")
    if t2:
        L.append("")
        L.append(f"{sum(r <= 0.05 for r in t2)} of {len(t2)} cells meet it (worst {max(t2):.3f}x, best {min(t2):.3f}x). "
                 "Why: the FR kernels need no classification (fr_ray prepares nothing; fr_slice's layout does "
                 "not depend on the threshold), so their time to first image is about one frame, while VolPack's "
                 "is its classification plus a frame; the target asks a frame to cost under 5 % of VolPack's "
                 "classification, which the frame times of target 1 rule out where they are slow.")
    L.append("")

    # T3: fr_slice >= 10 G tests/s per thread at 512^3 per major axis; fr_ray >= 0.3 G/s every direction.
    L.append("### 3. fr_slice >= 10 G voxel tests/s per thread at 512^3 for every major axis; fr_ray >= 0.3 G/s in every direction")
    L.append("")
    L.append("| kernel | dims | major axis | median G tests/s | worst view G tests/s | verdict |")
    L.append("|---|---|---|---|---|---|")
    fr_ray_ns = sorted({edge(c) for c in R.select(kernel="fr_ray") if c["scene"] != REAL_SCAN and edge(c) >= 128})
    for k, target, ns in [("fr_slice", 10e9, [512]), ("fr_ray", 0.3e9, fr_ray_ns)]:
        for n in ns:
            cs = [c for c in R.select(kernel=k, edge=n, threads=1) if c["scene"] != REAL_SCAN]
            for ax in "xyz":
                sub = [c for c in cs if major_axis(c["view"]["direction"]) == ax]
                if not sub:
                    continue
                rates = [tests_per_s(c) for c in sub]
                m, w = med(rates), min(rates)
                ok = (m >= target) if k == "fr_slice" else (w >= target)
                L.append(f"| {k} | {n}^3 | {ax} | {m / 1e9:.2f} | {w / 1e9:.2f} | {verdict(ok)} |")
    L.append("")
    if R.stream:
        big = max(R.stream)
        L.append(f"For scale: the streaming read of a uint8 volume runs at {R.stream[big] / 1e9:.2f} G voxels/s "
                 f"here ({big}^3, 1 thread); 10 G tests/s is {10e9 / R.stream[big]:.1f} times that, reachable only "
                 "where the tested voxels come from cache or each byte read answers several tests (64-lane masks).")
        L.append("")
    L.append("fr_slice's verdict is on the median over the views of that axis (all built-in scenes); fr_ray's "
             "on the worst view of all built-in scenes, at 128^3 and up (below, fixed per-frame costs dominate). "
             "The rate is the voxels decided per second: `visits.tested` + `visits.proven_empty` (proven empty "
             "by fr_slice's skipping without a test), early termination on, over the whole frame time.")
    L.append("")

    # T4: full_scan within 2x of streaming read.
    L.append("### 4. full_scan within 2x of the streaming-read bound")
    L.append("")
    if R.stream:
        L.append("| dims | full_scan G voxels/s (median, 1 thread) | streaming read G voxels/s | full_scan time / bound | verdict |")
        L.append("|---|---|---|---|---|")
        for n in sorted({edge(c) for c in R.select(kernel="full_scan")}):
            near = min(R.stream, key=lambda m: abs(math.log(m / n)))
            bound = R.stream[near]
            rate = med(tests_per_s(c) for c in R.select(kernel="full_scan", edge=n, threads=1))
            ratio = bound / rate
            L.append(f"| {n}^3 | {rate / 1e9:.2f} | {bound / 1e9:.2f}{'' if n in R.stream else f' (at {near}^3)'} | "
                     f"{ratio:.2f}x | {verdict(ratio <= 2)} |")
        L.append("")
        L.append("Why it misses, from measurement: the harness tiles the (k1, k2) rectangle in blocks of `grain` "
                 "rays (16 by default, the same partitioning for every kernel), and a tile of full_scan reads, per "
                 "slice, only the rows of its own rays: runs of about `grain` voxels, each with its own set-up, "
                 "spread over cache lines shared with neighbouring tiles. The grain table below measures it.")
    else:
        L.append("No streaming-read measurement in this run (results/performance_stream.json missing).")
    L.append("")
    if R.grain_cases:
        gc = R.grain_cases
        L.append("### Tile size (grain), 512^3, 1 thread (`configs/performance_grain.json`, median over 3 views)")
        L.append("")
        grains = sorted({c["grain"] for c in gc})
        L.append("| kernel | scene | " + " | ".join(f"grain {g}" for g in grains) + " | G voxels/s at the largest grain |")
        L.append("|---|---|" + "---|" * len(grains) + "---|")
        for k in sorted({c["kernel"] for c in gc}):
            for s in sorted({c["scene"] for c in gc}):
                row = []
                for g in grains:
                    cs = [c for c in gc if c["kernel"] == k and c["scene"] == s and c["grain"] == g]
                    row.append(fmt_t(med(c["time"]["median_s"] for c in cs)))
                cs = [c for c in gc if c["kernel"] == k and c["scene"] == s and c["grain"] == grains[-1]]
                vox = med(c["dims"][0] * c["dims"][1] * c["dims"][2] / c["time"]["median_s"] for c in cs)
                L.append(f"| {k} | {s} | " + " | ".join(row) + f" | {vox / 1e9:.2f} |")
        L.append("")
        fs = [c for c in gc if c["kernel"] == "full_scan" and c["grain"] == grains[-1] and edge(c) == 512]
        if fs and 512 in R.stream:
            vox = med(c["dims"][0] * c["dims"][1] * c["dims"][2] / c["time"]["median_s"] for c in fs)
            r = R.stream[512] / vox
            L.append(f"With tiles of {grains[-1]} rays full_scan reads {vox / 1e9:.2f} G voxels/s at 512^3, "
                     f"{r:.2f}x the streaming-read time: target 4 {verdict(r <= 2)} at that grain, missed at the "
                     "default grain 16 (the sweeps above). The longer runs, not the vector width, close the gap.")
            L.append("")

    # T5: threads.
    L.append("### 5. 2 threads >= 1.8x 1 thread at 512^3")
    L.append("")
    L.append("| kernel | scene | 1 thread | 2 threads | speedup | verdict |")
    L.append("|---|---|---|---|---|---|")
    sp = []
    for k in kernels:
        for s in scenes:
            a, b = R.cell(k, s, 512, 1), R.cell(k, s, 512, 2)
            if a == a and b == b:
                sp.append((k, a / b))
                L.append(f"| {k} | {s} | {fmt_t(a)} | {fmt_t(b)} | {a / b:.2f}x | "
                         f"{speedup_verdict(a / b, 2, 1.8)} |")
    L.append("")
    over = [x for _, x in sp if drc_results.impossible_speedup(x, 2)]
    if over:
        L.append(f"{len(over)} of {len(sp)} speedups ({min(over):.2f}x-{max(over):.2f}x) exceed the 2 threads "
                 "used: impossible on two vCPUs, so they are flagged, not counted as met, and not plotted. "
                 "They say that the 1-thread case was slow, not that 2 threads were fast: the two vCPUs are "
                 "unequal (../shared/design/bit-slice.md), and a 1-thread case runs on whichever the scheduler "
                 "gives it, minutes apart from its 2-thread case.")
        L.append("")
    L.append("VolPack is single-threaded: its 2-thread cases measure the same single thread (the harness "
             "hands it the whole screen as one tile).")
    # The frame is the cast plus the image stages, both parallel (the stages over screen rows): split them.
    def part(k, s, t, stages):
        cs = R.select(kernel=k, scene=s, edge=512, threads=t)
        if not cs:
            return float("nan")
        st = [sum(c.get("stages_s", {}).values()) for c in cs]
        return med(st) if stages else med(c["time"]["median_s"] - x for c, x in zip(cs, st))
    rows = []
    for k in kernels:
        if k == "volpack":
            continue
        for s in scenes:
            c1, c2 = part(k, s, 1, False), part(k, s, 2, False)
            w1, w2 = part(k, s, 1, True), part(k, s, 2, True)
            if c1 == c1 and c2 == c2 and c2 > 0 and w2 == w2 and w2 > 0:
                flag = lambda x: f"{x:.2f}x" + (
                    " (impossible)" if drc_results.impossible_speedup(x, 2) else "")
                rows.append(f"| {k} | {s} | {fmt_t(c1)} | {fmt_t(c2)} | {flag(c1 / c2)} | {fmt_t(w1)} | "
                            f"{fmt_t(w2)} | {flag(w1 / w2)} |")
    if rows:
        L.append("")
        L.append("The frame is the cast, which runs on oneTBB over the ray tiles, plus the image stages (here the "
                 "warp onto the screen), which run on oneTBB over screen rows. Split from the same records "
                 "(`stages_s`):")
        L.append("")
        L.append("| kernel | scene | cast, 1 thread | cast, 2 threads | cast speedup | stages, 1 thread | "
                 "stages, 2 threads | stages speedup |")
        L.append("|---|---|---|---|---|---|---|---|")
        L.extend(rows)
        L.append("")
        L.append("Where the cast is short (fr_slice with skipping), the warp is a large part of the frame, so the "
                 "frame scales as the warp does; full_scan's long cast scales as the cast does.")
    if R.machine:
        L.append(f"Machine load: the load average was {R.machine.get('loadavg_before', '?')} before and "
                 f"{R.machine.get('loadavg_after', '?')} after the run on {ctx.get('cores')} cores "
                 "(other jobs on a shared machine take cores from the second thread).")
    L.append("")

    # VolPack ratios per dims.
    L.append("## Ratio to VolPack per dims (1 thread, median over scenes of the per-scene median over views)")
    L.append("")
    L.append("| dims | " + " | ".join(k for k in kernels if k != "volpack") + " |")
    L.append("|---|" + "---|" * (len(kernels) - 1))
    for n in sorted({edge(c) for c in R.select(kernel="volpack")}):
        row = []
        for k in [k for k in kernels if k != "volpack"]:
            rs = []
            for s in scenes:
                a, b = R.cell(k, s, n), R.cell("volpack", s, n)
                if a == a and b == b:
                    rs.append(a / b)
            row.append(fmt_x(med(rs)) if rs else "—")
        L.append(f"| {dims_label(R.select(kernel='volpack', edge=n)[0])} | " + " | ".join(row) + " |")
    L.append("")
    L.append("VolPack's classification (prepare) per case, median over views, 1 thread: " + ", ".join(
        f"{s} {n}^3 {fmt_t(R.cell('volpack', s, n, key=lambda c: c['prepare_s']))}"
        for s in TARGET_SCENES for n in sorted({edge(c) for c in R.select(scene=s, kernel='volpack')})))
    L.append("")
    L.append("## Plots")
    L.append("")
    for f in files:
        L.append(f"![{f}]({f})")
        L.append("")
    return "\n".join(L) + "\n"


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "results")
    R = Results(root)
    files = plots(R, root)
    md = report(R, files)
    out = os.path.join(root, "performance.md")
    with open(out + ".tmp", "w") as f:
        f.write(md)
    os.replace(out + ".tmp", out)
    print(f"wrote {out} and {', '.join(files)}")


if __name__ == "__main__":
    main()
