"""Adding files to the catalog and verifying it.

:func:`add` is atomic: the file is checked first, copied under a name that no other entry
uses, and only then is the index rewritten (one rename); a failure at any step leaves the
catalog as it was.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import xarray as xr

from granflow.catalog.index import (
    CATALOG_DIR,
    KINDS,
    CatalogError,
    Entry,
    load_index,
    save_index,
    sha256,
)
from granflow.catalog.schema import check_dataset
from granflow.io import output_tempfile

#: Scene parameters that tell runs of one geometry apart.
RUN_PARAMS = ("tan_theta", "V_wall", "P_wall", "G", "theta_deg", "G_concave")


def _json(value, default):
    try:
        return json.loads(value) if isinstance(value, str) else (value or default)
    except ValueError:
        return default


def describe_run(ds: xr.Dataset) -> dict:
    """Entry fields taken from a DEM-derived file's provenance attributes."""
    a = ds.attrs
    params = _json(a.get("scene_params"), {})
    steady = _json(a.get("steady_state"), {})
    return {
        "geometry": str(a.get("scene", "")),
        "params": {k: params[k] for k in RUN_PARAMS if k in params},
        "scene": str(a.get("scene", "")),
        "scale": str(a.get("scale", "")),
        "lammps_version": str(a.get("lammps_version", "")),
        "git_commit": str(a.get("granflow_git_commit", a.get("git_commit", ""))),
        "wall_time_s": float(a.get("wall_time_s", 0.0)),
        "summary": {
            "steps": int(a.get("steps", 0)),
            "steady_state_reached": bool(steady.get("reached", False)),
            "steady_state_time": float(steady.get("time", float("nan"))),
            "averaging_window": float(a.get("averaging_window", float("nan"))),
            "atom_steps_per_s": float(a.get("atom_steps_per_s", float("nan"))),
            "atoms": int(a.get("atoms", 0)),
            **{k: float(a[k]) for k in ("wall_pressure_mean", "wall_pressure_se") if k in a},
        },
    }


def default_name(info: dict, kind: str = "dem_fields") -> str:
    """``<geometry>_<param><value>...`` from the run parameters that differ between runs
    (``_snapshot`` appended for a snapshot of the run)."""
    suffix = "_snapshot" if kind == "dem_snapshot" else ""
    return run_name(info) + suffix


def run_name(info: dict) -> str:
    p = info["params"]
    if info["geometry"] == "inclined_chute":
        return f"inclined_chute_t{p.get('tan_theta', 0):.2f}"
    keys = {"simple_shear": ("V_wall",), "shear_gravity": ("V_wall", "P_wall"),
            "vertical_chute": ("P_wall",), "tilted_chute": ("P_wall",),
            "concave": ("G_concave", "V_wall")}.get(info["geometry"], ())
    short = {"V_wall": "V", "P_wall": "P", "G_concave": "Gc"}
    return "_".join([info["geometry"] or "entry"] + [f"{short[k]}{p[k]:g}" for k in keys if k in p])


def add(path, kind: str = "dem_fields", name: str | None = None, replace: bool = False,
        root: Path = CATALOG_DIR) -> Entry:
    """Register ``path`` in the catalog at ``root``.

    Parameters
    ----------
    path : path
        netCDF file to add (it is copied; the original stays).
    kind : str
        ``dem_fields``, ``calibration`` or ``solver``.
    name : str, optional
        Entry name; by default derived from the geometry and run parameters.
    replace : bool
        Replace an entry of the same name (otherwise refused).

    Raises
    ------
    CatalogError
        Unknown kind, unreadable file, a schema or CF problem, or a name already taken.
    """
    root, path = Path(root), Path(path)
    if kind not in KINDS:
        raise CatalogError(f"unknown kind {kind!r}; choose from {KINDS}")
    try:
        with xr.open_dataset(path) as ds:
            problems = check_dataset(ds, kind)
            info = describe_run(ds)
    except (OSError, ValueError) as exc:
        raise CatalogError(f"cannot read {path}: {exc}") from None
    if problems:
        raise CatalogError(f"{path} does not fit the {kind} schema: " + "; ".join(problems))
    name = name or default_name(info, kind)
    entries = load_index(root)
    if name in entries and not replace:
        raise CatalogError(f"catalog entry {name!r} exists; pass replace=True (--replace)")
    digest = sha256(path)
    rel = Path(kind) / f"{name}-{digest[:10]}.nc"
    dest = root / rel
    dest.parent.mkdir(parents=True, exist_ok=True)
    existed = dest.exists()  # the same file already registered under this name
    fd, tmp = output_tempfile(dest)
    os.close(fd)
    try:
        shutil.copyfile(path, tmp)
        if sha256(Path(tmp)) != digest:
            raise CatalogError(f"copy of {path} changed on the way; nothing added")
        os.replace(tmp, dest)
        entry = Entry(name=name, kind=kind, file=str(rel), sha256=digest, **info)
        old = entries.get(name)
        entries[name] = entry
        save_index(entries, root)
    except BaseException:  # nothing was indexed: take back what was copied
        if os.path.exists(tmp):
            os.unlink(tmp)
        if dest.exists() and not existed:
            dest.unlink()
        raise
    if old is not None and old.file != entry.file and (root / old.file).exists():
        (root / old.file).unlink()
    return entry


def verify(root: Path = CATALOG_DIR) -> list[str]:
    """Check every entry's file, checksum and schema; return the problems (empty: all good)."""
    root = Path(root)
    problems = []
    entries = load_index(root)
    for name, e in entries.items():
        path = root / e.file
        if not path.exists():
            problems.append(f"{name}: file {e.file} is missing")
            continue
        if sha256(path) != e.sha256:
            problems.append(f"{name}: sha256 of {e.file} does not match the index")
            continue
        with xr.open_dataset(path) as ds:
            problems += [f"{name}: {p}" for p in check_dataset(ds, e.kind)]
    listed = {e.file for e in entries.values()}
    for kind in KINDS:
        for path in sorted((root / kind).glob("*.nc")) if (root / kind).exists() else []:
            if str(path.relative_to(root)) not in listed:
                problems.append(f"{path.relative_to(root)} is not in the index")
    return problems
