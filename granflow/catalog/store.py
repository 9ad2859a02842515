"""Adding files to the catalog and verifying it.

:func:`add` is atomic: the file is checked first, copied under a name that no other entry
uses, and only then is the index rewritten (one rename); a failure at any step leaves the
catalog as it was.  It refuses what would make two entries of one thing: a taken name, a name
that differs from an entry's only in number formatting, a file already registered.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
from pathlib import Path

import xarray as xr

from granflow.catalog.index import (
    CATALOG_DIR,
    INDEX_NAME,
    TEMP_PREFIX,
    CatalogError,
    Entry,
    load_index,
    locked,
    save_index,
    sha256,
)
from granflow.catalog.kinds import KINDS
from granflow.catalog.naming import check_name, entry_name, name_key
from granflow.catalog.schema import check_dataset
from granflow.io import new_file_mode

#: Files of the catalog folder that are not entries.
UNINDEXED = ("README.md", INDEX_NAME)

#: Scene parameters that tell runs of one geometry apart (the seed: independent realisations).
RUN_PARAMS = ("tan_theta", "V_wall", "P_wall", "G", "theta_deg", "G_concave", "seed")
#: What a scale sets for every run, the periodic box lengths and the particle stiffness: run
#: parameters only where a run sets them otherwise.
SCALE_PARAMS = ("Lx", "Ly", "stiffness_number")


def run_params(scene: str, scale: str, scene_params: dict) -> dict:
    """The parameters of a run that tell it apart from other runs of ``scene``: those of
    :data:`RUN_PARAMS` it has, and those of :data:`SCALE_PARAMS` that differ from the
    defaults of ``scene`` at ``scale`` (so a run in the paper's planar box, or of stiffer
    particles, at quick scale is not taken for the quick scale's own run)."""
    params = {k: scene_params[k] for k in RUN_PARAMS if k in scene_params}
    scale_set = [k for k in SCALE_PARAMS if k in scene_params]
    if scale_set:
        from granflow.scenes import SceneError, make_scene

        try:
            default = make_scene(scene, scale)
        except SceneError:  # not a granflow scene: its box cannot be the default one
            default = None
        params.update({k: scene_params[k] for k in scale_set
                       if default is None or float(scene_params[k]) != float(getattr(default, k))})
    return params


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
    timing = _json(a.get("lammps_timing"), {})
    return {
        "geometry": str(a.get("scene", "")),
        "params": run_params(str(a.get("scene", "")), str(a.get("scale", "")), params),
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
            # LAMMPS's loop time and the share of each section of it (Pair, Neigh, Modify, ...)
            **({"lammps_timing": {k: timing[k] for k in ("loop_s", "percent")}}
               if "percent" in timing else {}),
        },
    }


def add(path, kind: str = "dem_fields", name: str | None = None, replace: bool = False,
        root: Path = CATALOG_DIR) -> Entry:
    """Register ``path`` in the catalog at ``root``.

    Parameters
    ----------
    path : path
        netCDF file to add (it is copied; the original stays).
    kind : str
        One of :data:`granflow.catalog.kinds.KINDS`.
    name : str, optional
        Entry name; by default :func:`.naming.entry_name` of the geometry and run parameters.
    replace : bool
        Replace the entry of this exact name (otherwise refused).

    Raises
    ------
    CatalogError
        Unknown kind, unreadable file, a schema or CF problem, a name already taken or one that
        differs from an entry's only in how its numbers are written, or a file whose sha256
        another entry already has.

    Notes
    -----
    The whole add holds the catalog's lock (:func:`.index.locked`): concurrent adds take turns,
    and the temporaries an interrupted add left behind (``.tmp-*``) are removed first.
    """
    root, path = Path(root), Path(path)
    if kind not in KINDS:
        raise CatalogError(f"unknown kind {kind!r}; choose from {KINDS}")
    try:
        with xr.open_dataset(path) as ds:
            problems = check_dataset(ds, kind)
            info = describe_run(ds)
    except (OSError, ValueError) as exc:  # xarray's own message goes on for lines: its first
        raise CatalogError(f"cannot read {path}: {str(exc).splitlines()[0]}") from None
    if problems:
        raise CatalogError(f"{path} does not fit the {kind} schema: " + "; ".join(problems))
    name = check_name(name or entry_name(info["geometry"], info["params"], kind))
    digest = sha256(path)
    root.mkdir(parents=True, exist_ok=True)
    with locked(root):
        _remove_temporaries(root)
        entries = load_index(root)
        _refuse_conflicts(entries, name, digest, replace, path)
        return _copy_in(path, kind, name, digest, info, entries, root)


def remove(name: str, root: Path = CATALOG_DIR) -> Entry:
    """Take entry ``name`` out of the catalog at ``root``: the index first (under the catalog's
    lock, atomically), then its file; returns the entry removed.

    Raises
    ------
    CatalogError
        If the catalog has no entry ``name``.
    """
    root = Path(root)
    with locked(root):
        entries = load_index(root)
        if name not in entries:
            raise CatalogError(f"the catalog at {root} has no entry {name!r}")
        entry = entries.pop(name)
        save_index(entries, root)
        (root / entry.file).unlink(missing_ok=True)
    return entry


def exclude(names, reason: str, root: Path = CATALOG_DIR) -> list[Entry]:
    """Leave the entries ``names`` out of every view, with ``reason`` recorded in the index (or,
    with ``reason=""``, bring them back); one atomic index update under the catalog's lock.
    A run's fields entry takes its snapshot (``<name>_snapshot``, the last frame of the same
    run) along.  Returns the entries as changed.  A later :func:`add` that replaces an entry
    clears it.

    Raises
    ------
    CatalogError
        If the catalog has no entry of one of ``names`` (naming it; nothing changes).
    """
    root = Path(root)
    with locked(root):
        entries = load_index(root)
        unknown = [n for n in names if n not in entries]
        if unknown:
            raise CatalogError(f"the catalog at {root} has no entry {unknown[0]!r}; "
                               "nothing excluded")
        names = list(dict.fromkeys(
            m for n in names for m in (n, f"{n}_snapshot")
            if m == n or (entries[n].kind == "dem_fields" and m in entries
                          and entries[m].kind == "dem_snapshot")))
        for n in names:
            entries[n] = dataclasses.replace(entries[n], excluded=reason.strip())
        save_index(entries, root)
    return [entries[n] for n in names]


def _refuse_conflicts(entries: dict[str, Entry], name: str, digest: str, replace: bool,
                      path: Path) -> None:
    if name in entries and not replace:
        raise CatalogError(f"catalog entry {name!r} exists; pass replace=True (--replace)")
    alike = [n for n in entries if n != name and name_key(n) == name_key(name)]
    if alike:
        raise CatalogError(f"entry name {name!r} differs from the catalog entry {alike[0]!r} "
                           "only in how its numbers are written; use that name (with --replace "
                           "to replace it) or another one")
    same = [e for e in entries.values() if e.sha256 == digest and e.name != name]
    if same:
        raise CatalogError(f"{path} is already in the catalog as {same[0].name!r} "
                           f"({same[0].file}); nothing added")


def _copy_in(path: Path, kind: str, name: str, digest: str, info: dict,
             entries: dict[str, Entry], root: Path) -> Entry:
    """Copy ``path`` to its entry file and index it; on any failure take the copy back."""
    rel = Path(kind) / f"{name}-{digest[:10]}.nc"
    dest = root / rel
    dest.parent.mkdir(parents=True, exist_ok=True)
    existed = dest.exists()  # the same file already registered under this name
    fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{dest.name}.", dir=dest.parent)
    os.fchmod(fd, new_file_mode())  # the umask's mode, not mkstemp's private 0600
    os.close(fd)
    try:
        shutil.copyfile(path, tmp)
        if sha256(Path(tmp)) != digest:
            raise CatalogError(f"copy of {path} changed on the way; nothing added")
        os.replace(tmp, dest)
        entry = Entry(name=name, kind=kind, file=str(rel), sha256=digest,
                      size=dest.stat().st_size, **info)
        old = entries.get(name)
        save_index({**entries, name: entry}, root)
    except BaseException:  # nothing was indexed: take back what was copied
        if os.path.exists(tmp):
            os.unlink(tmp)
        if dest.exists() and not existed:
            dest.unlink()
        raise
    if old is not None and old.file != entry.file and (root / old.file).exists():
        (root / old.file).unlink()
    return entry


def _remove_temporaries(root: Path) -> None:
    """Delete the temporaries (``.tmp-*``) that interrupted adds left in the catalog at ``root``
    (only while holding :func:`.index.locked`: an add in progress holds it)."""
    for folder in (root, *(root / k for k in KINDS)):
        for path in folder.glob(f"{TEMP_PREFIX}*") if folder.is_dir() else ():
            if path.is_file():
                path.unlink()


def verify(root: Path = CATALOG_DIR) -> list[str]:
    """Check the catalog at ``root``; return the problems (empty: all good).

    Every entry's file, size, checksum and schema; no two entries with one checksum or with
    names that differ only in number formatting; and no file under the catalog folder that the
    index does not list (temporaries included; ``README.md`` and the index excepted).
    """
    root = Path(root)
    problems = []
    entries = load_index(root)
    for name, e in entries.items():
        path = root / e.file
        if not path.is_file():
            problems.append(f"{name}: file {e.file} is missing")
            continue
        if e.size is not None and path.stat().st_size != e.size:
            problems.append(f"{name}: {e.file} has {path.stat().st_size} bytes, the index "
                            f"records {e.size}")
            continue
        if sha256(path) != e.sha256:
            problems.append(f"{name}: sha256 of {e.file} does not match the index")
            continue
        with xr.open_dataset(path) as ds:
            problems += [f"{name}: {p}" for p in check_dataset(ds, e.kind)]
    problems += _index_problems(entries)
    listed = {e.file for e in entries.values()} | set(UNINDEXED)
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if not path.is_dir() and rel not in listed:
            why = (" (a temporary of an interrupted add: the next add removes it)"
                   if path.name.startswith(TEMP_PREFIX) else "")
            problems.append(f"{rel} is not in the index{why}")
    return problems


def _index_problems(entries: dict[str, Entry]) -> list[str]:
    problems = []
    by_sha: dict[str, list[str]] = {}
    by_key: dict[str, list[str]] = {}
    for name, e in entries.items():
        by_sha.setdefault(e.sha256, []).append(name)
        by_key.setdefault(name_key(name), []).append(name)
    problems += [f"entries {' and '.join(sorted(n))} hold the same file (sha256)"
                 for n in by_sha.values() if len(n) > 1]
    problems += [f"entry names {' and '.join(sorted(n))} differ only in number formatting"
                 for n in by_key.values() if len(n) > 1]
    return problems
