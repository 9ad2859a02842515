"""Shared pieces of the figure scripts: where the catalog and the outputs are, the style, the
geometry colours, deterministic saving, and the catalog readers every figure uses (the
figure-building blocks the scripts share are in :mod:`common`).

Every figure reads the catalog only (``granflow.catalog``); nothing here invents data.  When a
geometry, an angle or a whole kind of entry is missing, the readers return what exists and the
figures say what is missing, in the figure and on stderr.

Byte-reproducible output: PNG without the ``Software`` tag, PDF without creation date and
producer strings (``SOURCE_DATE_EPOCH`` is honoured by matplotlib as well), DejaVu fonts that ship
with matplotlib, and no timestamps drawn into the figures.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from granflow import catalog
from granflow.calibrate import GEOMETRIES

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CATALOG = catalog.CATALOG_DIR
OUT = HERE / "out"
STYLE = HERE / "granflow.mplstyle"

#: Planar geometries (Figure 2) in the order of the style's colour cycle.
GEOMETRY_LABELS = {
    "simple_shear": "simple shear",
    "shear_gravity": "shear with gravity",
    "vertical_chute": "vertical chute",
    "tilted_chute": "tilted chute",
    "concave": "concave",
}
#: Chute inclinations of Section 3 (tan theta); which of them the catalog holds is read from it.
PAPER_ANGLES = (0.47, 0.50, 0.55, 0.60)
#: Solver variants of the supplementary comparison.
VARIANTS = ("second_order", "mu2_zero", "mu3_zero", "first_order")
VARIANT_LABELS = {"second_order": "second-order model", "mu2_zero": r"$\mu_2 = 0$",
                  "mu3_zero": r"$\mu_3 = 0$", "first_order": r"first order ($\mu_2 = \mu_3 = 0$)"}

# Axis labels with symbol and (reduced) units.
LABEL_I = r"inertial number $I$ (1)"
LABEL_RATIO = r"$|\sigma_{xz}/\sigma_{zz}|$ (1)"
LABEL_Y = r"$y/d$"
LABEL_Z = r"$z/d$"


def setup() -> None:
    """Agg backend (set at import) and the project style."""
    plt.style.use(str(STYLE))


def geometry_colours() -> dict[str, str]:
    """Colour of each planar geometry: the style's cycle, in :data:`GEOMETRIES` order."""
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return {g: cycle[i % len(cycle)] for i, g in enumerate(GEOMETRIES)}


def angle_colours(angles) -> dict[float, tuple]:
    cmap = plt.get_cmap("viridis")
    return {a: cmap(0.15 + 0.7 * i / max(len(angles) - 1, 1)) for i, a in enumerate(angles)}


def parse_args(doc: str, argv=None) -> argparse.Namespace:
    """``--out DIR`` (default ``paper_figures/out``) and ``--catalog DIR`` (the project's)."""
    ap = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help="output folder")
    ap.add_argument("--catalog", type=Path, default=CATALOG, help="catalog folder")
    return ap.parse_args(argv)


def log(name: str, message: str) -> None:
    print(f"{name}: {message}", file=sys.stderr)


def save(fig, out: Path, name: str) -> list[Path]:
    """Write ``<out>/<name>.png`` and ``.pdf`` deterministically; close the figure."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png, pdf = out / f"{name}.png", out / f"{name}.pdf"
    fig.savefig(png, metadata={"Software": None})
    fig.savefig(pdf, metadata={"Creator": None, "Producer": None, "CreationDate": None})
    plt.close(fig)
    return [png, pdf]


def skip(name: str, reason: str) -> int:
    """Log why a figure is not drawn (no file is written); exit status 0."""
    log(name, f"skipped, {reason}")
    return 0


def note(ax, text: str, **kw) -> None:
    """Write ``text`` in the middle of an axes (a panel whose data the catalog lacks)."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=7,
            color="0.35", wrap=True, **kw)


def missing_note(fig, text: str) -> None:
    """A line at the bottom of the figure saying which data the catalog lacks."""
    if text:
        import textwrap

        width = int(18 * fig.get_figwidth())  # characters of 6 pt type across the figure
        # never break inside $...$: a line break splits the math and matplotlib shows it raw
        parts = text.split("$")
        keep = "$".join(p.replace(" ", "\0") if k % 2 else p for k, p in enumerate(parts))
        lines = textwrap.fill(keep, width, break_on_hyphens=False).replace("\0", " ")
        fig.text(0.01, 1.0, lines, fontsize=6, color="0.35", ha="left", va="bottom")


# ---------------------------------------------------------------------------------------------
# catalog readers


def entries(root: Path, kind: str) -> dict:
    return {n: e for n, e in sorted(catalog.load_index(root).items()) if e.kind == kind}


def open_entry(root: Path, entry) -> xr.Dataset:
    return xr.open_dataset(Path(root) / entry.file)


def planar_points(root: Path, cal=None):
    """Points of every planar run that pass the cuts, with the derived quantities of Figs. 3-9
    (:func:`granflow.calibrate.pipeline.derived_fields`), or ``None`` when the catalog has no
    planar fields.  The Theta exponents p1, p2 are the calibration's when ``cal`` is given (the
    paper's 1/6 otherwise)."""
    from granflow.calibrate import apply_cuts
    from granflow.calibrate.pipeline import CalibrationSettings, derived_fields

    if not catalog.planar_fields(root):
        return None
    settings = CalibrationSettings()
    if cal is not None and "p1" in cal and "p2" in cal:
        settings = CalibrationSettings(p1=float(cal["p1"]), p2=float(cal["p2"]))
    pooled = catalog.pooled_planar(root)
    try:
        return derived_fields(apply_cuts(pooled), settings).load()
    except ValueError as exc:  # no point passes the cuts
        log("planar", str(exc))
        return None


def calibration(root: Path, name: str = ""):
    """``(cal, origin)``: the catalog's calibration entry (the first by name), else the calibration
    of the catalog's planar fields computed now, else ``(None, reason)``."""
    cals = entries(root, "calibration")
    if cals:
        entry_name = min(cals)
        cal = xr.load_dataset(Path(root) / cals[entry_name].file)
        origin = f"catalog entry {entry_name}"
        try:
            used = set(json.loads(cal.attrs.get("runs_used", "[]")))
        except ValueError:
            used = set()
        planar = set(catalog.planar_fields(root))
        if used and used != planar:
            origin += (f" (fitted on {len(used)} runs, {len(used & planar)} of the catalog's "
                       f"{len(planar)} planar runs: stale?)")
            if name:
                log(name, f"calibration {entry_name} was not fitted on the catalog's planar runs")
        return cal, origin
    if not catalog.planar_fields(root):
        return None, "no calibration entry and no planar fields in the catalog"
    from granflow.calibrate import calibrate

    if name:
        log(name, "no calibration entry in the catalog: calibrating its planar fields now")
    pooled = catalog.pooled_planar(root)
    try:
        return calibrate(pooled), "computed from the catalog's planar fields"
    except (ValueError, np.linalg.LinAlgError) as exc:
        return None, f"calibration of the catalog's planar fields failed: {exc}"


def curve(cal, k: str):
    """Our master curve ``f_k`` from a calibration Dataset (``None`` if it lacks it)."""
    from granflow.rheology.parameters import PowerSum

    if cal is None or f"{k}_coefficient" not in cal:
        return None
    return PowerSum(tuple(float(c) for c in np.asarray(cal[f"{k}_coefficient"])),
                    tuple(float(e) for e in np.asarray(cal[f"{k}_exponent"])))


def missing_geometries(pts) -> list[str]:
    have = set() if pts is None else set(np.unique(pts["geometry"].values.astype(str)))
    return [g for g in GEOMETRIES if g not in have]


def scatter_by_geometry(ax, pts, x: str, y: str, geometries=GEOMETRIES, **kw) -> None:
    """Points of ``pts[y]`` against ``pts[x]``, one colour per geometry (legend labels)."""
    colours = geometry_colours()
    geo = pts["geometry"].values.astype(str)
    for g in geometries:
        sel = geo == g
        xv, yv = pts[x].values[sel], pts[y].values[sel]
        ok = np.isfinite(xv) & np.isfinite(yv)
        if not ok.any():
            continue
        ax.scatter(xv[ok], yv[ok], s=kw.get("s", 5), color=colours[g], alpha=kw.get("alpha", 0.6),
                   linewidths=0, label=GEOMETRY_LABELS[g], rasterized=False)


def legend_lines(ax, **kw) -> None:
    """Legend of the curves only (the geometry colours are in another panel's legend)."""
    lines = [h for h in ax.get_lines() if not h.get_label().startswith("_")]
    if lines:
        ax.legend(handles=lines, **kw)


def i_grid(pts, n: int = 200) -> np.ndarray:
    I = pts["I"].values
    I = I[np.isfinite(I) & (I > 0)]
    return np.logspace(np.log10(I.min()), np.log10(I.max()), n)


def planar_figure_missing(pts) -> str:
    missing = missing_geometries(pts)
    return ("not in the catalog: " + ", ".join(GEOMETRY_LABELS[g] for g in missing)) if missing else ""


def chute(root: Path):
    """Chute fields on (angle, y, z), or ``None``; and the paper angles the catalog lacks."""
    try:
        ds = catalog.chute_fields(root)
    except catalog.CatalogError:
        return None, list(PAPER_ANGLES)
    have = [round(float(a), 2) for a in ds["angle"].values]
    return ds, [a for a in PAPER_ANGLES if a not in have]


def snapshots(root: Path) -> dict[str, tuple]:
    """Snapshot entries by name: ``(entry, Dataset)``."""
    return {n: (e, open_entry(root, e)) for n, e in entries(root, "dem_snapshot").items()}


def scene_params(ds) -> dict:
    raw = ds.attrs.get("scene_params", "{}")
    try:
        return json.loads(raw) if isinstance(raw, str) else dict(raw)
    except ValueError:
        return {}


def solver_entries(root: Path) -> dict[tuple[str, float], xr.Dataset]:
    """Solver outputs by ``(variant, tan theta)``; the first entry by name wins a tie."""
    out = {}
    for e in entries(root, "solver").values():
        ds = open_entry(root, e)
        key = (str(ds.attrs.get("variant", "second_order")),
               round(float(ds.attrs.get("angle_tan", e.params.get("tan_theta", np.nan))), 2))
        out.setdefault(key, ds)
    return out


def dem_on_solver_domain(dem: xr.Dataset, sol: xr.Dataset) -> xr.Dataset:
    """DEM chute fields cut to the solver's domain (y >= 0 up to the solver's edges)."""
    y0, y1 = float(sol["y"].min()), float(sol["y"].max())
    z0, z1 = float(sol["z"].min()), float(sol["z"].max())
    h = 0.5 * float(np.diff(sol["y"].values[:2])[0]) if sol.sizes["y"] > 1 else 0.0
    k = 0.5 * float(np.diff(sol["z"].values[:2])[0]) if sol.sizes["z"] > 1 else 0.0
    return dem.sel(y=slice(y0 - h, y1 + h), z=slice(z0 - k, z1 + k))


def exponent_text(p: float) -> str:
    """``1/6`` for the paper's exponent, else the number."""
    return "1/6" if abs(p - 1.0 / 6.0) < 1e-9 else f"{p:.3g}"


def angle_text(a: float) -> str:
    return rf"$\tan\theta = {a:.2f}$"


def particle_slice(ds, axis: str, at: float | None = None):
    """Particles cut by the plane ``axis = at`` (the box middle by default): positions, the
    radius of their cross-section, kinds and velocities, as arrays."""
    box = json.loads(ds.attrs.get("box", "{}")) if isinstance(ds.attrs.get("box"), str) else {}
    c = ds[axis].values.astype(float)
    if at is None:
        lo, hi = box.get(f"{axis}lo", np.nanmin(c)), box.get(f"{axis}hi", np.nanmax(c))
        at = 0.5 * (lo + hi)
    r = ds["radius"].values.astype(float)
    cut = np.abs(c - at) < r
    rc = np.sqrt(np.clip(r[cut] ** 2 - (c[cut] - at) ** 2, 0.0, None))
    out = {k: ds[k].values[cut].astype(float) for k in ("x", "y", "z", "vx", "vy", "vz")
           if k in ds}
    out.update(r=rc, kind=ds["kind"].values[cut].astype(int), at=at)
    return out


def draw_circles(ax, u, v, r, colours) -> None:
    """Discs of radius ``r`` at ``(u, v)`` in data units."""
    from matplotlib.collections import EllipseCollection

    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy",
                                        offsets=np.column_stack([u, v]),
                                        offset_transform=ax.transData, facecolors=colours,
                                        edgecolors="none"))


# ---------------------------------------------------------------------------------------------
# solver figures


def solver_inputs(root: Path, name: str):
    """``(solutions, dem)`` for the solver figures, or ``None`` when the catalog has no solver
    entry (the figure is then skipped: no file, exit status 0)."""
    sols = solver_entries(root)
    if not sols:
        return None
    dem, _ = chute(root)
    return sols, dem


def dem_angle(dem, angle: float):
    """DEM chute fields at ``angle`` on (y, z), or ``None`` if the catalog lacks that angle."""
    if dem is None:
        return None
    have = [round(float(a), 2) for a in dem["angle"].values]
    if round(angle, 2) not in have:
        return None
    return dem.isel(angle=have.index(round(angle, 2))).load().transpose("y", "z")


def mesh(ax, da, norm=None, cmap="RdBu_r"):
    """``pcolormesh`` of a (y, z) field on its cell centres."""
    da = da.transpose("y", "z")
    return ax.pcolormesh(da["y"].values, da["z"].values, da.values.T, shading="nearest",
                         norm=norm, cmap=cmap, rasterized=True)


def quiver(ax, y, z, vy, vz, scale: float, colour: str = "k", step: int = 1):
    """Arrows of (v_y, v_z) on the (y, z) grid, every ``step``-th point; ``scale`` in data units
    of speed per d of arrow length."""
    Y, Z = np.meshgrid(y[::step], z[::step], indexing="ij")
    return ax.quiver(Y, Z, vy[::step, ::step], vz[::step, ::step], color=colour, angles="xy",
                     scale_units="xy", scale=scale, width=0.006, headwidth=3.5)


def robust_limit(values, q: float = 98.0) -> float:
    """The ``q``-th percentile of ``|values|`` (a colour limit that outliers do not set)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    return float(np.percentile(v, q)) if v.size else np.nan


def metrics(sol) -> dict:
    raw = sol.attrs.get("dem_metrics", "{}")
    try:
        return json.loads(raw) if isinstance(raw, str) else {}
    except ValueError:
        return {}


def fit_label(cal, symbol: str) -> str:
    """Legend label of our fitted curve (marked when only the master curves could be fitted)."""
    partial = cal is not None and bool(cal.attrs.get("partial"))
    return f"{symbol}, granflow fit" + (" (master curve alone)" if partial else "")
