"""Labelled views of the catalog: one entry, the whole tree, the planar runs, the chute on
(angle, y, z).

Views choose their entries explicitly, by ``scale`` and by run parameters given as keyword
arguments (``planar_fields(scale="quick", P_wall=1.0)``).  What they select must be of one
scale (pass ``scale=`` otherwise), and each slot -- a chute angle, a planar run's geometry and
parameters -- must be held by one entry: two entries that compete for it are an error that
names both, never a silent choice.  An entry without a ``seed`` is the default realisation
(:data:`~granflow.catalog.naming.DEFAULT_SEED`); the planar views pool every realisation, box
and stiffness as a run of its own (the calibration takes them all); the chute views read the
one realisation of each angle (two compete unless ``seed=`` picks one) in the scale's own box
and stiffness (a run in another box or of other particles, with ``Lx``, ``Ly`` or
``stiffness_number`` among its parameters, is read when ``Lx=``, ``Ly=`` or
``stiffness_number=`` asks for it).  Entries excluded with a reason
(:func:`granflow.catalog.exclude`) are in no view.

Opening an entry checks that its file exists and has the size the index records (cheap) and,
with ``verify=True``, its sha256; a failed check raises :class:`CatalogError` naming the entry.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import xarray as xr

from granflow.catalog.index import CATALOG_DIR, CatalogError, Entry, load_index, sha256
from granflow.catalog.labels import CHUTE, label
from granflow.catalog.naming import DEFAULT_SEED
from granflow.catalog.store import SCALE_PARAMS


def open_entry(name: str, root: Path = CATALOG_DIR, verify: bool = False,
               labelled: bool = True) -> xr.Dataset:
    """The Dataset of entry ``name`` (lazy, dask-backed): labelled (see :mod:`.labels`), or as
    its file stores it with ``labelled=False``; its file checked as the module doc says."""
    root = Path(root)
    entries = load_index(root)
    if name not in entries:
        raise CatalogError(f"no catalog entry {name!r} in {root}")
    return _open(root, entries[name], verify, labelled)


def _open(root: Path, entry: Entry, verify: bool = False, labelled: bool = True) -> xr.Dataset:
    path = root / entry.file
    if not path.is_file():
        raise CatalogError(f"catalog entry {entry.name!r}: its file {entry.file} is missing "
                           "(granflow catalog verify lists what else is)")
    size = path.stat().st_size
    if entry.size is not None and size != entry.size:
        raise CatalogError(f"catalog entry {entry.name!r}: {entry.file} has {size} bytes, the "
                           f"index records {entry.size} (changed or truncated since it was added)")
    if verify and sha256(path) != entry.sha256:
        raise CatalogError(f"catalog entry {entry.name!r}: the sha256 of {entry.file} does not "
                           "match the index (the file changed since it was added)")
    try:
        ds = xr.open_dataset(path, chunks={})
    except (OSError, ValueError) as exc:
        raise CatalogError(f"catalog entry {entry.name!r}: cannot read {entry.file}: "
                           f"{exc}") from None
    return label(ds, entry) if labelled else ds


def open_tree(root: Path = CATALOG_DIR, verify: bool = False) -> xr.DataTree:
    """The whole catalog as a DataTree ``/<kind>/<name>`` of labelled, dask-backed entries."""
    root = Path(root)
    tree = {f"{e.kind}/{name}": _open(root, e, verify) for name, e in load_index(root).items()}
    return xr.DataTree.from_dict(tree)


def _same(a, b) -> bool:
    return abs(float(a) - float(b)) <= 1e-9 * max(1.0, abs(float(b)))


def _param(e: Entry, key: str):
    """A run parameter of ``e``; a seed-less entry has the default seed; ``None`` if absent."""
    return e.params.get(key, DEFAULT_SEED if key == "seed" else None)


def _select(root: Path, keep: Callable[[Entry], bool], scale: str | None,
            params: dict) -> list[Entry]:
    """Entries not excluded that ``keep`` accepts, of ``scale`` (any if ``None``) and with
    ``params`` (a parameter given as ``None`` is no constraint)."""
    params = {k: v for k, v in params.items() if v is not None}
    return [e for e in load_index(root).values()
            if not e.excluded and keep(e) and (scale is None or e.scale == scale)
            and all(_param(e, k) is not None and _same(_param(e, k), v)
                    for k, v in params.items())]


def _one_scale(entries: list[Entry], what: str, root: Path) -> None:
    scales: dict[str, list[str]] = {}
    for e in entries:
        scales.setdefault(e.scale, []).append(e.name)
    if len(scales) > 1:
        listing = "; ".join(f"{s or 'no scale'}: {', '.join(sorted(n))}"
                            for s, n in sorted(scales.items()))
        raise CatalogError(f"the {what} in {root} are of several scales ({listing}); "
                           "choose one with scale=")


def _one_per_slot(entries: list[Entry], slot: Callable[[Entry], object],
                  describe: Callable[[object], str], root: Path) -> dict:
    by_slot: dict = {}
    for e in entries:
        by_slot.setdefault(slot(e), []).append(e)
    for key, group in by_slot.items():
        if len(group) > 1:
            names = " and ".join(repr(n) for n in sorted(e.name for e in group))
            raise CatalogError(f"catalog entries {names} in {root} compete for {describe(key)}; "
                               "choose with scale= or a run parameter, or remove one")
    return {key: group[0] for key, group in by_slot.items()}


def planar_entries(root: Path = CATALOG_DIR, scale: str | None = None,
                   **params) -> dict[str, Entry]:
    """The planar DEM-fields entries by name: one scale, one entry per run (see module doc)."""
    root = Path(root)
    found = _select(root, lambda e: e.kind == "dem_fields" and e.geometry != CHUTE, scale, params)
    _one_scale(found, "planar DEM fields", root)
    _one_per_slot(found, lambda e: (e.geometry, tuple(sorted((k, round(float(v), 9))
                                                             for k, v in e.params.items()))),
                  lambda key: f"the {key[0]} run with {dict(key[1])}", root)
    return {e.name: e for e in found}


def chute_entries(root: Path = CATALOG_DIR, angles=None, scale: str | None = None,
                  seed: int | None = None, kind: str = "dem_fields",
                  **params) -> dict[float, Entry]:
    """The chute entry of ``kind`` (DEM fields or snapshots) of each angle (tan theta, rounded
    to 4 decimals), in the order of ``angles`` (all the catalog's, ascending, if ``None``): one
    scale, one entry per angle, of realisation ``seed`` (``None``: any, so that two seeds of one
    angle compete), in the scale's box and stiffness unless ``params`` give ``Lx``, ``Ly`` or
    ``stiffness_number``."""
    root = Path(root)

    def keep(e: Entry) -> bool:
        own_scale = all(k in params or k not in e.params for k in SCALE_PARAMS)
        return e.kind == kind and e.geometry == CHUTE and own_scale

    found = _select(root, keep, scale, {**params, "seed": seed})

    def angle(e: Entry) -> float:
        return round(float(e.params["tan_theta"]), 4)

    have = sorted({angle(e) for e in found})
    wanted = have if angles is None else [round(float(a), 4) for a in angles]
    missing = [a for a in wanted if a not in have]
    if missing or not wanted:
        chosen = f" of scale {scale}" if scale is not None else ""
        raise CatalogError(f"no chute {kind}{chosen} for tan(theta) = {missing or 'any'} in "
                           f"{root} (it has {have or 'none'})")
    found = [e for e in found if angle(e) in wanted]
    _one_scale(found, f"chute {kind}", root)
    by_angle = _one_per_slot(found, angle, lambda a: f"the chute at tan(theta) = {a:g}", root)
    return {a: by_angle[a] for a in wanted}


#: Global attributes of a chute file that differ between runs and are kept when stacking.
PER_ANGLE_ATTRS = {
    "z_lowest_mobile": {"long_name": "mean height of the lowest mobile particles",
                        "units": "1", "comment": "reduced: length in units of d"},
    "z_base_top": {"long_name": "top of the frozen rough base", "units": "1",
                   "comment": "reduced: length in units of d"},
}


def planar_fields(root: Path = CATALOG_DIR, scale: str | None = None, verify: bool = False,
                  **params) -> dict[str, xr.Dataset]:
    """Time-averaged planar DEM fields by entry name (lazy, labelled), chosen as
    :func:`planar_entries` says."""
    root = Path(root)
    return {name: _open(root, e, verify)
            for name, e in planar_entries(root, scale, **params).items()}


def chute_fields(root: Path = CATALOG_DIR, angles=None, scale: str | None = None,
                 verify: bool = False, **params) -> xr.Dataset:
    """Chute fields stacked on ``angle`` (tan theta), dims ``(angle, y, z)``, chosen as
    :func:`chute_entries` says; the entries must share one (y, z) grid."""
    root = Path(root)
    chosen = chute_entries(root, angles, scale, **params)
    parts = [_open(root, e, verify) for e in chosen.values()]
    try:
        stacked = xr.concat(parts, dim="angle", data_vars="all", coords="different",
                            compat="equals", join="exact", combine_attrs="drop_conflicts")
    except ValueError as exc:
        names = ", ".join(e.name for e in chosen.values())
        raise CatalogError(f"chute entries {names} do not stack on one (y, z) grid: "
                           f"{exc}") from None
    return stacked.assign(_per_angle_attributes(parts, stacked))


def _per_angle_attributes(parts: list[xr.Dataset], stacked: xr.Dataset) -> dict:
    """The heights of each run's base (:data:`PER_ANGLE_ATTRS`) that stacking drops where the
    angles' files differ, as variables on ``angle`` (the solver's ``z_min`` needs them)."""
    return {name: xr.DataArray([float(p.attrs[name]) for p in parts], dims="angle", attrs=attrs)
            for name, attrs in PER_ANGLE_ATTRS.items()
            if name not in stacked.attrs and all(name in p.attrs for p in parts)}
