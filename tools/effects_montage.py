#!/usr/bin/python3
"""Montage of the projections of results/effects.json (drc run configs/effects.json): one row per
scene, one column per projection (first_hit, mip, xray, composite), each panel titled with its
median frame time and the image stages that ran with their times.

Usage: /usr/bin/python3 tools/effects_montage.py [RESULTS.json] [OUT.png] [--kernel fr_ray]
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drc_results  # noqa: E402

PROJECTIONS = ["first_hit", "mip", "xray", "composite"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="?", default="results/effects.json")
    ap.add_argument("out", nargs="?", default="results/effects_montage.png")
    ap.add_argument("--kernel", default="fr_ray", help="kernel whose images are shown (default fr_ray)")
    a = ap.parse_args()
    try:
        with open(a.results) as f:
            doc = json.load(f)
        cases = doc["cases"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"effects_montage: cannot read {a.results}: {e}")
    cases = [c for c in cases if c["kernel"] == a.kernel and "images" in c]
    if not cases:
        sys.exit(f"effects_montage: no cases of kernel {a.kernel} with images in {a.results}")
    scenes = list(dict.fromkeys(c["scene"] for c in cases))
    fig, axes = plt.subplots(len(scenes), len(PROJECTIONS), figsize=(3.2 * len(PROJECTIONS), 3.5 * len(scenes)),
                             squeeze=False)
    base = os.path.dirname(os.path.abspath(a.results))
    for r, scene in enumerate(scenes):
        for col, proj in enumerate(PROJECTIONS):
            ax = axes[r][col]
            ax.axis("off")
            hit = [c for c in cases if c["scene"] == scene and c["effects"]["projection"] == proj]
            if not hit:
                ax.set_title(f"{scene}\n{proj}: not in results", fontsize=8)
                continue
            c = hit[0]
            path = c["images"]["shade"]
            if not os.path.exists(path):
                path = os.path.join(base, os.path.basename(os.path.dirname(path)), os.path.basename(path))
            img = mpimg.imread(path)
            ax.imshow(img, cmap="gray" if img.ndim == 2 else None, vmin=0, vmax=1)
            stages = ", ".join(f"{k} {1e3 * v:.2f}" for k, v in sorted(c["stages_s"].items())) or "none"
            ax.set_title(f"{scene} {proj}\nframe {1e3 * c['time']['median_s']:.1f} ms; stages (ms): {stages}",
                         fontsize=7)
    fig.suptitle(f"{a.kernel}: the same FR rays, four projections (drc run configs/effects.json)", fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    drc_results.footer(fig, doc, cases)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
