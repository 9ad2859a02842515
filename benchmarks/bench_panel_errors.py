"""Run time against error of the calibrated quantities: the p2 panels' means of mu1 and mu2.

:func:`granflow.convergence.panel_error_against_time` on every planar trajectory under ``runs/``
(or the folder ``GRANFLOW_RUNS`` names) with valid points in a panel of Fig. 5C: per panel the
points it holds, the whole window's mean and standard error of mu1 and mu2, the free log-log
slope of the error against averaging time, whether the ``t^-1/2`` law holds, and the core-hours
that law asks for a target error of the panel mean (:data:`TARGET_SE`, the whole window's
core-hours times ``(SE / target)^2``, where the law holds).

Run: ``python -m benchmarks panel_errors`` (seconds per run).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from granflow.coarse.files import open_trajectory
from granflow.convergence import PANEL_QUANTITIES, panel_error_against_time
from granflow.scenes.planar import GEOMETRIES

ROOT = Path(__file__).resolve().parent.parent
RUNS = Path(os.environ.get("GRANFLOW_RUNS", ROOT / "runs"))
#: Target standard error of a panel mean, for the core-hours column.
TARGET_SE = 0.005


def _planar_runs() -> list[Path]:
    return sorted(p for p in RUNS.glob("*.traj.nc") if p.name.startswith(tuple(GEOMETRIES)))


def _rows(label: str, out) -> list[str]:
    rows = []
    hours = float(out.core_hours[-1])
    for k, centre in enumerate(out.I_star.values):
        if int(out.n_points[k]) == 0:
            continue
        cells = []
        for q in PANEL_QUANTITIES:
            d = out.sel(quantity=q).isel(I_star=k)
            se = float(d.se[-1])
            ok = bool(d.se_fit_ok)
            need = hours * (se / TARGET_SE) ** 2 if ok else np.nan
            flag = "" if bool(d.se_resolved[-1]) else " (unresolved)"
            cells.append(f"{float(d['mean'][-1]):.4f} ± {se:.2g}{flag} | "
                         f"{float(d.se_fit_exponent):.2f} | {'yes' if ok else 'no'} | "
                         + (f"{need:.3g}" if np.isfinite(need) else "-"))
        rows.append(f"| {label} | {centre:g} | {int(out.n_points[k])} | " + " | ".join(cells)
                    + " |")
    return rows


def run() -> str:
    rows, notes = [], []
    for path in _planar_runs():
        label = path.name.split(".traj")[0]
        traj = open_trajectory(path)
        t0 = time.perf_counter()
        try:
            out = panel_error_against_time(traj)
        except ValueError as exc:
            notes.append(f"{label}: {exc}")
            continue
        notes.append(f"{label}: window {float(out.averaging_time[-1]):.0f} time units, "
                     f"{float(out.core_hours[-1]):.3g} core-hours, measured in "
                     f"{time.perf_counter() - t0:.1f} s")
        rows += _rows(label, out)
    head = ("| run | I* | points | mu1 ± SE | mu1 slope | law holds | core-hours for SE "
            f"{TARGET_SE} | mu2 ± SE | mu2 slope | law holds | core-hours for SE {TARGET_SE} |")
    table = [head, "|---|---:|---:|---|---:|---|---:|---|---:|---|---:|"] + rows
    return (
        "## panel_errors: the p2 panels' mu1 and mu2 against averaging time\n\n"
        "Per planar trajectory in `runs/` and per panel 0.9 I* < I < 1.1 I* of Fig. 5C holding "
        "valid points of its whole-window average: the panel mean of mu1 and mu2 (Eq. 15, per "
        "block of the block-mean stresses, 32 blocks) with the autocorrelation-time standard "
        "error over the whole window; the free slope of log SE against log t over the windows "
        "1/8, 1/4, 1/2, 1; whether SE = A t^-1/2 holds (every window resolved, none off by more "
        "than 1.5x); where it holds, the core-hours for a panel-mean error of "
        f"{TARGET_SE} on one core at the run's recorded throughput.  The panel mean of one run "
        "is one of the points the panel regression's intercept and slope rest on; p2 itself "
        "needs several runs per panel, so its error against time is not measured here.\n\n"
        + ("\n".join(table) if rows else "No planar trajectory with points in a panel.")
        + "\n\n" + "\n".join(f"- {n}" for n in notes) + "\n")
