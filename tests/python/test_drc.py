"""The Python module against the CLI: drc.render on a numpy copy of a raw file gives the same ray
image (or screen depth) and counters as `drc render --volume` on that file, for every kernel;
bad inputs raise clear exceptions. Run by ctest:  test_drc.py DRC_BINARY  (PYTHONPATH=<build>/python).
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

import drc

DRC = sys.argv.pop(1) if len(sys.argv) > 1 else os.environ.get("DRC_CLI", "drc")


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"Pf"
        w, h = map(int, f.readline().split())
        assert float(f.readline()) < 0
        data = np.frombuffer(f.read(), dtype="<f4").reshape(h, w)
    return data[::-1]  # PFM stores the bottom row first


def spheres(shape, dtype, seed):
    """A few random balls of random values: shape (nz, ny, nx)."""
    rng = np.random.default_rng(seed)
    z, y, x = np.indices(shape)
    v = np.zeros(shape, np.float64)
    for _ in range(4):
        c = rng.uniform(0, 1, 3) * np.array(shape)
        r = rng.uniform(0.15, 0.35) * min(shape)
        val = rng.uniform(10, 250)
        v[(z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2 <= r * r] = val
    if dtype == np.float32:
        return v.astype(np.float32)
    if dtype == np.uint16:
        return (v * 200).astype(np.uint16)
    return v.astype(np.uint8)


class Equality(unittest.TestCase):
    """Every kernel, numpy in memory vs the CLI on the same bytes."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def cli(self, path, kernel, direction, threshold, extra=()):
        out = os.path.join(self.tmp.name, "o")
        k = next(k for k in drc.kernels() if k["name"] == kernel)
        image = ["--ray-image", out + ".pfm"] if k["space"] == "rays" else ["--depth", out + ".pfm"]
        cmd = [DRC, "render", "--volume", path, "--kernel", kernel, "--dir",
               ",".join(map(str, direction)), "--threshold", str(threshold), "--threads", "1",
               "--json", out + ".json", *image, *extra]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(out + ".json") as f:
            return read_pfm(out + ".pfm"), json.load(f)

    def check(self, v, kernel, direction, threshold, **kw):
        nz, ny, nx = v.shape
        dtype = {np.uint8: "uint8", np.uint16: "uint16", np.float32: "float32"}[v.dtype.type]
        path = os.path.join(self.tmp.name, f"v_{nx}x{ny}x{nz}_{dtype}.raw")
        v.tofile(path)
        extra = ["--no-early-termination"] if kw.get("early_termination") is False else []
        img, rec = self.cli(path, kernel, direction, threshold, extra)
        r = drc.render(v, direction=direction, kernel=kernel, threshold=threshold, threads=1, **kw)
        got = r["ray_image"] if r["ray_image"] is not None else r["depth"]
        msg = f"kernel {kernel} dir {direction} dims {v.shape[::-1]} {dtype}"
        self.assertEqual(got.shape, img.shape, msg)
        self.assertTrue(np.array_equal(got, img, equal_nan=True), msg)
        self.assertEqual(r["record"]["rays"], rec["rays"], msg)
        self.assertEqual(r["record"]["visits"], rec["visits"], msg)
        self.assertEqual(r["record"]["view"], rec["view"], msg)
        self.assertEqual(r["record"]["screen"], rec["screen"], msg)

    def test_every_kernel(self):
        v = spheres((20, 24, 28), np.uint8, 3)
        for k in drc.kernels():
            if "first_hit" not in k["projections"]:
                continue
            for direction in [(3, 5, 7), (-7, 2, -1), (0, 0, 1)]:
                with self.subTest(kernel=k["name"], direction=direction):
                    self.check(v, k["name"], direction, 40)

    def test_dtypes_and_visit_all(self):
        for dtype in (np.uint16, np.float32):
            v = spheres((17, 9, 23), dtype, 5)
            for kernel in ("fr_ray", "fr_slice", "full_scan", "dda"):
                with self.subTest(kernel=kernel, dtype=dtype):
                    self.check(v, kernel, (2, -9, 4), 3000 if dtype == np.uint16 else 30.5)
        v = spheres((12, 13, 14), np.uint8, 9)
        self.check(v, "fr_slice", (5, 3, -2), 40, early_termination=False)

    def test_in_place_and_fortran_transpose(self):
        v = spheres((16, 18, 20), np.uint8, 1)
        f = np.asfortranarray(v.transpose(2, 1, 0))  # nibabel-style (nx, ny, nz), Fortran order
        a = drc.render(v, direction=(1, 2, 3), kernel="fr_ray")
        b = drc.render(f.T, direction=(1, 2, 3), kernel="fr_ray")
        self.assertTrue(np.array_equal(a["ray_image"], b["ray_image"]))


class Api(unittest.TestCase):
    def test_acceptance_snippet(self):
        v = np.zeros((32, 32, 32), np.uint8)
        v[8:24, 8:24, 8:24] = 255
        r = drc.render(v, direction=(3, 5, 7), kernel="fr_slice", threshold=1)
        self.assertGreater(r["record"]["rays"]["hit"], 0)
        self.assertEqual(r["hit"].dtype, np.bool_)
        self.assertEqual(r["hit"].shape, r["depth"].shape)
        self.assertEqual(int(r["hit"].sum()) > 0, True)

    def test_kernels(self):
        names = [k["name"] for k in drc.kernels()]
        for n in ("fr_ray", "fr_slice", "full_scan", "dda", "raymarch"):
            self.assertIn(n, names)

    def test_verify(self):
        v = spheres((10, 11, 12), np.uint8, 2)
        r = drc.verify(v, direction=(4, -1, 2), kernel="fr_ray", early_termination=False)
        self.assertTrue(r["ok"])
        visits = r["record"]["visits"]
        self.assertTrue(visits.get("tested_exactly_once") or visits.get("decided_exactly_once"))

    def test_load_raw_and_scene(self):
        v = spheres((6, 7, 8), np.uint16, 4)
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "x_8x7x6_uint16.raw")
            v.tofile(p)
            a, meta = drc.load(p)
            self.assertTrue(np.array_equal(a, v))
            self.assertEqual(meta["dims"], [8, 7, 6])
            self.assertEqual(meta["dtype"], "uint16")
            self.assertEqual(meta["spacing"], [1.0, 1.0, 1.0])
        s, meta = drc.scene("c60", dims=24)
        self.assertEqual(s.shape, (24, 24, 24))
        self.assertGreater(int((s > 0).sum()), 0)

    def test_run_and_results(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "r.json")
            cfg = {"experiment": "py", "output": out, "setup": {"seed": 1, "scenes": ["c60"]},
                   "sweep": {"kernels": ["fr_ray", "full_scan"], "dims": [16],
                             "views": [[1, 2, 3]], "threads": [1], "threshold": 1},
                   "timing": {"repetitions": 1, "iterations": 1}, "verify": True}
            s = drc.run(cfg, quiet=True)
            self.assertEqual(s["total"], 2)
            rows = drc.results.load(out)
            self.assertEqual(len(rows), 2)
            self.assertEqual({r["kernel"] for r in rows}, {"fr_ray", "full_scan"})
            self.assertIn("rays.hit", rows[0])
            try:
                import pandas  # noqa: F401
            except ImportError:
                return
            self.assertEqual(len(drc.results.frame(out)), 2)


class BadInput(unittest.TestCase):
    def test_errors(self):
        good = np.zeros((8, 8, 8), np.uint8)
        cases = [
            (TypeError, "dtype", lambda: drc.render(good.astype(np.int32), direction=(1, 2, 3))),
            (TypeError, "dtype", lambda: drc.render(good.astype(np.float64), direction=(1, 2, 3))),
            (ValueError, "C-contiguous", lambda: drc.render(good[:, ::2, :], direction=(1, 2, 3))),
            (ValueError, "3-D", lambda: drc.render(good[0], direction=(1, 2, 3))),
            (TypeError, "unknown keyword 'colour'",
             lambda: drc.render(good, direction=(1, 2, 3), colour=1)),
            (ValueError, "unknown kernel", lambda: drc.render(good, direction=(1, 2, 3), kernel="x")),
            (ValueError, "zero direction", lambda: drc.render(good, direction=(0, 0, 0))),
            (ValueError, "give a view", lambda: drc.render(good)),
            (ValueError, "threads", lambda: drc.render(good, direction=(1, 2, 3), threads=-1)),
            (TypeError, "bad type", lambda: drc.render(good, direction="1,2,3x")),
            ((ValueError, RuntimeError), "cannot open",
             lambda: drc.load("/nonexistent/v_2x2x2_uint8.raw")),
            (TypeError, "unknown keyword", lambda: drc.run({"experiment": "x"}, bogus=1)),
        ]
        for exc, text, call in cases:
            with self.subTest(text=text):
                with self.assertRaises(exc) as cm:
                    call()
                self.assertIn(text, str(cm.exception))
                self.assertNotIn("\n", str(cm.exception).strip())


class Interrupt(unittest.TestCase):
    # The sweep must outlast the first case by far (the signal follows the first write): 400
    # repetitions of 48^3 frames, so a faster kernel still leaves cases to interrupt.
    def test_ctrl_c_stops_a_sweep_cleanly(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "r.json")
            cfg = {"experiment": "ctrlc", "output": out, "setup": {"seed": 1, "scenes": ["c60"]},
                   "sweep": {"kernels": ["fr_ray"], "dims": [48], "views": "paper12",
                             "threads": [1], "threshold": 1},
                   "timing": {"repetitions": 400, "iterations": 1}, "verify": False}
            script = ("import drc, json, sys\n"
                      f"cfg = json.loads({json.dumps(json.dumps(cfg))})\n"
                      "try:\n    drc.run(cfg, quiet=True)\n    print('finished')\n"
                      "except KeyboardInterrupt as e:\n    print('interrupted', e)\n")
            p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, env=os.environ)
            deadline = time.time() + 30
            while not os.path.exists(out) and time.time() < deadline and p.poll() is None:
                time.sleep(0.05)
            p.send_signal(signal.SIGINT)
            stdout, stderr = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 0, stderr.decode())
            self.assertIn(b"interrupted", stdout, stderr.decode())
            with open(out) as f:
                doc = json.load(f)  # valid JSON
            self.assertLess(len(doc["cases"]), 12)
            s = drc.run(cfg, quiet=True)  # a rerun resumes and completes
            self.assertEqual(s["total"], 12)
            self.assertEqual(s["reused"], len(doc["cases"]))


if __name__ == "__main__":
    unittest.main(verbosity=1)
