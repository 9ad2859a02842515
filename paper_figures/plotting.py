"""Plotting primitives and the style the figure scripts share: labels and colours, notes for
what the catalog lacks, the planar scatter panels (Figs. 3-9) and the DEM-vs-solver panels
(Figs. 11-14, S1).

The style file is ``granflow.mplstyle`` (applied by :func:`paths.setup`); the colours of the
planar geometries follow its cycle in :data:`granflow.scenes.planar.GEOMETRIES` order.
"""

from __future__ import annotations

import textwrap

import data
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.colors import TwoSlopeNorm

from granflow.rheology.parameters import PAPER
from granflow.scenes.planar import GEOMETRIES

#: Legend labels of the planar geometries (Figure 2).
GEOMETRY_LABELS = {
    "simple_shear": "simple shear",
    "shear_gravity": "shear with gravity",
    "vertical_chute": "vertical chute",
    "tilted_chute": "tilted chute",
    "concave": "concave",
}
#: Legend labels of the solver variants of the supplementary comparison.
VARIANT_LABELS = {"second_order": "second-order model", "mu2_zero": r"$\mu_2 = 0$",
                  "mu3_zero": r"$\mu_3 = 0$", "first_order": r"first order ($\mu_2 = \mu_3 = 0$)"}

# Axis labels with symbol and (reduced) units.
LABEL_I = r"inertial number $I$ (1)"
LABEL_RATIO = r"$|\sigma_{xz}/\sigma_{zz}|$ (1)"
LABEL_Y = r"$y/d$"
LABEL_Z = r"$z/d$"
#: x axis of a planar scatter panel: ``pts`` variable -> (scale, label).
X_AXES = {"I": ("log", LABEL_I), "stress_ratio": ("linear", LABEL_RATIO)}


# ---------------------------------------------------------------------------------------------
# colours, labels, notes


def geometry_colours() -> dict[str, str]:
    """Colour of each planar geometry: the style's cycle, in :data:`GEOMETRIES` order."""
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return {g: cycle[i % len(cycle)] for i, g in enumerate(GEOMETRIES)}


def angle_colours(angles) -> dict[float, tuple]:
    """A viridis colour per chute angle, in the order given."""
    cmap = plt.get_cmap("viridis")
    return {a: cmap(0.15 + 0.7 * i / max(len(angles) - 1, 1)) for i, a in enumerate(angles)}


def exponent_text(p: float) -> str:
    """``1/6`` for the paper's exponent, else the number."""
    return "1/6" if abs(p - 1.0 / 6.0) < 1e-9 else f"{p:.3g}"


def angle_text(a: float) -> str:
    return rf"$\tan\theta = {a:.2f}$"


def fit_label(cal, symbol: str) -> str:
    """Legend label of our fitted curve (marked when only the master curves could be fitted)."""
    partial = cal is not None and bool(cal.attrs.get("partial"))
    return f"{symbol}, granflow fit" + (" (master curve alone)" if partial else "")


def note(ax, text: str, **kw) -> None:
    """Write ``text`` in the middle of an axes (a panel whose data the catalog lacks)."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=7,
            color="0.35", wrap=True, **kw)


def missing_note(fig, text: str) -> None:
    """A line at the bottom of the figure saying which data the catalog lacks."""
    if text:
        width = int(18 * fig.get_figwidth())  # characters of 6 pt type across the figure
        # never break inside $...$: a line break splits the math and matplotlib shows it raw
        parts = text.split("$")
        keep = "$".join(p.replace(" ", "\0") if k % 2 else p for k, p in enumerate(parts))
        lines = textwrap.fill(keep, width, break_on_hyphens=False).replace("\0", " ")
        fig.text(0.01, 1.0, lines, fontsize=6, color="0.35", ha="left", va="bottom")


def list_note(fig, prefix: str, missing, otherwise: str = "") -> None:
    """The figure's bottom line: ``prefix`` and the ``missing`` items, or ``otherwise`` when
    nothing is missing (no line when that is empty).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    prefix : str
        Text before the comma-separated items, e.g. ``"not in the catalog: "``.
    missing : list of str
        What the catalog lacks.
    otherwise : str, optional
        The line when nothing is missing.
    """
    missing_note(fig, (prefix + ", ".join(missing)) if missing else otherwise)


# ---------------------------------------------------------------------------------------------
# planar-flow figures (3-9)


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


def planar_figure_missing(pts) -> str:
    """``not in the catalog: ...`` naming the planar geometries without points, or ``""``."""
    missing = data.missing_geometries(pts)
    return ("not in the catalog: " + ", ".join(GEOMETRY_LABELS[g] for g in missing)) if missing else ""


def scatter_panel(ax, pts, y: str, title: str, ylabel: str | None = None, x: str = "I",
                  geometries=GEOMETRIES) -> bool:
    """One scatter panel of a planar figure: ``pts[y]`` against ``pts[x]``, a colour per
    geometry, or a note when the catalog has no planar points.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    pts : xarray.Dataset or None
        Planar points (:func:`data.planar_points`).
    y : str
        Variable on the y axis.
    title : str
        Panel title, e.g. ``"(A)"``.
    ylabel : str, optional
        y-axis label (none when ``None``, e.g. a shared axis labelled elsewhere).
    x : {"I", "stress_ratio"}
        Variable on the x axis (:data:`X_AXES`: log I or linear |sigma_xz/sigma_zz|).
    geometries : sequence of str, optional
        The geometries drawn.

    Returns
    -------
    bool
        Whether points were drawn (``False``: the catalog has no planar points).
    """
    xscale, xlabel = X_AXES[x]
    labels = {"xlabel": xlabel} if ylabel is None else {"xlabel": xlabel, "ylabel": ylabel}
    ax.set(xscale=xscale, **labels)
    ax.set_title(title, loc="left")
    if pts is None:
        note(ax, "no planar DEM fields in the catalog")
        return False
    scatter_by_geometry(ax, pts, x, y, geometries=geometries)
    return True


def plot_master_curve(ax, pts, cal, k: str) -> None:
    """The paper's master curve ``f_k`` (dashed) and ours (solid, when the calibration has it)
    over the I range of ``pts``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    pts : xarray.Dataset
        Planar points (their I range).
    cal : xarray.Dataset or None
        Calibration (:func:`data.calibration`).
    k : {"f1", "f2", "f3"}
        The master curve.
    """
    I = data.i_grid(pts)
    symbol = f"$f_{k[1:]}$"
    ax.plot(I, getattr(PAPER, k)(I), "k--", label=f"{symbol}, Kim & Kamrin 2023")
    ours = data.curve(cal, k)
    if ours is not None:
        ax.plot(I, ours(I), color="k", lw=1.0, label=fit_label(cal, symbol))


def legends(points_ax, curves_ax, points_loc: str, curves_loc: str) -> None:
    """The geometry legend on ``points_ax`` and the curve legend on ``curves_ax``.

    Parameters
    ----------
    points_ax, curves_ax : matplotlib.axes.Axes
    points_loc, curves_loc : str
        Their ``loc``.
    """
    points_ax.legend(loc=points_loc, markerscale=2)
    legend_lines(curves_ax, loc=curves_loc)


def note_dropped(ax, pts, var: str) -> None:
    """Say in the corner of ``ax`` how many points have no ``var`` (Theta_xx <= Theta_yy: no
    real power of Theta_xx - Theta_yy), if any."""
    dropped = int((~np.isfinite(pts[var].values)).sum())
    if dropped:
        ax.text(0.98, 0.02, rf"{dropped} points with $\Theta_{{xx}} \leq \Theta_{{yy}}$ left out",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=6)


def calibration_note(fig, pts, origin: str) -> None:
    """The figure's bottom line: the planar geometries the catalog lacks and the calibration's
    origin."""
    missing = planar_figure_missing(pts)
    missing_note(fig, "; ".join(t for t in (missing, f"calibration: {origin}") if t))


# ---------------------------------------------------------------------------------------------
# particle snapshots (Figs. 2, 10)


def draw_circles(ax, u, v, r, colours) -> None:
    """Discs of radius ``r`` at ``(u, v)`` in data units."""
    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy",
                                        offsets=np.column_stack([u, v]),
                                        offset_transform=ax.transData, facecolors=colours,
                                        edgecolors="none"))


# ---------------------------------------------------------------------------------------------
# DEM-vs-solver figures (11-14, S1)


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


def pair_figure(sols: dict, dem, angle: float, nrows: int, figsize, ncols: int = 2):
    """A figure of ``nrows`` x ``ncols`` panels, DEM (left) against the second-order solver
    (right) at ``angle``, and the two datasets on the solver's domain.

    Parameters
    ----------
    sols : dict
        Solver entries by ``(variant, tan theta)`` (:func:`data.solver_entries`).
    dem : xarray.Dataset or None
        DEM chute fields (:func:`data.chute`).
    angle : float
        tan theta.
    nrows : int
        Number of rows (one per field).
    figsize : tuple of float
        Figure size in inches.
    ncols : int
        Panels per row: the DEM's (raw, then e.g. smoothed), the solver's last.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of matplotlib.axes.Axes, shape (nrows, ncols)
    pair : tuple or None
        ``(dem, solution)``; ``None`` when the catalog lacks either, in which case every panel
        is blanked and the first says what is missing.
    """
    s = sols.get(("second_order", angle))
    d = data.dem_for_solver(dem, angle, s)
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False)
    if s is not None and d is not None:
        return fig, axes, (d, s)
    what = [w for w, x in (("DEM fields", d), ("solver entry", s)) if x is None]
    for ax in axes.flat:
        ax.set_axis_off()
    note(axes[0, 0], f"no {' or '.join(what)} at " + angle_text(angle))
    return fig, axes, None


def rms_difference(dem, sol) -> float:
    """Root mean square of the solver field less the DEM's interpolated (linearly) to the
    solver's cells, over the cells where both are finite."""
    diff = (sol - dem.interp(y=sol["y"], z=sol["z"])).values
    return float(np.sqrt(np.nanmean(diff**2)))


def dem_solver_row(fig, axes_row, name: str, parts, title: str, colour_label: str,
                   who=("DEM", "second-order solver"), scale_from=None) -> None:
    """One row of a DEM (left) against solver (right) figure: (y, z) fields on one symmetric
    colour scale up to the largest 98th percentile of |value| (of the parts ``scale_from``
    picks, default all; the others saturate), and its colour bar; the solver panel's title
    gives its root-mean-square difference to each DEM panel (:func:`rms_difference`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    axes_row : array of matplotlib.axes.Axes
        One per part.
    name : str
        Field name, for the note of a side that lacks it.
    parts : sequence of xarray.DataArray or None
        The DEM field(s) and, last, the solver field on (y, z); ``None`` where that side lacks
        the field.
    title : str
        Panel title before ``", <who>"``.
    colour_label : str
        Colour-bar label.
    who : sequence of str
        What each part is, the solver last.
    scale_from : sequence of int, optional
        Indices of the parts that set the colour scale.
    """
    scaled = parts if scale_from is None else [parts[k] for k in scale_from]
    finite = [robust_limit(p.values) for p in scaled if p is not None]
    vmax = max([v for v in finite if np.isfinite(v)] or [1.0]) or 1.0
    norm = TwoSlopeNorm(0.0, -vmax, vmax)
    m = None
    sol, dems = parts[-1], parts[:-1]
    error = ("" if sol is None or any(p is None for p in dems) else "\nrms solver - "
             + "; ".join(f"{w} {rms_difference(p, sol):.2g}" for w, p in zip(who, dems)))
    for ax, p, w, tail in zip(axes_row, parts, who, [""] * len(dems) + [error]):
        ax.set_title(f"{title}, {w}{tail}", loc="left", fontsize=6)
        ax.set(xlabel=LABEL_Y, ylabel=LABEL_Z)
        if p is None:
            note(ax, f"{name} not in the {w} data")
            continue
        m = mesh(ax, p, norm=norm)
        ax.set_aspect("equal")
    if m is not None:
        fig.colorbar(m, ax=axes_row, shrink=0.8, extend="both", label=colour_label)
