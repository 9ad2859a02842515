"""The panel exponent of Eqs. 16-17 as a campaign of runs grows (issue #21).

A campaign adds runs one at a time; the panel fit (:func:`granflow.calibrate.exponents.
panel_exponent`) of the first ``k`` runs tells what the exponent and its errors were after
``k`` runs and the core-hours they cost.  The error does not fall smoothly: a panel of Figure 5C
enters the fit only once it holds three points, so the error drops in steps as panels fill.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.calibrate.exponents import PANEL_I_STAR, panel_exponent


def core_hours(wall_time_s: float, mpi_ranks: int = 1, omp_threads: int = 1) -> float:
    """Core-hours of one run: its wall time times the cores it held (MPI ranks times OpenMP
    threads per rank), over 3600 s.

    Raises
    ------
    ValueError
        For a wall time that is not finite and positive or fewer than one rank or thread.
    """
    if not (np.isfinite(wall_time_s) and wall_time_s > 0):
        raise ValueError(f"wall time must be finite and positive, got {wall_time_s!r} s")
    if mpi_ranks < 1 or omp_threads < 1:
        raise ValueError(f"need at least one MPI rank and one thread, got {mpi_ranks} ranks "
                         f"and {omp_threads} threads")
    return wall_time_s * mpi_ranks * omp_threads / 3600.0


def exponent_against_campaign(pts: xr.Dataset, runs: Sequence[str],
                              hours: Mapping[str, float], mu: str, I_star=PANEL_I_STAR,
                              width: float = 0.1, n_boot: int = 1000, seed: int = 0
                              ) -> xr.Dataset:
    """Refit the panel exponent of ``mu`` on the first ``k`` of ``runs`` for every ``k``.

    Parameters
    ----------
    pts : xarray.Dataset
        Points along ``point`` with ``run``, ``I``, ``Theta`` and ``mu`` (as
        :func:`panel_exponent` takes them).
    runs : sequence of str
        Every run of the campaign in the order it was made, runs without a point in ``pts``
        included (they cost core-hours and add no point).
    hours : mapping of str to float
        Core-hours of each run (:func:`core_hours`).
    mu : str
        ``"mu1"`` (p1) or ``"mu2"`` (p2).
    I_star, width : sequence of float, float
        The panels, as in :func:`panel_exponent`.
    n_boot, seed : int
        Bootstrap replicates over runs at each ``k``, each ``k`` from a generator seeded
        with ``seed`` (so a longer campaign leaves the earlier rows unchanged).

    Returns
    -------
    xarray.Dataset
        Along ``runs`` (coordinate ``k``, the runs taken): ``run`` (the run added),
        ``core_hours`` (cumulative), ``count`` (points per panel, along ``I_star``),
        ``filled`` (panels with three points or more, those in the fit), ``p``, ``p_se``
        (ordinary least squares) and, with ``n_boot``, ``p_boot_se`` (bootstrap over runs);
        NaN with no filled panel.

    Raises
    ------
    ValueError
        For a run listed twice, a run of ``pts`` not in ``runs``, or a run without finite,
        positive core-hours (naming it).
    """
    runs = [str(r) for r in runs]
    twice = sorted({r for r in runs if runs.count(r) > 1})
    if twice:
        raise ValueError(f"runs listed more than once: {twice}")
    point_run = pts["run"].values.astype(str)
    unlisted = sorted(set(point_run) - set(runs))
    if unlisted:
        raise ValueError(f"runs with points but not in the campaign's order: {unlisted}")
    for r in runs:
        h = hours.get(r, np.nan)
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"run {r!r}: core-hours {h!r} are not finite and positive")
    fits = []
    for k in range(1, len(runs) + 1):
        sub = pts.isel(point=np.flatnonzero(np.isin(point_run, runs[:k])))
        fit = panel_exponent(sub, mu, I_star, width, n_boot=n_boot,
                             rng=np.random.default_rng(seed), require_all=False)
        fits.append(fit[["p", "p_se", "p_count"] + (["p_boot_se"] if n_boot else [])])
    out = xr.concat(fits, dim="runs").rename(p_count="count")
    one = {"units": "1"}
    return out.assign(
        run=("runs", np.array(runs, dtype=object), {"long_name": "run added at this step"}),
        core_hours=("runs", np.cumsum([hours[r] for r in runs]),
                    {"long_name": "core-hours of the runs taken (wall time times cores)",
                     "units": "h"}),
        filled=("runs", (out["count"] >= 3).sum("I_star").values.astype(int),
                {"long_name": "panels with three points or more (those in the fit)", **one}),
    ).assign_coords(k=("runs", np.arange(1, len(runs) + 1),
                       {"long_name": "runs taken", **one})).assign_attrs(
        mu=mu, n_boot=n_boot, seed=seed)


def se_law(hours, se) -> dict:
    """Fit ``SE = A C^(-1/2)`` (slope fixed, least squares in ``log SE``) and the free log-log
    slope to rows of core-hours ``C`` and standard error ``SE``.

    Returns
    -------
    dict
        ``amplitude`` (A, in SE times h^1/2), ``free_slope`` (NaN with one distinct ``C``) and
        ``worst`` (the largest factor by which a row is off the fixed-slope law).

    Raises
    ------
    ValueError
        Without a row, or with a core-hours or error that is not finite and positive.
    """
    hours, se = np.asarray(hours, dtype=float), np.asarray(se, dtype=float)
    if hours.size == 0 or hours.shape != se.shape:
        raise ValueError(f"need rows of core-hours and errors of one length, got {hours.size} "
                         f"and {se.size}")
    if not (np.all(np.isfinite(hours) & (hours > 0)) and np.all(np.isfinite(se) & (se > 0))):
        raise ValueError("core-hours and errors must be finite and positive to fit "
                         f"SE = A C^-1/2, got C = {hours.tolist()}, SE = {se.tolist()}")
    log_a = np.log(se) + 0.5 * np.log(hours)
    slope = (np.polyfit(np.log(hours), np.log(se), 1)[0] if np.unique(hours).size > 1
             else np.nan)
    return {"amplitude": float(np.exp(log_a.mean())), "free_slope": float(slope),
            "worst": float(np.exp(np.abs(log_a - log_a.mean()).max()))}


def held_back_check(hours, se, first: int = 0, fraction: float = 0.25,
                    tolerance: float = 1.5) -> dict:
    """Predict the last row's error from the campaign without its last runs.

    The rows ``first`` onwards whose cumulative core-hours are at most ``(1 - fraction) C_N``,
    ``C_N`` the last row's, are fitted with ``SE = A C^(-1/2)`` (:func:`se_law`);
    ``A C_N^(-1/2)`` is the prediction, within ``tolerance`` of the last row's measured error
    or not.

    Returns
    -------
    dict
        ``runs_held`` (rows kept), ``core_hours_held`` (their last row's), ``amplitude``,
        ``predicted``, ``measured``, ``ratio`` (predicted over measured), ``span`` (``C_N`` over
        ``core_hours_held``: the factor the prediction extrapolates by) and ``ok``.

    Raises
    ------
    ValueError
        For ``fraction`` outside (0, 1), ``tolerance < 1``, or no row from ``first`` left.
    """
    hours, se = np.asarray(hours, dtype=float), np.asarray(se, dtype=float)
    if not 0 < fraction < 1:
        raise ValueError(f"held-back fraction must lie in (0, 1), got {fraction}")
    if tolerance < 1:
        raise ValueError(f"tolerance is a factor of at least 1, got {tolerance}")
    kept = np.flatnonzero(hours[: hours.size - 1] <= (1.0 - fraction) * hours[-1])
    kept = kept[kept >= first]
    if kept.size == 0:
        raise ValueError(f"none of rows {first + 1}-{hours.size} (counting from 1) lies within "
                         f"the first {1 - fraction:.0%} of the {hours[-1]:.4g} core-hours: "
                         "nothing to predict from")
    law = se_law(hours[kept], se[kept])
    predicted = law["amplitude"] / np.sqrt(hours[-1])
    ratio = float(predicted / se[-1])
    return {"runs_held": int(kept[-1] + 1), "core_hours_held": float(hours[kept[-1]]),
            "amplitude": law["amplitude"], "predicted": float(predicted),
            "measured": float(se[-1]), "ratio": ratio,
            "span": float(hours[-1] / hours[kept[-1]]),
            "ok": bool(1.0 / tolerance <= ratio <= tolerance)}


def campaign_summary(out: xr.Dataset, fraction: float = 0.25, tolerance: float = 1.5) -> dict:
    """The law and its held-back check for both errors of :func:`exponent_against_campaign`.

    The fit covers the rows where every panel that the whole campaign fills is filled (the
    steps as panels fill are not the law's business); the held-back check predicts from those
    of them within the first ``1 - fraction`` of the core-hours.

    Returns
    -------
    dict
        ``runs``, ``core_hours`` (the whole campaign's), ``filled``, ``fit_from_runs`` and
        ``fit_from_core_hours`` (the first row of the fit), ``p`` and, under ``ols`` and
        ``boot`` (with bootstrap errors), the final ``se``, :func:`se_law`'s results and under
        ``held_back`` :func:`held_back_check`'s (or ``ok`` False and the ``reason`` where the
        panels fill too late to hold anything back).

    Raises
    ------
    ValueError
        When the campaign fills no panel (naming the exponent's mu).
    """
    filled = out["filled"].values
    if filled[-1] == 0:
        raise ValueError(f"{out.attrs.get('mu', 'the')} campaign fills no panel: no exponent")
    first = int(np.argmax(filled == filled[-1]))
    hours = out["core_hours"].values
    summary = {"runs": int(out.sizes["runs"]), "core_hours": float(hours[-1]),
               "filled": int(filled[-1]), "fit_from_runs": first + 1,
               "fit_from_core_hours": float(hours[first]), "p": float(out["p"][-1])}
    for key, var in (("ols", "p_se"), ("boot", "p_boot_se")):
        if var not in out:
            continue
        se = out[var].values
        try:
            held = held_back_check(hours, se, first, fraction, tolerance)
        except ValueError as exc:  # the panels fill too late: the check is not possible
            held = {"ok": False, "reason": str(exc)}
        summary[key] = {"se": float(se[-1]), **se_law(hours[first:], se[first:]),
                        "held_back": held}
    return summary
