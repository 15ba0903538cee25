#!/usr/bin/python3
"""drc from Python, end to end: load a real volume (the brainsmall MRI head), render it with four
kernels, compare them against each other, and plot the images and the frame times.

    PYTHONPATH=build/python /usr/bin/python3 tools/python_example.py [--out results/python_example.png]
        [--volume configs/volumes/brainsmall.nhdr] [--threshold 40] [--repeat 20]

Writes one PNG: the shaded image of each kernel, where its hit mask differs from fr_ray's, and the
median frame time (prepare apart) of each, with the machine's load in the caption.
"""
import argparse
import os
import subprocess
import sys

import numpy as np

import drc


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--volume", default="configs/volumes/brainsmall.nhdr")
    ap.add_argument("--threshold", type=float, default=40)
    ap.add_argument("--direction", default="3,-5,2")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--out", default="results/python_example.png")
    a = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    volume, meta = drc.load(a.volume)
    direction = tuple(int(c) for c in a.direction.split(","))
    print(f"{a.volume}: {meta['dims']} {meta['dtype']} (numpy shape {volume.shape})", file=sys.stderr)
    kernels = ["fr_ray", "fr_slice", "full_scan", "dda"]
    runs = {}
    for k in kernels:
        runs[k] = drc.render(volume, direction=direction, kernel=k, threshold=a.threshold,
                             threads=1, repeat=a.repeat)
        rec = runs[k]["record"]
        print(f"{k:>10}: median {1e3 * rec['time']['median_s']:.3f} ms, "
              f"prepare {1e3 * rec['prepare_s']:.3f} ms, rays hit {rec['rays']['hit']}",
              file=sys.stderr)
    ref = runs["fr_ray"]
    for k in ("fr_slice", "full_scan"):  # the same exact rays: equal bit for bit
        assert np.array_equal(runs[k]["ray_image"], ref["ray_image"]), k
    load = os.getloadavg()[0]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip() or "?"

    fig, axes = plt.subplots(2, len(kernels) + 1, figsize=(3.2 * (len(kernels) + 1), 6.6))
    for i, k in enumerate(kernels):
        r = runs[k]
        axes[0, i].imshow(r["shade"], cmap="gray", origin="lower", vmin=0, vmax=1)
        axes[0, i].set_title(f"{k}\n{1e3 * r['record']['time']['median_s']:.2f} ms/frame")
        diff = r["hit"] != ref["hit"]
        axes[1, i].imshow(diff, cmap="magma", origin="lower", vmin=0, vmax=1)
        axes[1, i].set_title(f"hit mask vs fr_ray: {100 * diff.mean():.2f}% differ")
        for ax in axes[:, i]:
            ax.set_xticks([]), ax.set_yticks([])
    dd = np.where(ref["hit"] & runs["dda"]["hit"], runs["dda"]["depth"] - ref["depth"], np.nan)
    im = axes[0, -1].imshow(dd, cmap="coolwarm", origin="lower", vmin=-1.5, vmax=1.5)
    axes[0, -1].set_title("depth: dda - fr_ray (voxels)")
    fig.colorbar(im, ax=axes[0, -1], fraction=0.046)
    axes[0, -1].set_xticks([]), axes[0, -1].set_yticks([])
    t = [1e3 * runs[k]["record"]["time"]["median_s"] for k in kernels]
    p = [1e3 * runs[k]["record"]["prepare_s"] for k in kernels]
    axes[1, -1].barh(kernels, t, label="frame (median)")
    axes[1, -1].barh(kernels, p, left=t, label="prepare (once)", alpha=0.5)
    axes[1, -1].set_xlabel("ms, 1 thread")
    axes[1, -1].legend(fontsize=8)
    fig.suptitle(f"drc.render on {os.path.basename(a.volume)} {meta['dims']}, threshold "
                 f"{a.threshold:g}, direction {direction}")
    fig.text(0.01, 0.005, f"commit {commit}, {os.uname().nodename}, load {load:.1f}, "
             f"{a.repeat} timed frames per kernel", fontsize=7)
    fig.tight_layout(rect=(0, 0.02, 1, 0.96))
    fig.savefig(a.out + ".tmp.png", dpi=90)
    os.replace(a.out + ".tmp.png", a.out)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
