"""Figure-building blocks shared by the figure scripts (the catalog readers, the style and the
saving are in :mod:`paths`).

* the command line of a script: :func:`run_figure`, and :func:`run_solver_figure` for the
  DEM-vs-solver figures (skipped while the catalog has no solver entry);
* the planar-flow figures 3-9: :func:`calibrated_points`, :func:`scatter_panel`,
  :func:`plot_master_curve`, :func:`legends`, :func:`note_dropped`, :func:`calibration_note`;
* the DEM-vs-solver figures 11-14 and S1: :func:`dem_for_solver`, :func:`pair_figure`,
  :func:`dem_solver_row`;
* :func:`list_note`, the figure's line naming what the catalog lacks.
"""

from __future__ import annotations

import json

import matplotlib.pyplot as plt
import numpy as np
import paths
from matplotlib.colors import TwoSlopeNorm

from granflow.calibrate import GEOMETRIES
from granflow.rheology.parameters import PAPER

#: x axis of a planar scatter panel: ``pts`` variable -> (scale, label).
X_AXES = {"I": ("log", paths.LABEL_I), "stress_ratio": ("linear", paths.LABEL_RATIO)}


# ---------------------------------------------------------------------------------------------
# command line


def run_figure(doc: str, argv, name: str, draw) -> int:
    """Run one figure script: parse ``--out`` and ``--catalog``, apply the style, and save the
    figure that ``draw(catalog)`` returns.

    Parameters
    ----------
    doc : str
        The script's docstring (its first line is the ``--help`` description).
    argv : list of str or None
        Command-line arguments (``None``: ``sys.argv``).
    name : str
        Figure name: the files written are ``<out>/<name>.png`` and ``.pdf``.
    draw : callable
        ``draw(catalog_dir) -> matplotlib.figure.Figure``.

    Returns
    -------
    int
        Exit status 0.
    """
    args = paths.parse_args(doc, argv)
    paths.setup()
    paths.save(draw(args.catalog), args.out, name)
    return 0


def run_solver_figure(doc: str, argv, name: str, draw) -> int:
    """Run one DEM-vs-solver figure script: as :func:`run_figure`, with ``draw(solutions, dem)``
    (see :func:`paths.solver_inputs`); skipped (no file, exit status 0) while the catalog has no
    solver entry.

    Parameters
    ----------
    doc, argv, name
        As for :func:`run_figure`.
    draw : callable
        ``draw(solutions, dem) -> matplotlib.figure.Figure``; ``solutions`` maps
        ``(variant, tan theta)`` to the solver Dataset, ``dem`` is the chute fields or ``None``.

    Returns
    -------
    int
        Exit status 0.
    """
    args = paths.parse_args(doc, argv)
    got = paths.solver_inputs(args.catalog, name)
    if got is None:
        return paths.skip(name, "the catalog has no solver entry yet")
    paths.setup()
    paths.save(draw(*got), args.out, name)
    return 0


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
    paths.missing_note(fig, (prefix + ", ".join(missing)) if missing else otherwise)


# ---------------------------------------------------------------------------------------------
# planar-flow figures (3-9)


def calibrated_points(root, name: str):
    """The calibration and the planar points derived with its exponents.

    Parameters
    ----------
    root : path
        Catalog folder.
    name : str
        Figure name, for the messages on stderr.

    Returns
    -------
    pts : xarray.Dataset or None
        See :func:`paths.planar_points`.
    cal : xarray.Dataset or None
        See :func:`paths.calibration`.
    origin : str
        Where the calibration comes from (or why there is none).
    """
    cal, origin = paths.calibration(root, name)
    return paths.planar_points(root, cal), cal, origin


def calibration_settings(cal) -> dict:
    """The calibration's settings (its ``settings`` attribute), ``{}`` without a calibration."""
    raw = cal.attrs.get("settings") if cal is not None else None
    return json.loads(raw) if raw else {}


def scatter_panel(ax, pts, y: str, title: str, ylabel: str | None = None, x: str = "I",
                  geometries=GEOMETRIES) -> bool:
    """One scatter panel of a planar figure: ``pts[y]`` against ``pts[x]``, a colour per
    geometry, or a note when the catalog has no planar points.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    pts : xarray.Dataset or None
        Planar points (:func:`paths.planar_points`).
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
        paths.note(ax, "no planar DEM fields in the catalog")
        return False
    paths.scatter_by_geometry(ax, pts, x, y, geometries=geometries)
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
        Calibration (:func:`paths.calibration`).
    k : {"f1", "f2", "f3"}
        The master curve.
    """
    I = paths.i_grid(pts)
    symbol = f"$f_{k[1:]}$"
    ax.plot(I, getattr(PAPER, k)(I), "k--", label=f"{symbol}, Kim & Kamrin 2023")
    ours = paths.curve(cal, k)
    if ours is not None:
        ax.plot(I, ours(I), color="k", lw=1.0, label=paths.fit_label(cal, symbol))


def legends(points_ax, curves_ax, points_loc: str, curves_loc: str) -> None:
    """The geometry legend on ``points_ax`` and the curve legend on ``curves_ax``.

    Parameters
    ----------
    points_ax, curves_ax : matplotlib.axes.Axes
    points_loc, curves_loc : str
        Their ``loc``.
    """
    points_ax.legend(loc=points_loc, markerscale=2)
    paths.legend_lines(curves_ax, loc=curves_loc)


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
    missing = paths.planar_figure_missing(pts)
    paths.missing_note(fig, "; ".join(t for t in (missing, f"calibration: {origin}") if t))


# ---------------------------------------------------------------------------------------------
# DEM-vs-solver figures (11-14, S1)


def dem_for_solver(dem, angle: float, sol):
    """DEM chute fields at ``angle`` on the solver's domain (:func:`paths.dem_on_solver_domain`),
    or on y >= 0 without a solver entry (``sol`` is ``None``); ``None`` when the catalog has no
    DEM fields at that angle."""
    d = paths.dem_angle(dem, angle)
    if d is None:
        return None
    return paths.dem_on_solver_domain(d, sol) if sol is not None else d.sel(y=slice(0, None))


def pair_figure(sols: dict, dem, angle: float, nrows: int, figsize):
    """A figure of ``nrows`` x 2 panels, DEM (left) against the second-order solver (right) at
    ``angle``, and the two datasets on the solver's domain.

    Parameters
    ----------
    sols : dict
        Solver entries by ``(variant, tan theta)`` (:func:`paths.solver_entries`).
    dem : xarray.Dataset or None
        DEM chute fields (:func:`paths.chute`).
    angle : float
        tan theta.
    nrows : int
        Number of rows (one per field).
    figsize : tuple of float
        Figure size in inches.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of matplotlib.axes.Axes, shape (nrows, 2)
    pair : tuple or None
        ``(dem, solution)``; ``None`` when the catalog lacks either, in which case every panel
        is blanked and the first says what is missing.
    """
    s = sols.get(("second_order", angle))
    d = dem_for_solver(dem, angle, s)
    fig, axes = plt.subplots(nrows, 2, figsize=figsize, squeeze=False)
    if s is not None and d is not None:
        return fig, axes, (d, s)
    what = [w for w, x in (("DEM fields", d), ("solver entry", s)) if x is None]
    for ax in axes.flat:
        ax.set_axis_off()
    paths.note(axes[0, 0], f"no {' or '.join(what)} at " + paths.angle_text(angle))
    return fig, axes, None


def dem_solver_row(fig, axes_row, name: str, parts, title: str, colour_label: str) -> None:
    """One row of a DEM (left) against solver (right) figure: two (y, z) fields on one
    symmetric colour scale up to the larger 98th percentile of |value|, and its colour bar.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    axes_row : array of two matplotlib.axes.Axes
    name : str
        Field name, for the note of a side that lacks it.
    parts : sequence of two xarray.DataArray or None
        The DEM and the solver field on (y, z); ``None`` where that side lacks the field.
    title : str
        Panel title before ``", DEM"`` / ``", second-order solver"``.
    colour_label : str
        Colour-bar label.
    """
    finite = [paths.robust_limit(p.values) for p in parts if p is not None]
    vmax = max([v for v in finite if np.isfinite(v)] or [1.0]) or 1.0
    norm = TwoSlopeNorm(0.0, -vmax, vmax)
    m = None
    for ax, p, who in zip(axes_row, parts, ("DEM", "second-order solver")):
        ax.set_title(f"{title}, {who}", loc="left", fontsize=6)
        ax.set(xlabel=paths.LABEL_Y, ylabel=paths.LABEL_Z)
        if p is None:
            paths.note(ax, f"{name} not in the {who} data")
            continue
        m = paths.mesh(ax, p, norm=norm)
        ax.set_aspect("equal")
    if m is not None:
        fig.colorbar(m, ax=axes_row, shrink=0.8, extend="both", label=colour_label)
