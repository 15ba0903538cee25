"""drc from Python: numpy volumes in, images and records out.

    import drc, numpy as np
    v = np.zeros((32, 32, 32), np.uint8); v[8:24, 8:24, 8:24] = 255   # shape (nz, ny, nx)
    r = drc.render(v, direction=(3, 5, 7), kernel="fr_slice", threshold=1)
    r["ray_image"], r["depth"], r["shade"], r["hit"], r["record"]["rays"]["hit"]

Volumes are C-contiguous uint8, uint16 or float32 arrays of shape (nz, ny, nx): x is the fastest
axis, as in raw files, and the array is read in place. A nibabel array (nx, ny, nz) in Fortran
order becomes one by ``.T`` (no copy). ``drc.kernels()`` lists the registry, ``drc.load(path)``
reads any format drc reads, ``drc.scene(name, dims=N)`` makes a built-in scene, ``drc.verify``
renders with the exactly-once checks, ``drc.run(config)`` runs a sweep and
``drc.results.load(path)`` reads a results file as one flat row per case.
"""
from ._core import kernels, load, render, run, scene, verify  # noqa: F401
from . import results  # noqa: F401

__all__ = ["kernels", "load", "render", "run", "scene", "verify", "results"]
