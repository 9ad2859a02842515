"""The stages wired to the catalog: what ``granflow calibrate`` and ``granflow solve`` do.

The stage packages (:mod:`granflow.calibrate`, :mod:`granflow.solver`) take Datasets and return
Datasets; only this module reads their inputs from the catalog, names their entries and
registers what they make:

- :func:`pool_catalog_planar` pools the catalog's planar runs, :func:`calibrate_catalog` fits
  them and writes (and with ``register``, adds) the calibration ``calibration_<scale>``;
  :func:`planar_campaign` lists them in the order they were made, with their core-hours;
- :func:`solve_case` solves one catalog angle, :func:`solve_to_file` writes (and registers) it,
  :func:`solve_catalog` solves every (angle, granular variant, parameter source, top) the
  catalog lacks or holds stale (what ``make figures`` runs first).

The solver's f1, f2, f3 come from the catalog's calibration (``calibration``, the result:
entries ``solver_<variant>_t<tan theta>``, recording the calibration's entry and sha256) or
from the paper (``paper``, the reference: ``solver_paper_<variant>_t<tan theta>``).  A solve
under a free surface (``SolverSettings.top = 'free_surface'``) is named with ``free_surface_``
before the variant (``solver_free_surface_second_order_t0.60``).  A solve with Theta and phi
predicted by the energy closure of issue #18 rather than taken from DEM (``theta='closure'``,
:func:`granflow.closure.chute.solve_chute_predictive`, the closure fitted on the catalog's
planar runs) is named with ``theta_closure_`` (``solver_theta_closure_second_order_t0.50``) and
records the planar entries it was fitted on (``closure_planar_sha256``) and the fit's objective
(``closure_objective``); both together, the fully predictive chute of issue #19,
``solver_theta_closure_free_surface_second_order_t0.50``.  With the planar walls' law at the base instead of DEM's base Theta (``theta='closure_wall'``,
:func:`fit_wall_law`), ``theta_wall_`` (``solver_theta_wall_second_order_t0.50``).
"""

from __future__ import annotations

import dataclasses
import re
import tempfile
from pathlib import Path

from granflow import catalog
from granflow.catalog import CATALOG_DIR, CatalogError
from granflow.catalog.labels import CHUTE
from granflow.catalog.naming import number_text
from granflow.solver.settings import TOPS, SolverSettings
from granflow.solver.variants import GRANULAR_VARIANTS


def pool_catalog_planar(root: Path = CATALOG_DIR, scale: str | None = None, verify: bool = False,
                        **params):
    """The catalog's planar runs (:func:`granflow.catalog.planar_entries`) pooled along
    ``point`` by :func:`granflow.calibrate.pool_planar`.

    Raises
    ------
    CatalogError
        When the catalog has no planar DEM fields (of ``scale``, with ``params``).
    """
    from granflow.calibrate import pool_planar

    root = Path(root)
    runs = catalog.planar_entries(root, scale, **params)
    if not runs:
        raise CatalogError(f"the catalog at {root} has no planar DEM fields")
    # the pool labels points itself: the files as stored, without the entries' scalar labels
    return pool_planar({name: catalog.open_entry(name, root, verify, labelled=False).load()
                        for name in runs})


#: The ``history`` line of a DEM session: its start time (UTC) and ``granflow run``.
_RUN_SESSION = re.compile(r"^(\S+) granflow run\b", re.MULTILINE)


def planar_campaign(root: Path = CATALOG_DIR, scale: str | None = None
                    ) -> list[tuple[str, str, float]]:
    """The catalog's planar runs in the order they were made, as ``(name, started, core_hours)``.

    ``started`` is the earliest ``granflow run`` session of the file's ``history`` (UTC); the
    entries' ``git_commit`` (the coarse-graining's) does not order them: several share one and
    some are not in the repository's history.  Core-hours are the entry's ``wall_time_s`` (the
    work the trajectory holds, sessions lost to kills not counted) times the file's
    ``mpi_ranks`` and ``omp_threads`` (default 1), over 3600 s
    (:func:`granflow.calibrate.campaign.core_hours`).

    Raises
    ------
    CatalogError
        When the catalog has no planar DEM fields, or an entry's history names no
        ``granflow run`` session (naming it).
    """
    from granflow.calibrate.campaign import core_hours

    root = Path(root)
    runs = catalog.planar_entries(root, scale)
    if not runs:
        raise CatalogError(f"the catalog at {root} has no planar DEM fields")
    out = []
    for name, entry in runs.items():
        with catalog.open_entry(name, root, labelled=False) as ds:
            attrs = dict(ds.attrs)
        sessions = _RUN_SESSION.findall(str(attrs.get("history", "")))
        if not sessions:
            raise CatalogError(f"entry {name!r}: its history names no `granflow run` session, "
                               "so when the run was made is unknown")
        out.append((name, min(sessions), core_hours(entry.wall_time_s,
                                                    int(attrs.get("mpi_ranks", 1)),
                                                    int(attrs.get("omp_threads", 1)))))
    return sorted(out, key=lambda run: (run[1], run[0]))


def calibration_name(scale: str) -> str:
    """The catalog name of the calibration of the planar runs of ``scale``."""
    return f"calibration_{scale}"


def calibrate_catalog(out, table=None, scale: str = "quick", settings=None,
                      register: bool = False, root: Path = CATALOG_DIR):
    """Calibrate the catalog's planar runs of ``scale``; write ``out`` (and the Markdown
    comparison with the paper to ``table``), and add ``out`` to the catalog when ``register``.

    Returns
    -------
    granflow.catalog.Entry or None
        The entry added (``None`` without ``register``).
    """
    from granflow import calibrate
    from granflow.io import check_writable, write_netcdf

    for path in (out, table):
        if path:
            check_writable(path)
    cal = calibrate.calibrate(pool_catalog_planar(root, scale=scale),
                              settings or calibrate.CalibrationSettings())
    write_netcdf(cal, out)
    if table:
        Path(table).parent.mkdir(parents=True, exist_ok=True)
        Path(table).write_text(calibrate.comparison_table(cal))
    if not register:
        return None
    return catalog.add(out, kind="calibration", name=calibration_name(scale), replace=True,
                       root=root)


#: Where the solver's parameter functions come from: the catalog's calibration (the result) or
#: the paper's published fits (the reference).
PARAMETER_SOURCES = ("calibration", "paper")


#: Where the solver's Theta and phi come from: the DEM fields (the paper's way) or the energy
#: closure and phi(I) fitted on the catalog's planar runs (issue #18), with Theta held at DEM's
#: on the base or (``closure_wall``) the planar walls' law there; by the entry name's mode.
THETA_MODES = {"dem": "", "closure": "theta_closure_", "closure_wall": "theta_wall_"}
THETA_SOURCES = tuple(THETA_MODES)


def solver_entry_name(variant: str, angle_tan: float, source: str = "calibration",
                      top: str = "traction", theta: str = "dem") -> str:
    """The catalog name of the solution of ``variant`` at tan(theta) = ``angle_tan`` with the
    parameters of ``source`` under the top boundary ``top`` (:data:`.solver.settings.TOPS`),
    Theta and phi from ``theta`` (:data:`THETA_SOURCES`)."""
    if top not in TOPS:
        raise ValueError(f"unknown top {top!r}; choose from {TOPS}")
    if theta not in THETA_SOURCES:
        raise ValueError(f"unknown Theta source {theta!r}; choose from {THETA_SOURCES}")
    prefix = "solver_" if source == "calibration" else f"solver_{_source(source)}_"
    mode = THETA_MODES[theta] + ("" if top == "traction" else f"{top}_")
    return f"{prefix}{mode}{variant}_t{number_text(angle_tan, 2)}"


def _source(source: str) -> str:
    if source not in PARAMETER_SOURCES:
        raise ValueError(f"unknown parameter source {source!r}; choose from {PARAMETER_SOURCES}")
    return source


def calibration_entry(root: Path = CATALOG_DIR, scale: str = "quick"):
    """The catalog's calibration entry of ``scale``.

    Raises
    ------
    CatalogError
        If there is none, naming the command that makes it.
    """
    name = calibration_name(scale)
    entry = catalog.load_index(root).get(name)
    if entry is None:
        raise CatalogError(f"the catalog at {root} has no {name}: make it with `granflow "
                           "calibrate --register`, or solve with the paper's parameters")
    return entry


def parameter_functions(source: str, root: Path = CATALOG_DIR, scale: str = "quick"):
    """``paper``: the paper's f1, f2, f3 (Section 2.3); ``calibration``: those of the catalog's
    calibration of the planar runs of ``scale`` (:func:`calibration_entry`)."""
    from granflow.rheology.parameters import PAPER, from_calibration

    if _source(source) == "paper":
        return PAPER
    entry = calibration_entry(root, scale)
    return from_calibration(catalog.open_entry(entry.name, root, labelled=False).load())


def chute_angles(root: Path = CATALOG_DIR) -> list[float]:
    """tan(theta) of the catalog's chute runs in use (four decimals, each once), increasing."""
    return sorted({round(float(e.params["tan_theta"]), 4) for e in catalog.load_index(root).values()
                   if e.kind == "dem_fields" and e.geometry == CHUTE and not e.excluded})


def closure_planar(root: Path = CATALOG_DIR) -> dict:
    """sha256 of each planar entry the Theta closure is fitted on, by name."""
    entries = catalog.planar_entries(root)
    if not entries:
        raise CatalogError(f"the catalog at {root} has no planar DEM fields to fit the Theta "
                           "closure on")
    return {name: e.sha256 for name, e in entries.items()}


def _planar_attr(root: Path) -> str:
    """:func:`closure_planar` as the JSON attribute ``closure_planar_sha256``."""
    from granflow.io import json_attr

    return json_attr(closure_planar(root))


def fit_theta_closure(root: Path = CATALOG_DIR):
    """The energy closure (with a conductivity) and phi(I) fitted on every planar run of the
    catalog (:func:`granflow.closure.fit_energy` by the chute's objective
    :data:`~granflow.closure.energy.CHUTE_OBJECTIVE`, :func:`granflow.closure.fit_packing`)."""
    from granflow.closure import fit_energy, fit_packing, planar_profile
    from granflow.closure.energy import CHUTE_OBJECTIVE

    closure_planar(root)
    profiles = [planar_profile(n, ds.load()) for n, ds in catalog.planar_fields(root).items()]
    return fit_energy(profiles, objective=CHUTE_OBJECTIVE), fit_packing(profiles, "I")


def fit_wall_law(root: Path = CATALOG_DIR, closure=None):
    """The chute's base law (:data:`granflow.closure.wall.CHUTE_FORM`) fitted on the walls of
    every planar run of the catalog, with ``closure`` (default :func:`fit_theta_closure`'s)
    giving k (:func:`granflow.closure.fit_wall`)."""
    from granflow.closure import fit_wall, wall_samples
    from granflow.closure.wall import CHUTE_FORM

    closure = closure if closure is not None else fit_theta_closure(root)[0]
    runs = {n: ds.load() for n, ds in catalog.planar_fields(root).items()}
    return fit_wall([s for n, ds in runs.items() for s in wall_samples(n, ds, closure)],
                    CHUTE_FORM)


def dem_entry(angle_tan: float, root: Path = CATALOG_DIR):
    """The chute entry the solver reads at ``angle_tan`` (the one the chute view stacks)."""
    return next(iter(catalog.chute_entries(root, angles=[angle_tan]).values()))


def solve_case(angle_tan: float, settings: SolverSettings | None = None,
               params: str = "calibration", root: Path = CATALOG_DIR, theta: str = "dem"):
    """Solve one angle of the catalog's chute fields; returns the labelled solver Dataset,
    with the DEM entry it read (``dem_entry``, ``dem_sha256``), ``parameter_source`` and, for
    ``calibration``, the calibration it used (``calibration_entry``, ``calibration_sha256``).
    With ``theta='closure'`` Theta and phi are predicted (:func:`fit_theta_closure`,
    :func:`granflow.closure.chute.solve_chute_predictive`), with ``theta_source`` and
    ``closure_planar_sha256`` (JSON: the planar entries fitted on) and ``closure_objective``
    (the fit's, :data:`~granflow.closure.energy.CHUTE_OBJECTIVE`); with
    ``theta='closure_wall'`` the base condition is the planar walls' law (:func:`fit_wall_law`).

    Raises
    ------
    CatalogError
        If the catalog holds no chute run at ``angle_tan``; the message lists the angles it has.
    """
    from granflow.solver import solve_chute

    angles = chute_angles(root)
    if round(float(angle_tan), 4) not in angles:
        raise CatalogError(f"the catalog at {root} has no chute run at tan(theta) = {angle_tan}; "
                           f"it has {', '.join(f'{a:g}' for a in angles) or 'none'}")
    inputs = catalog.chute_fields(root, angles=[angle_tan]).isel(angle=0).load()
    settings, functions = settings or SolverSettings(), parameter_functions(params, root)
    if theta in ("closure", "closure_wall"):
        from granflow.closure.chute import solve_chute_predictive
        from granflow.closure.energy import CHUTE_OBJECTIVE

        closure, law = fit_theta_closure(root)
        base = {} if theta == "closure" else {"base": fit_wall_law(root, closure)}
        out = solve_chute_predictive(inputs, angle_tan, closure, law, settings, functions,
                                     **base)
        out.attrs.update(closure_planar_sha256=_planar_attr(root),
                         closure_objective=CHUTE_OBJECTIVE)
    else:
        out = solve_chute(inputs, angle_tan, settings, functions)
    dem = dem_entry(angle_tan, root)
    out.attrs.update(parameter_source=params, dem_entry=dem.name, dem_sha256=dem.sha256,
                     theta_source=theta)
    if params == "calibration":
        cal = calibration_entry(root)
        out.attrs.update(calibration_entry=cal.name, calibration_sha256=cal.sha256)
    return out


def register_solution(ds, name: str, root: Path = CATALOG_DIR):
    """Add the solver Dataset ``ds`` to the catalog as ``name`` (replacing it)."""
    from granflow.io import write_netcdf

    with tempfile.TemporaryDirectory() as tmp:
        path = write_netcdf(ds, Path(tmp) / f"{name}.nc")
        return catalog.add(path, kind="solver", name=name, replace=True, root=root)


def solve_to_file(angle_tan: float, settings: SolverSettings | None = None,
                  params: str = "calibration", out=None, register: bool = False,
                  root: Path = CATALOG_DIR, theta: str = "dem"):
    """:func:`solve_case`, written to ``out`` (default ``runs/<entry name>.nc``) and, with
    ``register``, added to the catalog; returns ``(path, entry or None)``."""
    from granflow.io import check_writable, write_netcdf

    settings = settings or SolverSettings()
    name = solver_entry_name(settings.variant, angle_tan, params, settings.top, theta)
    out = check_writable(out or f"runs/{name}.nc")
    ds = solve_case(angle_tan, settings, params, root, theta)
    write_netcdf(ds, out)
    return out, (register_solution(ds, name, root) if register else None)


def _up_to_date(name: str, angle_tan: float, source: str, root: Path,
                theta: str = "dem") -> bool:
    """A solver entry exists and was computed with ``source``'s parameters from the catalog's
    current DEM fields and, for ``calibration``, from its current calibration (and, for
    ``theta='closure'``, with the closure fitted on its current planar runs by the chute's
    current objective)."""
    if name not in catalog.load_index(root):
        return False
    with catalog.open_entry(name, root, labelled=False) as ds:
        attrs = dict(ds.attrs)
    current = (attrs.get("dem_sha256") == dem_entry(angle_tan, root).sha256
               and attrs.get("parameter_source") == source)
    if source == "calibration":
        current = current and attrs.get("calibration_sha256") == calibration_entry(root).sha256
    if theta in ("closure", "closure_wall"):
        from granflow.closure.energy import CHUTE_OBJECTIVE

        current = (current and attrs.get("closure_planar_sha256") == _planar_attr(root)
                   and attrs.get("closure_objective") == CHUTE_OBJECTIVE)
    return current


#: Parameter sources whose free-surface entries :func:`solve_catalog` makes where the catalog
#: lacks them (the REPORT's free-surface table reads these); a free-surface entry of another
#: source is kept up to date where it exists (the paper's parameters diverge at tan 0.60).
FREE_SURFACE_SOURCES = ("calibration",)


def _catalog_cases(variants, sources, tops, thetas, root: Path):
    """``(name, angle, variant, source, top, theta)`` of every entry :func:`solve_catalog`
    keeps: all flat-top ones, the free-surface ones of :data:`FREE_SURFACE_SOURCES` and those
    that exist; with ``'closure'`` in ``thetas`` the calibration's second-order Theta-closure
    solve of every angle under each of ``tops``, with ``'closure_wall'`` that with the planar
    walls' base law under the flat top."""
    index, angles = catalog.load_index(root), chute_angles(root)
    for source in sources:
        for top in tops:
            for angle in angles:
                for variant in variants:
                    name = solver_entry_name(variant, angle, source, top)
                    if top == "traction" or source in FREE_SURFACE_SOURCES or name in index:
                        yield name, angle, variant, source, top, "dem"
    if "closure" in thetas and "calibration" in sources:
        for top in tops:
            for angle in angles:
                yield (solver_entry_name("second_order", angle, top=top, theta="closure"), angle,
                       "second_order", "calibration", top, "closure")
    if "closure_wall" in thetas and "calibration" in sources and "traction" in tops:
        for angle in angles:
            yield (solver_entry_name("second_order", angle, theta="closure_wall"), angle,
                   "second_order", "calibration", "traction", "closure_wall")


def solve_catalog(variants=tuple(GRANULAR_VARIANTS), missing_only: bool = True,
                  root: Path = CATALOG_DIR, log=print, settings: SolverSettings | None = None,
                  sources=PARAMETER_SOURCES, tops=TOPS, thetas=("dem",)) -> list[str]:
    """Solve and register every (angle, variant, parameter source, top) the catalog lacks, or
    holds from DEM fields or a calibration that have since been replaced, with ``settings`` (the
    variant and top replaced by each of ``variants`` and ``tops``); return the entry names.

    Under ``top = 'free_surface'`` (the steady solver's) the entries of
    :data:`FREE_SURFACE_SOURCES` are made where missing, and those of the other sources redone
    where they exist and are stale, so that no free-surface entry outlives its inputs.  With
    ``'closure'`` in ``thetas``, also the second-order Theta-closure solve of every angle with
    the calibration (when ``'calibration'`` is in ``sources``) under each top (under the free
    surface the fully predictive chute), stale too when a planar run changed; likewise with
    ``'closure_wall'`` under the flat top, the base condition from the planar walls.

    A case whose solver diverges is logged with its diagnostic and left out, its out-of-date
    entry (if any) removed, so that no view reads a solution of other inputs; it is tried again
    next time, and the other cases go on.
    """
    from granflow.solver.diagnostics import SolverDivergence

    settings, done = settings or SolverSettings(), []
    cases = list(_catalog_cases(variants, sources, tops, thetas, root))
    for name, angle, variant, source, top, theta in cases:
        if missing_only and _up_to_date(name, angle, source, root, theta):
            continue
        try:
            ds = solve_case(angle, dataclasses.replace(settings, variant=variant, top=top),
                            source, root, theta)
        except SolverDivergence as exc:
            log(f"[solve] {name}: not solved, the solver diverged: {exc}")
            if name in catalog.load_index(root):  # stale: not what the case now is
                catalog.remove(name, root)
                log(f"[solve] {name}: its out-of-date entry removed")
            continue
        register_solution(ds, name, root)
        log(f"[solve] {name}: {float(ds.attrs['wall_time_s']):.1f} s, "
            f"converged {ds.attrs['converged']}")
        done.append(name)
    return done
