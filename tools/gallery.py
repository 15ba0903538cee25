"""Composes tools/gallery.sh's renders into one labelled PNG: rows are subjects, columns looks."""
import json
import platform
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

work, out = sys.argv[1], sys.argv[2]
rows = [("c60", "C60 scene 128³"), ("protein", "1PGP protein (PDB) 160³"),
        ("head", "brainsmall MRI 128x128x84")]
cols = [("old", "previous default\nforward normals, nearest warp"),
        ("new", "new default\ncentral normals, bilinear warp, --fit"),
        ("phong", "new default + --shading phong\n--supersample 2")]
fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.2 * len(cols), 3.3 * len(rows)))
for r, (name, row_label) in enumerate(rows):
    for c, (look, col_label) in enumerate(cols):
        ax = axes[r][c]
        ax.imshow(mpimg.imread(f"{work}/{name}_{look}.png"), cmap="gray", vmin=0, vmax=1)
        ax.set_xticks([])
        ax.set_yticks([])
        if r == 0:
            ax.set_title(col_label, fontsize=9)
        if c == 0:
            ax.set_ylabel(row_label, fontsize=9)
fig.suptitle("drc render: default look, fr_slice, 400x400", fontsize=11)


# The accuracy figures that chose the default: fr_ray's two looks in results/accuracy.json
# (c60 at threshold 110, centre depth), read from the file, not restated.
def accuracy_of(normals, warp, scene="c60"):
    with open("results/accuracy.json") as f:
        doc = json.load(f)
    for rec in doc["cases"]:
        e = rec["effects"]
        if (rec["kernel"] == "fr_ray" and rec["scene"] == scene and e["normals"] == normals
                and e["warp"] == warp and e.get("fr_depth", "centre") == "centre"
                and rec["threshold"] == 110):
            return rec["accuracy"], doc["contexts"][rec.get("context", 0)]
    raise SystemExit(f"gallery: results/accuracy.json has no fr_ray {normals}/{warp} case on {scene}")


old_acc, ctx = accuracy_of("forward", "nearest")
new_acc, _ = accuracy_of("central", "bilinear")
commit = subprocess.run(["git", "rev-parse", "--short=10", "HEAD"], capture_output=True,
                        text=True).stdout.strip()
footer = (f"chosen by results/accuracy.md (fr_ray, c60 96³, thr 110; commit "
          f"{str(ctx.get('git_commit', '?'))[:10]}): normal error {old_acc['normal_mean_deg']:.1f}° -> "
          f"{new_acc['normal_mean_deg']:.1f}° mean, depth RMSE {old_acc['depth_rmse']:.2f} -> "
          f"{new_acc['depth_rmse']:.2f} voxels, depth p95 {old_acc['depth_p95_abs']:.1f} -> "
          f"{new_acc['depth_p95_abs']:.1f} (silhouette blending)\n"
          f"rendered at commit {commit} on {platform.node()} ({ctx.get('cpu', '?')})")
fig.text(0.5, 0.005, footer, ha="center", va="bottom", fontsize=7)
fig.tight_layout(rect=(0, 0.05, 1, 1))
fig.savefig(out, dpi=100)
