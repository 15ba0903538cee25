#!/usr/bin/python3
"""What accuracy costs in time, from drc results files with "accuracy": true (reads results only).

Writes, for results/accuracy.json (the knobs at one size) and results/accuracy_resolution.json
(the same scene voxelized at several sizes):
  results/accuracy_pareto.png      time per frame (log) against each error metric, one marker per
                                   kernel setting, the Pareto front drawn, one row per scene;
  results/accuracy_resolution.png  depth RMSE and normal error against volume size;
  results/accuracy.md              the tables and a few sentences derived from the numbers.

Usage: tools/accuracy.py [ACCURACY.json] [RESOLUTION.json] [OUT_DIR]
Needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drc_results  # noqa: E402

METRICS = [("silhouette_pct", "silhouette error [% pixels]"),
           ("depth_median_abs", "median |depth error| [voxels]"),
           ("depth_p95_abs", "p95 |depth error| [voxels]"),
           ("normal_mean_deg", "mean normal error [deg]"),
           ("psnr_db", "PSNR of the shaded image [dB] (higher is better)")]


def setting(c):
    k = c["kernel"]
    e = c.get("effects", {})
    parts = [k]
    if k.startswith("fr_") or k.startswith("full_scan"):
        parts.append(f"{e.get('normals')}/{e.get('warp')}")
        if e.get("fr_depth", "centre") != "centre":
            parts.append(f"depth={e['fr_depth']}")
    elif k == "raymarch":
        parts.append(f"h={c.get('step')}{'' if c.get('refine') else ' no-refine'}")
    else:
        parts.append(e.get("normals", ""))
    ss = c.get("screen", {}).get("supersample", 1)
    if ss > 1:
        parts.append(f"{ss}x{ss} rays/pixel")
    return " ".join(parts)


def pareto(points, better_low=True):
    """Indices of points (time, err) not dominated by any other."""
    front = []
    for i, (t, e) in enumerate(points):
        dominated = False
        for j, (t2, e2) in enumerate(points):
            if j == i:
                continue
            ok_e = e2 <= e if better_low else e2 >= e
            strict = t2 < t or (e2 < e if better_low else e2 > e)
            if t2 <= t and ok_e and strict:
                dominated = True
                break
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def load(path):
    with open(path) as f:
        doc = json.load(f)
    cases = [c for c in doc["cases"] if "accuracy" in c and "depth_rmse" in c["accuracy"]]
    for c in cases:  # one study per scene and threshold (the config may sweep thresholds)
        c["study"] = f"{c['scene']} @ {c['threshold']:g}"
    return doc, cases


def metric(c, m):
    return c["accuracy"].get(m, float("nan"))


def sentences(sc):
    """A few sentences a reader can act on, from the medians (the headline metric)."""
    L = []
    by = lambda k: [c for c in sc if c["kernel"] == k]
    fr = [c for c in by("fr_ray") if c["effects"].get("fr_depth", "centre") == "centre"]
    fr_entry = [c for c in by("fr_ray") if c["effects"].get("fr_depth") == "entry"]
    rm = by("raymarch")
    med = lambda c: c["accuracy"]["depth_median_abs"]
    if fr:
        best_fr = min(fr, key=med)
        fast_fr = min(fr, key=lambda c: c["time"]["median_s"])
        for k in ("dda_f64", "dda", "openvdb", "raymarch"):
            ks = [c for c in by(k) if c["screen"]["supersample"] == 1]
            if ks:
                b = min(ks, key=med)
                L.append(f"- {setting(b)}: median depth error {med(b):.3f} voxel, "
                         f"{med(best_fr) / max(med(b), 1e-9):.1f}x better than fr_ray's best "
                         f"({setting(best_fr)}, {med(best_fr):.3f}), at "
                         f"{b['time']['median_s'] / fast_fr['time']['median_s']:.1f}x fr_ray's fastest frame.")
        if fr_entry:
            be = min(fr_entry, key=med)
            same = [c for c in fr if c["effects"].get("normals") == be["effects"].get("normals")
                    and c["effects"].get("warp") == be["effects"].get("warp")]
            if same:
                s0 = same[0]
                L.append(f"- FR half-step bias: at the voxel centre fr_ray's depth bias is "
                         f"{s0['accuracy']['depth_bias']:+.3f} voxel (median {med(s0):.3f}); taken at the ray's "
                         f"entry into the hit voxel {be['accuracy']['depth_bias']:+.3f} (median {med(be):.3f}), "
                         f"at {be['time']['median_s'] / s0['time']['median_s']:.2f}x the frame time ({setting(be)}).")
        rims = [c["accuracy"]["rim_pct"] for c in sc
                if c["screen"]["supersample"] == 1 and "rim_pct" in c["accuracy"]]
        if rims and max(rims) > 0:
            a = best_fr["accuracy"]
            L.append(f"- Rim pixels (both hit, > 3 voxels apart): {min(rims):.2f}-{max(rims):.2f} % of the pixels "
                     "both hit, in every kernel: geometry (which surface a pixel's ray meets first at a "
                     f"silhouette), not discretization; for fr_ray's best they make the RMSE {a['depth_rmse']:.2f} "
                     f"against {a.get('depth_rmse_no_rim', float('nan')):.2f} without them, so the RMSE ranks rims, "
                     "the median ranks the kernels.")
    if rm:
        steps = sorted({c["step"] for c in rm if c.get("refine")}, reverse=True)
        seq = []
        for h in steps:
            cs = [c for c in rm if c.get("refine") and c["step"] == h and c["screen"]["supersample"] == 1]
            if cs:
                seq.append((h, med(min(cs, key=lambda c: c["time"]["median_s"]))))
        L.append("- raymarch median depth error as h shrinks (refined, 1 ray/pixel): " +
                 ", ".join(f"h={h}: {e:.3f}" for h, e in seq) + ".")
    dd = {k: [c for c in sc if c["kernel"] == k and c["screen"]["supersample"] == 1] for k in ("dda", "dda_f64")}
    if dd["dda"] and dd["dda_f64"]:
        a, b = dd["dda"][0]["accuracy"], dd["dda_f64"][0]["accuracy"]
        L.append(f"- dda float vs double here: median {a['depth_median_abs']:.4f} vs {b['depth_median_abs']:.4f}, "
                 f"silhouette {a['silhouette_pct']:.3f}% vs {b['silhouette_pct']:.3f}% (near the origin "
                 "float is as good as double; see results/hard_cases.md for far from it).")
    return L


def main():
    acc = sys.argv[1] if len(sys.argv) > 1 else "results/accuracy.json"
    res = sys.argv[2] if len(sys.argv) > 2 else "results/accuracy_resolution.json"
    out = sys.argv[3] if len(sys.argv) > 3 else "results"
    doc, cases = load(acc)
    if not cases:
        sys.exit(f"{acc}: no cases with accuracy metrics")
    scenes = sorted({c["study"] for c in cases})
    machine = drc_results.machine_line(doc, cases)

    fig, axes = plt.subplots(len(scenes), len(METRICS), figsize=(5 * len(METRICS), 4.2 * len(scenes)),
                             squeeze=False)
    colors = {"fr_ray": "tab:blue", "fr_slice": "tab:cyan", "full_scan": "tab:gray",
              "dda": "tab:orange", "dda_f64": "tab:red", "raymarch": "tab:green",
              "openvdb": "tab:purple", "volpack": "tab:brown"}
    for row, scene in enumerate(scenes):
        sc = [c for c in cases if c["study"] == scene]
        for col, (m, label) in enumerate(METRICS):
            ax = axes[row][col]
            keep = [c for c in sc if metric(c, m) == metric(c, m)]  # results without the metric: skipped
            if not keep:
                ax.set_axis_off()
                continue
            sc_m, pts = keep, [(c["time"]["median_s"], metric(c, m)) for c in keep]
            for c, (t, e) in zip(sc_m, pts):
                ax.scatter(e, t, color=colors.get(c["kernel"], "black"), s=22)
            front = pareto(pts, better_low=(m != "psnr_db"))
            ax.plot([pts[i][1] for i in front], [pts[i][0] for i in front], "k--", lw=1, label="Pareto front")
            ax.set_yscale("log")
            ax.set_xlabel(label)
            ax.set_ylabel("time per frame [s]")
            ax.set_title(f"{scene}", fontsize=9)
            ax.grid(True, alpha=0.3)
        handles = [plt.Line2D([], [], marker="o", ls="", color=v, label=k) for k, v in colors.items()
                   if any(c["kernel"] == k for c in sc)]
        axes[row][0].legend(handles=handles + [plt.Line2D([], [], ls="--", color="k", label="Pareto front")],
                            fontsize=7)
    fig.suptitle(f"What accuracy costs in time ({machine})", fontsize=9)
    fig.tight_layout()
    os.makedirs(out, exist_ok=True)
    drc_results.footer(fig, doc, cases)
    fig.savefig(os.path.join(out, "accuracy_pareto.png"), dpi=90)

    lines = ["# What accuracy costs in time", "",
             f"Generated by `tools/accuracy.py` from `{acc}` and `{res}` (`drc run configs/accuracy.json`, "
             "`drc run configs/accuracy_resolution.json`). Every kernel renders the same scene and screen; "
             "the truth is the exact first hit of each pixel's real ray against the analytic scene "
             "(spheres and capped cylinders for `c60`, the analytic Marschner-Lobb function with "
             "bisection for `marschner_lobb`). Metric definitions are in the README. "
             f"Machine: {machine}.", "",
             "![Pareto fronts](accuracy_pareto.png)", ""]
    lines += ["How to read the tables: the headline is the **median** and **p95** of |depth error| over the "
              "pixels kernel and truth both hit, and the **silhouette** error (pixels whose hit/miss differs); "
              "RMSE stands beside them, with and without the **rim pixels** (both hit, but more than "
              "3 voxels apart: kernel and truth see different surfaces, a front sphere's rim over a back "
              "one), which are counted apart so they are seen, not averaged in. Each kernel sits at its "
              "fair iso-value: the binary scenes (`value` param: every primitive 220, outside 0) at the "
              "midpoint 110, where the trilinear iso-surface of raymarch lies on the true surface; the "
              "truth honours the threshold (a primitive is object iff its value >= threshold). "
              "`depth=entry` is fr_ray with its depth taken where the FR ray enters the hit voxel "
              "(`fr_depth: entry`) instead of at the voxel's centre, which sits half an FR step, "
              "|d| / (2w) voxel, behind the surface on average. The spheres scene at threshold 200 checks the "
              "threshold-true truth (its 24 spheres have values 60-254; those below 200 are left out of the "
              "volume and the truth alike); its spheres differ in value, so no single threshold is "
              "raymarch's fair iso there. `c60` (atoms 220, bonds 120) at 60 and 110 shows what an unfair "
              "iso-value costs raymarch and that the binary kernels do not move.", ""]
    for scene in scenes:
        sc = sorted((c for c in cases if c["study"] == scene), key=lambda c: c["time"]["median_s"])
        d = sc[0]["dims"]
        lines += [f"## `{sc[0]['scene']}` at {d[0]}x{d[1]}x{d[2]}, threshold {sc[0]['threshold']:g}", "",
                  "| setting | time / frame | depth median abs | depth p95 abs | silhouette % | depth RMSE | "
                  "RMSE without rims | rim pixels | depth bias | normal mean | normal p95 | PSNR dB |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for c in sc:
            a = c["accuracy"]
            lines.append(f"| {setting(c)} | {c['time']['median_s'] * 1e3:.3g} ms | {a['depth_median_abs']:.3f} | "
                         f"{metric(c, 'depth_p95_abs'):.3f} | {a['silhouette_pct']:.2f} | {a['depth_rmse']:.3f} | "
                         f"{metric(c, 'depth_rmse_no_rim'):.3f} | {a.get('rim_pixels', 0)} ({metric(c, 'rim_pct'):.2f} %) | "
                         f"{a['depth_bias']:+.3f} | {a['normal_mean_deg']:.1f} | {a['normal_p95_deg']:.1f} | "
                         f"{a['psnr_db']:.1f} |")
        lines.append("")
        lines += sentences(sc)
        lines.append("")

    if os.path.exists(res):
        rdoc, rcases = load(res)
        if rcases:
            fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
            for k in sorted({c["kernel"] for c in rcases}):
                kc = sorted((c for c in rcases if c["kernel"] == k), key=lambda c: c["dims"][0])
                xs = [c["dims"][0] for c in kc]
                axes[0].plot(xs, [c["accuracy"]["depth_median_abs"] for c in kc], marker="o", label=f"{k} median")
                axes[0].plot(xs, [c["accuracy"]["depth_median_abs"] * 128 / c["dims"][0] for c in kc], marker="x",
                             ls=":", label=f"{k} median in 128^3 voxels")
                axes[1].plot(xs, [c["accuracy"]["normal_mean_deg"] for c in kc], marker="o", label=k)
            for ax, yl in zip(axes, ["median |depth error| [voxels of the volume]", "mean normal error [deg]"]):
                ax.set_xscale("log", base=2)
                ax.set_xlabel("volume edge N")
                ax.set_ylabel(yl)
                ax.grid(True, alpha=0.3)
                ax.legend(fontsize=7)
            fig.suptitle("c60 voxelized at growing resolution", fontsize=9)
            fig.tight_layout()
            drc_results.footer(fig, rdoc, rcases)
            fig.savefig(os.path.join(out, "accuracy_resolution.png"), dpi=90)
            lines += ["## Resolution", "", "![resolution](accuracy_resolution.png)", "",
                      "| kernel | N | time / frame | depth median abs [voxels] | p95 | median in 128^3 voxels | "
                      "silhouette % | RMSE | rim pixels % | normal mean |",
                      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
            for c in sorted(rcases, key=lambda c: (c["kernel"], c["dims"][0])):
                a = c["accuracy"]
                lines.append(f"| {c['kernel']} | {c['dims'][0]} | {c['time']['median_s'] * 1e3:.3g} ms | "
                             f"{a['depth_median_abs']:.3f} | {metric(c, 'depth_p95_abs'):.3f} | "
                             f"{a['depth_median_abs'] * 128 / c['dims'][0]:.3f} | {a['silhouette_pct']:.2f} | "
                             f"{a['depth_rmse']:.3f} | {metric(c, 'rim_pct'):.2f} | {a['normal_mean_deg']:.1f} |")
            lines.append("")
    diffs = sorted({c["images"]["difference"] for c in cases if "images" in c and "difference" in c["images"]})
    if diffs:
        lines += ["## Difference images (one view)", "",
                  "Grey level: |depth error| from 0 (black) to 2 voxels (white) where both hit; red: only the "
                  "kernel hits; blue: only the truth hits.", ""]
        base = os.path.dirname(os.path.abspath(os.path.join(out, "accuracy.md")))
        for d in diffs:
            name = os.path.basename(d)
            if "fr_ray" in name and "ncentral" in name and "wbilinear" in name or \
               ("raymarch" in name and "h0.1|" in d.replace("_", "|") and "norefine" not in name) or \
               name.endswith("dda_f64_dir_-3_5_-7__S0_t0_g16_auto_first_hit_thr60_diff.png") or \
               ("fr_ray" in name and name.endswith("thr60_diff.png")) or ("fr_ray" in name and name.endswith("thr0.5_diff.png")):
                lines.append(f"![{name}]({os.path.relpath(os.path.abspath(d), base)})")
        lines.append("")
    path = os.path.join(out, "accuracy.md")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(path + ".tmp", path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
