"""Frames gathered from LAMMPS, and their assembly into a labelled trajectory Dataset.

The Dataset follows ``docs/DATA_MODEL.md`` section 1: dims ``(frame, particle)``, positions and
velocities as ``x, y, z, vx, vy, vz``, per-particle contact stress ``stress_ab`` (divided by the
particle volume), optionally its antisymmetric part ``stress_antisym_ab`` from the particle
torques, LAMMPS's own global pair virial per frame, and the run's provenance in the attributes.

The antisymmetric part: of the contact-point stress ``sigma_i = (1/V_i) sum_c r_ic (x) f_c``
(``r_ic`` from the centre of particle i to contact c, of length R_i; ``f_c`` the force on i
there), ``(sigma_ab - sigma_ba)/2 = eps_abk tau_k / (2 V_i)`` with ``tau = sum_c r_ic x f_c`` the
contact torque LAMMPS accumulates for spheres.  LAMMPS's ``stress/atom`` holds only six
components of the (not symmetrised) pair virial, so the torque is the way to the other three.
Its lever arm is half the centre distance, ``|r_ij|/2``, instead of R_i: per contact the two
differ by up to about 20 % with diameters in [0.8 d, 1.2 d], while over both particles of a
contact (and so in any coarse-grained field) they agree.  Do not form a symmetric part as
``stress_ab - stress_antisym_ab`` particle by particle.

In a steady flow the time-averaged torque on every particle vanishes (angular momentum balance),
so the time-averaged antisymmetric stress must vanish within its error: the check that the
averaged contact stress is symmetric.
"""

from __future__ import annotations

import math
import shlex
import zipfile
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.io import (
    cf_global_attrs,
    default_encoding,
    json_attr,
    trajectory_chunk_frames,
    write_netcdf,
)
from granflow.scenes import make_scene, scene_spec

STRESS_COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")
#: ``(sigma_ab - sigma_ba)/2 = sign * tau_k / (2 V)``: component -> (torque axis k, sign).
ANTISYMMETRIC_COMPONENTS = {"xy": (2, 1.0), "xz": (1, -1.0), "yz": (0, 1.0)}
KIND_OF_TYPE = {1: 0, 2: 1, 3: 2}  # LAMMPS type -> kind (0 mobile, 1 bottom/base, 2 top wall)

_ATTRS = {
    "x": ("particle x position (wrapped into the periodic box)", "1", "in units of d"),
    "y": ("particle y position (wrapped into the periodic box)", "1", "in units of d"),
    "z": ("particle z position", "1", "in units of d"),
    "vx": ("particle x velocity", "1", "reduced velocity"),
    "vy": ("particle y velocity", "1", "reduced velocity"),
    "vz": ("particle z velocity", "1", "reduced velocity"),
    "radius": ("particle radius", "1", "in units of d"),
    "kind": ("particle kind: 0 mobile, 1 bottom wall or frozen base, 2 top wall", "1", None),
    "step": ("LAMMPS time step", "1", None),
    "sim_time": ("simulated time since the start of the flow phase", "1", "reduced time"),
    "wall_top_z": ("mean z of the top-wall particles", "1", "in units of d"),
    "wall_pressure": ("contact force on the top wall over Lx Ly, averaged over the frame interval",
                      "1", "reduced stress"),
}
for _c in STRESS_COMPONENTS:
    _ATTRS[f"stress_{_c}"] = (
        f"per-particle contact stress component {_c} (Eq. 10), compressive negative",
        "1", "reduced stress; LAMMPS compute stress/atom NULL pair divided by the particle volume",
    )
    if _c in ANTISYMMETRIC_COMPONENTS:
        _ATTRS[f"stress_antisym_{_c}"] = (
            f"antisymmetric part (sigma_{_c} - sigma_{_c[::-1]})/2 of the per-particle contact "
            "stress", "1", "reduced stress; eps_abk tau_k / (2 V_i) from the LAMMPS torque",
        )
    _ATTRS[f"virial_{_c}"] = (
        f"LAMMPS global pair virial component {_c}: -(compute pressure NULL pair) x volume",
        "1", "reduced stress x volume; equals the sum over all particles of V_i stress_i",
    )


def _label(name: str) -> dict:
    long_name, units, comment = _ATTRS[name]
    attrs = {"long_name": long_name, "units": units}
    if comment:
        attrs["comment"] = comment
    return attrs


def gather_frame(lmp, fields: tuple, box: dict, frame_globals: list[str]) -> dict:
    """Per-atom arrays of the current step, ordered by atom id, plus frame globals.

    ``gather`` collects across MPI ranks in id order (ids are 1..N, no atoms are deleted).
    """
    def per_atom(name, dtype, count):
        arr = np.ctypeslib.as_array(lmp.gather(name, dtype, count))
        return arr.reshape(-1, count) if count > 1 else arr

    out = {}
    x = per_atom("x", 1, 3)
    for k, axis in enumerate("xy"):
        lo, length = box[f"{axis}lo"], box[f"L{axis}"]
        out[axis] = (lo + np.mod(x[:, k] - lo, length)).astype(np.float32)
    out["z"] = x[:, 2].astype(np.float32)
    if "velocity" in fields:
        v = per_atom("v", 1, 3)
        for k, name in enumerate(("vx", "vy", "vz")):
            out[name] = v[:, k].astype(np.float32)
    if "stress" in fields or "torque" in fields:
        volume = 4.0 / 3.0 * math.pi * per_atom("radius", 1, 1) ** 3
    if "stress" in fields:
        s = per_atom("f_frame_stress", 1, 6)
        for k, c in enumerate(STRESS_COMPONENTS):
            out[f"stress_{c}"] = (s[:, k] / volume).astype(np.float32)
        vol = lmp.extract_variable("box_volume")
        for k, c in enumerate(STRESS_COMPONENTS):
            out[f"virial_{c}"] = np.float64(-lmp.extract_fix("frame_virial", 0, 1, k) * vol)
    if "torque" in fields:
        tau = per_atom("torque", 1, 3)
        for c, (k, sign) in ANTISYMMETRIC_COMPONENTS.items():
            out[f"stress_antisym_{c}"] = (sign * tau[:, k] / (2.0 * volume)).astype(np.float32)
    for name in frame_globals:
        out[name] = np.float64(lmp.extract_variable(f"frm_{name}"))
    return out


def static_particle_data(lmp) -> dict:
    ids = np.ctypeslib.as_array(lmp.gather("id", 0, 1)).astype(np.int64)
    types = np.ctypeslib.as_array(lmp.gather("type", 0, 1))
    radius = np.ctypeslib.as_array(lmp.gather("radius", 1, 1)).astype(np.float32)
    kind = np.vectorize(KIND_OF_TYPE.get, otypes=[np.int8])(types)
    return {"particle": ids, "kind": kind, "radius": radius}


def save_block(path: Path, frames: list[dict], steps: list[int], times: list[float]) -> None:
    """Write a block of frames to ``path`` (``.npz``) atomically."""
    arrays = {name: np.stack([f[name] for f in frames]) for name in frames[0]}
    arrays["step"] = np.asarray(steps, dtype=np.int64)
    arrays["sim_time"] = np.asarray(times, dtype=np.float64)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **arrays)
    tmp.replace(path)


def _member(path: Path, name: str) -> np.ndarray:
    with np.load(path) as block:
        return block[name]


def _members(path: Path) -> dict[str, tuple[tuple, np.dtype]]:
    """Name -> (shape, dtype) of each array of a block, read from the ``.npy`` headers only."""
    out = {}
    with zipfile.ZipFile(path) as archive:
        for member in archive.namelist():
            with archive.open(member) as f:
                version = np.lib.format.read_magic(f)
                read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                        else np.lib.format.read_array_header_2_0)
                shape, _, dtype = read(f)
            out[member.removesuffix(".npy")] = (shape, dtype)
    return out


def assemble(blocks: list[Path], static: dict, attrs: dict) -> xr.Dataset:
    """Concatenate frame blocks into the trajectory Dataset.

    The per-frame arrays stay in their block files until written (dask arrays of one block's
    array each): a paper-scale run's frames (7.5 MiB each with stresses) are never all in
    memory at once.
    """
    import dask
    import dask.array as da

    headers = [_members(b) for b in blocks]
    data = {name: da.concatenate([da.from_delayed(dask.delayed(_member)(b, name), *h[name])
                                  for b, h in zip(blocks, headers)])
            for name in headers[0]}
    steps = np.concatenate([_member(b, "step") for b in blocks])
    times = np.concatenate([_member(b, "sim_time") for b in blocks])
    del data["step"], data["sim_time"]
    ds = xr.Dataset(coords={
        "frame": ("frame", np.arange(steps.size), {"long_name": "frame index", "units": "1"}),
        "particle": ("particle", static["particle"], {"long_name": "LAMMPS atom id", "units": "1"}),
    })
    ds["step"] = ("frame", steps, _label("step"))
    ds["sim_time"] = ("frame", times, _label("sim_time"))
    ds = ds.set_coords(["step", "sim_time"])
    ds["radius"] = ("particle", static["radius"], _label("radius"))
    ds["kind"] = ("particle", static["kind"], _label("kind"))
    for name, arr in data.items():
        dims = ("frame", "particle") if arr.ndim == 2 else ("frame",)
        ds[name] = (dims, arr, _label(name))
    ds.attrs.update(attrs)
    return ds


def write_trajectory(ds: xr.Dataset, path: Path) -> Path:
    """netCDF4, float32 per-particle data, compressed in chunks of whole frames
    (:func:`granflow.io.trajectory_chunk_frames`); atomic."""
    n_particle = ds.sizes["particle"]
    frames = max(1, min(trajectory_chunk_frames(n_particle), ds.sizes["frame"]))
    chunk = {"frame": frames, "particle": n_particle}
    enc = default_encoding(ds, zlib=True, chunks=chunk)
    if ds.chunks:  # dask chunks on the file's, so that each compressed chunk is written once
        ds = ds.chunk({"frame": frames})
    return write_netcdf(ds, path, encoding=enc)


def run_command(scene, out: Path, n_ranks: int = 1, omp_threads: int = 1,
                resume: bool = False) -> str:
    """The ``granflow run`` command line of ``scene``: every field that differs from its
    scale's defaults as ``--set key=value`` (exact values), the output by its name only."""
    spec, default = scene_spec(scene), scene_spec(make_scene(scene.name, scene.scale))
    sets = [f"material.{k}={_cli_value(v)}" for k, v in sorted(spec.pop("material").items())
            if v != default["material"][k]]
    sets += [f"{k}={_cli_value(v)}" for k, v in sorted(spec.items()) if v != default[k]]
    words = ["granflow", "run", scene.name, "--scale", scene.scale,
             *(w for s in sets for w in ("--set", s)), "--out", Path(out).name]
    if n_ranks > 1:
        words += ["--np", str(n_ranks)]
    if omp_threads > 1:
        words += ["--omp", str(omp_threads)]
    if resume:
        words.append("--resume")
    return shlex.join(words)


def _cli_value(value) -> str:
    """A scene value as ``--set`` reads it back (floats by their shortest exact repr)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, tuple)):
        return ",".join(map(str, value))
    return repr(value) if isinstance(value, float) else str(value)


def provenance_attrs(scene, lammps_version: str, lammps_input: str, stats: dict,
                     history: str) -> dict:
    """Global attributes of a trajectory; ``history`` is one ``time command`` line per session
    of the run."""
    attrs = cf_global_attrs(
        title=f"granflow DEM trajectory: {scene.name} ({scene.scale})",
        source=f"LAMMPS {lammps_version} (PyPI lammps wheel) driven by granflow",
        history="",
    )
    attrs.update(
        history=history,
        scene=scene.name,
        scale=scene.scale,
        scene_params=json_attr(scene.resolved()),
        material=json_attr(scene.resolved_material.to_dict()),
        lammps_version=lammps_version,
        lammps_input=lammps_input,
        seed=scene.seed,
    )
    for key, value in stats.items():
        attrs[key] = json_attr(value) if isinstance(value, (dict, list)) else value
    if "git_commit" in stats:  # the code that ran the DEM, not the one that wrote the file
        attrs["granflow_git_commit"] = stats["git_commit"]
    return attrs
