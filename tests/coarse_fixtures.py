"""Synthetic particle trajectories for the coarse-graining tests (not DEM output).

Particles are placed at random (overlaps do not matter to coarse-graining), with a linear shear
profile plus noise for velocities and random per-particle stresses.  Layout and attributes follow
``docs/DATA_MODEL.md`` section 1.
"""

from __future__ import annotations

import json

import dask.array as da
import numpy as np
import xarray as xr

STRESS = ("xx", "yy", "zz", "xy", "xz", "yz")
PLANAR_BOX = {"xlo": 0.0, "xhi": 6.0, "ylo": 0.0, "yhi": 5.0, "zlo": 0.0, "zhi": 10.0,
              "periodic": [True, True, False]}
CHUTE_BOX = {"xlo": 0.0, "xhi": 4.0, "ylo": -20.0, "yhi": 20.0, "zlo": 0.0, "zhi": 30.0,
             "periodic": [True, True, False]}


def synthetic_trajectory(n_particles=300, n_frames=6, box=None, scene="simple_shear", seed=0,
                         stress=True, shear_rate=0.5, noise=0.1, z_range=None) -> xr.Dataset:
    """A synthetic trajectory Dataset (frame, particle) with the data model's variables.

    Kinds: particles with ``z < zlo + 1`` are the bottom wall (kind 1, zero velocity), with
    ``z > zhi - 1`` the top wall (kind 2), the rest mobile.  ``z_range`` restricts the heights.
    """
    rng = np.random.default_rng(seed)
    box = dict(PLANAR_BOX if box is None else box)
    lo = np.array([box["xlo"], box["ylo"], box["zlo"]])
    hi = np.array([box["xhi"], box["yhi"], box["zhi"]])
    zlo, zhi = z_range if z_range is not None else (lo[2] + 0.5, hi[2] - 0.5)
    radius = rng.uniform(0.4, 0.6, n_particles).astype(np.float32)
    shape = (n_frames, n_particles)
    x = rng.uniform(lo[0], hi[0], shape)
    y = rng.uniform(lo[1], hi[1], shape)
    z = np.broadcast_to(rng.uniform(zlo, zhi, n_particles), shape) + rng.normal(0, 0.05, shape)
    kind = np.where(z[0] < lo[2] + 1, 1, np.where(z[0] > hi[2] - 1, 2, 0)).astype(np.int8)
    v = {a: rng.normal(0, noise, shape) for a in "xyz"}
    v["x"] = v["x"] + shear_rate * (z - 0.5 * (lo[2] + hi[2]))
    for a in "xyz":
        v[a][:, kind == 1] = 0.0
    data = {
        "radius": ("particle", radius),
        "kind": ("particle", kind),
        "step": ("frame", 1000 * np.arange(n_frames, dtype=np.int64)),
        "sim_time": ("frame", 0.5 * np.arange(n_frames)),
        "x": (("frame", "particle"), x.astype(np.float32)),
        "y": (("frame", "particle"), y.astype(np.float32)),
        "z": (("frame", "particle"), z.astype(np.float32)),
    }
    data.update({f"v{a}": (("frame", "particle"), v[a].astype(np.float32)) for a in "xyz"})
    if stress:
        for c in STRESS:
            s = rng.normal(-1.0 if c[0] == c[1] else 0.0, 0.3, shape)
            data[f"stress_{c}"] = (("frame", "particle"), s.astype(np.float32))
    L = hi - lo
    attrs = {"scene": scene, "box": json.dumps(box), "Lx": float(L[0]), "Ly": float(L[1]),
             "material": json.dumps({"rho_s": 1.0}), "seed": seed, "history": "synthetic",
             "comment": "synthetic test trajectory, not DEM output"}
    coords = {"frame": np.arange(n_frames), "particle": np.arange(1, n_particles + 1)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def synthetic_chute(n_particles=600, n_frames=4, seed=1, **kw) -> xr.Dataset:
    """A synthetic chute trajectory: box periodic in y with L_y = 40 d, frozen base below z = 3."""
    return synthetic_trajectory(n_particles, n_frames, box=CHUTE_BOX, scene="inclined_chute",
                                seed=seed, z_range=(0.5, 20.0), **kw)


def hand_trajectory(positions, radii, velocities, box=None, stress=None, scene="simple_shear"):
    """A one-frame trajectory of spheres placed by hand (all mobile)."""
    positions = np.asarray(positions, dtype=np.float64)[None]
    velocities = np.asarray(velocities, dtype=np.float64)[None]
    n = positions.shape[1]
    data = {
        "radius": ("particle", np.asarray(radii, dtype=np.float64)),
        "kind": ("particle", np.zeros(n, dtype=np.int8)),
        "sim_time": ("frame", [0.0]),
    }
    for k, a in enumerate("xyz"):
        data[a] = (("frame", "particle"), positions[..., k])
        data[f"v{a}"] = (("frame", "particle"), velocities[..., k])
    if stress is not None:
        stress = np.asarray(stress, dtype=np.float64)[None]
        for k, c in enumerate(STRESS):
            data[f"stress_{c}"] = (("frame", "particle"), stress[..., k])
    box = dict(PLANAR_BOX if box is None else box)
    attrs = {"scene": scene, "box": json.dumps(box), "material": json.dumps({"rho_s": 1.0})}
    return xr.Dataset(data, coords={"frame": [0], "particle": np.arange(1, n + 1)}, attrs=attrs)


def _boom(block):
    raise AssertionError("a variable that must not be read was computed")


def raising_like(var: xr.DataArray) -> xr.DataArray:
    """A dask-backed copy of ``var`` that raises when computed (a laziness guard)."""
    arr = da.zeros(var.shape, dtype=var.dtype, chunks=var.shape).map_blocks(_boom, dtype=var.dtype)
    return var.copy(data=arr)
