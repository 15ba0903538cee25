#!/usr/bin/python3
"""Fingerprint the frames of a config, to show a refactor changed no behaviour.

  tools/frame_fingerprint.py DRC_BINARY OUTDIR [--config configs/paper_table.json] [--dims 128] [-j 2]
      renders every case of the config's sweep at one size (all its kernels, every view of its
      view preset, every scene of its setup; 1 thread) with
      `drc render --ray-image --out --depth --json` and writes OUTDIR/fingerprint.txt: one line per
      case and output, `SCENE KERNEL VIEW (DIRECTION) OUTPUT SHA256`, for the ray image (ray-space
      kernels), the screen image (PNG), the screen depth (PFM) and the JSON record's counters
      (`rays` and `visits`; timings and the record's other fields excluded, so a change of record
      shape alone does not count as a change of behaviour).
  tools/frame_fingerprint.py --compare BEFORE.txt AFTER.txt
      prints the lines that differ and exits 1 if any do (0: byte-identical frames).

The paper12 directions are computed as harness/core/views.cpp does (Fibonacci spiral, quantized
with S = 1024 by round-half-away-from-zero); each record's `direction` is checked against them.
"""
import argparse
import concurrent.futures
import hashlib
import json
import math
import os
import subprocess
import sys


def llround(x):
    r = math.floor(abs(x))
    if abs(x) - r >= 0.5:
        r += 1
    return int(math.copysign(r, x)) if r else 0


def quantize(u, precision):
    m = max(abs(v) for v in u)
    return [llround(precision * v / m) for v in u]


def preset_views(name, precision):
    if name == "paper12":
        golden = 2.39996322972865332
        views = []
        for i in range(12):
            z = 1.0 - (2.0 * i + 1.0) / 12.0
            r = math.sqrt(1.0 - z * z)
            theta = golden * i
            eye = [r * math.cos(theta), r * math.sin(theta), z]
            views.append((f"v{i:02d}", quantize([-eye[0], -eye[1], -eye[2]], precision)))
        return views
    if name == "axes6":
        return [("+x", [1, 0, 0]), ("-x", [-1, 0, 0]), ("+y", [0, 1, 0]), ("-y", [0, -1, 0]),
                ("+z", [0, 0, 1]), ("-z", [0, 0, -1])]
    sys.exit(f"frame_fingerprint: unknown view preset {name}")


def as_list(v):
    return v if isinstance(v, list) else [v]


def kernel_spaces(drc):
    """kernel name -> 'rays' or 'pixels', from `drc list`."""
    out = subprocess.run([drc, "list"], check=True, capture_output=True, text=True).stdout
    spaces, in_kernels = {}, False
    for line in out.splitlines():
        if line == "kernels:":
            in_kernels = True
            continue
        if not line.startswith("  "):
            in_kernels = False
        fields = line.split()
        if in_kernels and len(fields) >= 4 and fields[3] in ("rays", "pixels"):
            spaces[fields[0]] = fields[3]
    return spaces


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def render_case(drc, outdir, case):
    scene, kernel, view, direction, space, sweep, seed, dims = case
    stem = os.path.join(outdir, f"{scene}_{kernel}_{view}")
    cmd = [drc, "render", "--scene", scene, "--dims", str(dims), "--seed", str(seed),
           "--kernel", kernel, "--dir", ",".join(map(str, direction)), "--threads", "1",
           "--normals", "forward", "--warp", "nearest",  # the look the configs record
           "--out", stem + ".png", "--depth", stem + ".depth.pfm", "--json", stem + ".json"]
    if "threshold" in sweep:
        cmd += ["--threshold", str(as_list(sweep["threshold"])[0])]
    if "step" in sweep and kernel == "raymarch":  # the one kernel that reads the step
        cmd += ["--step", str(as_list(sweep["step"])[0])]
    if space == "rays":
        cmd += ["--ray-image", stem + ".rays.pfm"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    with open(stem + ".json") as f:
        rec = json.load(f)
    got = rec["direction"] if "direction" in rec else rec["view"]["direction"]  # before / after
    if got != direction:
        sys.exit(f"frame_fingerprint: {stem}: direction {got} != {direction}")
    counters = json.dumps({"rays": rec["rays"], "visits": rec["visits"]}, sort_keys=True)
    name = f"{scene} {kernel} {view} ({','.join(map(str, direction))})"
    lines = []
    if space == "rays":
        lines.append(f"{name} ray_image {sha(stem + '.rays.pfm')}")
    lines.append(f"{name} screen_png {sha(stem + '.png')}")
    lines.append(f"{name} screen_depth {sha(stem + '.depth.pfm')}")
    lines.append(f"{name} counters {hashlib.sha256(counters.encode()).hexdigest()}")
    return lines


def fingerprint(args):
    with open(args.config) as f:
        cfg = json.load(f)
    sweep, setup = cfg["sweep"], cfg.get("setup", {})
    precision = as_list(sweep.get("precision", 1024))[0]
    views = preset_views(sweep["views"], precision) if isinstance(sweep["views"], str) else None
    if views is None:
        sys.exit("frame_fingerprint: only view presets are supported")
    spaces = kernel_spaces(args.drc)
    os.makedirs(args.outdir, exist_ok=True)
    cases = []
    for scene in as_list(setup["scenes"]):
        for kernel in as_list(sweep["kernels"]):
            if kernel not in spaces:
                sys.exit(f"frame_fingerprint: {args.drc} has no kernel {kernel}")
            for view, direction in views:
                cases.append((scene, kernel, view, direction, spaces[kernel], sweep,
                              setup.get("seed", 1), args.dims))
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda c: render_case(args.drc, args.outdir, c), cases))
    path = os.path.join(args.outdir, "fingerprint.txt")
    with open(path + ".tmp", "w") as f:
        f.write(f"# {args.config} dims {args.dims}, {len(cases)} frames, 1 thread\n")
        for lines in results:
            f.write("\n".join(lines) + "\n")
    os.replace(path + ".tmp", path)
    print(f"frame_fingerprint: {len(cases)} frames -> {path}")


def compare(a, b):
    def read(p):
        with open(p) as f:
            return [l.rstrip("\n") for l in f if not l.startswith("#")]
    la, lb = read(a), read(b)
    key = lambda l: l.rsplit(" ", 1)[0]
    da, db = {key(l): l for l in la}, {key(l): l for l in lb}
    bad = 0
    for k in sorted(set(da) | set(db)):
        if da.get(k) != db.get(k):
            bad += 1
            print(f"differs: {k}\n  {a}: {da.get(k, 'missing')}\n  {b}: {db.get(k, 'missing')}")
    print(f"frame_fingerprint: {len(da)} vs {len(db)} outputs, {bad} differ")
    return 1 if bad else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    p.add_argument("drc", nargs="?")
    p.add_argument("outdir", nargs="?")
    p.add_argument("--config", default="configs/paper_table.json")
    p.add_argument("--dims", type=int, default=128)
    p.add_argument("-j", "--jobs", type=int, default=2)
    args = p.parse_args()
    if args.compare:
        sys.exit(compare(*args.compare))
    if not args.drc or not args.outdir:
        p.error("give DRC_BINARY OUTDIR, or --compare BEFORE AFTER")
    fingerprint(args)


if __name__ == "__main__":
    main()
