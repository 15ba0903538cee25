"""Composes tools/gallery.sh's renders into one labelled PNG: rows are subjects, columns looks."""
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
fig.tight_layout()
fig.savefig(out, dpi=100)
