"""Run time against error: the DEM stage's standard errors against averaging time, core-hours
and frame interval, and the coarse-graining grid spacing against quadrature error and cost.

1. :func:`granflow.convergence.error_against_time` on the stored quick-scale trajectories under
   ``runs/`` (planar geometries, then the chute): the standard error of v_x, P, mu and Theta at
   five points spread in log I over windows of 1/8 ... 1 of the run's window, the fitted
   ``SE = A (t / t_ref)^-1/2`` and where it fails, every 2nd and 4th frame at the full window,
   and a held-back check: the law fitted on the first half predicts the full window's error.
   The measurements are written to ``granflow/data/error_scaling.json`` (what ``granflow plan``
   reads) and the plot to ``benchmarks/convergence.png``.
2. Grid spacing: the integral over the planes of the coarse-grained contact stress against the
   particle sum (equal to LAMMPS's virial to 1e-6, ``tests/test_coarse_lammps.py``) and LAMMPS's
   own global virial, on two frames of a real run, and the cost of coarse-graining the run at
   that spacing.

Run: ``python -m benchmarks convergence`` (about a minute; the trajectories must be in
``runs/`` or in the folder the environment variable ``GRANFLOW_RUNS`` names).
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.coarse import PlaneGrid, coarse_grain, coarse_grain_average
from granflow.coarse.files import open_trajectory
from granflow.convergence import QUANTITIES, error_against_time, fit_inverse_sqrt
from granflow.planner import MEASUREMENTS, measurement_record

ROOT = Path(__file__).resolve().parent.parent
#: Where the trajectories are: ``runs/``, or the folder ``GRANFLOW_RUNS`` names.
RUNS = Path(os.environ.get("GRANFLOW_RUNS", ROOT / "runs"))
PLOT = Path(__file__).resolve().parent / "convergence.png"
#: The runs measured, planar geometries first, then the chute angles.
LABELS = ("simple_shear_V0.2", "simple_shear_V2.5", "simple_shear_V6.0", "concave_G0.020",
          "shear_gravity_V1.0_seed2", "tilted_chute_P6_seed2", "vertical_chute_P9_seed2",
          "inclined_chute_t0.47_seed2", "inclined_chute_t0.50_seed2",
          "inclined_chute_t0.55_seed2", "inclined_chute_t0.60_seed2")
#: The run of the grid-spacing study and its spacings (d).
SPACING_RUN = "simple_shear_V2.5"
SPACINGS = (0.5, 0.25, 0.1, 0.05, 0.025, 0.01)
COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")


def _measure(labels) -> tuple[dict, list]:
    results, records = {}, []
    for label in labels:
        path = RUNS / f"{label}.traj.nc"
        if not path.exists():
            continue
        traj = open_trajectory(path)
        t0 = time.perf_counter()
        out = error_against_time(traj)
        out.attrs["seconds"] = time.perf_counter() - t0
        results[label] = out
        records.append(measurement_record(label, out, traj.attrs))
        traj.close()
    return results, records


def _fmt(x, digits=2):
    return "-" if not np.isfinite(x) else f"{x:.{digits}g}"


def _summary_table(results: dict) -> str:
    rows = ["| run | window (time units) | frames | core-hours of the window | "
            + " | ".join(f"{q}: law holds / free slope / every 4th frame" for q in QUANTITIES)
            + " |", "|---|---:|---:|---:|" + "---|" * len(QUANTITIES)]
    for label, out in results.items():
        full = out.isel(window=-1)
        cells = []
        for q in QUANTITIES:
            r = out.sel(quantity=q)
            ok = int(r.se_fit_ok.sum())
            cells.append(f"{ok}/{r.sizes['point']} / {_fmt(float(r.se_fit_exponent.median()))}"
                         f" / {_fmt(float(r.stride_ratio.sel(stride=4).median()))}x")
        rows.append(f"| {label} | {float(full.averaging_time):.0f} | {int(full.n_frames)} | "
                    f"{_fmt(float(full.core_hours), 3)} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _point_table(results: dict) -> str:
    rows = ["| run | point | I | " + " | ".join(f"{q} SE (t_ref)" for q in QUANTITIES)
            + " |", "|---|---|---:|" + "---:|" * len(QUANTITIES)]
    for label, out in results.items():
        full = out.isel(window=-1)
        for k in range(out.sizes["point"]):
            where = (f"y={float(out.y[k]):g}, z={float(out.z[k]):g}" if "y" in out.coords
                     else f"z={float(out.z[k]):g}")
            cells = []
            for q in QUANTITIES:
                se = float(full.se.sel(quantity=q)[k])
                flag = "" if bool(out.se_fit_ok.sel(quantity=q)[k]) else " (x)"
                cells.append(f"{_fmt(se)}{flag}")
            rows.append(f"| {label} | {where} | {_fmt(float(out.I[k]))} | " + " | ".join(cells)
                        + " |")
    return "\n".join(rows)


def _held_back(results: dict) -> tuple[str, dict]:
    """The law fitted on the windows up to half the run predicts the whole window's error."""
    by_flag = {True: [], False: []}
    for out in results.values():
        t = out.averaging_time.values
        half = fit_inverse_sqrt(t[:-1], out.se.values[..., :-1], out.se_resolved.values[..., :-1])
        predicted = half["amplitude"] * math.sqrt(t[-2] / t[-1])
        measured = out.se.values[..., -1]
        usable = out.se_resolved.values[..., -1] & np.isfinite(predicted)
        for ok in (True, False):
            sel = usable & (half["ok"] == ok)
            by_flag[ok].extend((predicted[sel] / measured[sel]).tolist())
    rows = ["| law on the first half | series | within 1.5x | median ratio | range |",
            "|---|---:|---:|---:|---|"]
    stats = {}
    for ok, label in ((True, "holds"), (False, "flagged")):
        r = np.array(by_flag[ok])
        if r.size == 0:
            rows.append(f"| {label} | 0 | - | - | - |")
            continue
        within = float(np.mean((r >= 1 / 1.5) & (r <= 1.5)))
        stats[label] = within
        rows.append(f"| {label} | {r.size} | {within:.0%} | {np.median(r):.2f} | "
                    f"{r.min():.2f} - {r.max():.2f} |")
    return "\n".join(rows), stats


def _reading(results: dict) -> str:
    """The law's score per quantity over all runs, and the frame-interval ratios."""
    parts = []
    for q in QUANTITIES:
        ok = sum(int(out.se_fit_ok.sel(quantity=q).sum()) for out in results.values())
        n = sum(out.sizes["point"] for out in results.values())
        ratio = np.concatenate([out.stride_ratio.sel(quantity=q, stride=4).values
                                for out in results.values()])
        ratio = ratio[np.isfinite(ratio)]
        parts.append(f"{q}: the law holds at {ok} of {n} points, every 4th frame "
                     f"{np.median(ratio):.2f}x (median; {np.mean(ratio < 1.41):.0%} of points "
                     f"below 1.41x)")
    return "; ".join(parts) + "."


def _plot(results: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    colours = dict(zip(QUANTITIES, ("C0", "C1", "C2", "C3")))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for out in results.values():
        x = out.averaging_time.values / out.averaging_time.values[-1]
        for q in QUANTITIES:
            r = out.sel(quantity=q)
            for k in range(out.sizes["point"]):
                y = r.se.values[k] / r.se.values[k, -1]
                ok = bool(r.se_fit_ok[k])
                axes[0 if ok else 1].loglog(x, y, "-o", ms=2, lw=0.7, alpha=0.6,
                                            color=colours[q])
    ref = np.array([1 / 8, 1.0])
    for ax, title in zip(axes, ("law holds", "law flagged (unresolved or > 1.5x off)")):
        ax.loglog(ref, ref**-0.5, "k--", lw=1.5, label="(t / t_ref)^-1/2")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("averaging time / whole window")
        ax.set_xticks([1 / 8, 1 / 4, 1 / 2, 1], ["1/8", "1/4", "1/2", "1"])
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    axes[0].set_ylabel("SE / SE(whole window)")
    for q, c in colours.items():
        axes[0].plot([], [], color=c, label=q)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    tmp = PLOT.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    tmp.replace(PLOT)


def _write_measurements(records: list) -> None:
    text = json.dumps({"written_by": "python -m benchmarks convergence",
                       "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                       "runs": records}, indent=1)
    MEASUREMENTS.parent.mkdir(exist_ok=True)
    tmp = MEASUREMENTS.with_suffix(".tmp")
    tmp.write_text(text + "\n")
    tmp.replace(MEASUREMENTS)


def _spacing_study() -> str:
    path = RUNS / f"{SPACING_RUN}.traj.nc"
    if not path.exists():
        return f"(no `runs/{SPACING_RUN}.traj.nc` here: spacing study skipped)\n"
    traj = open_trajectory(path)
    two = open_trajectory(path, fields="sigma").isel(frame=slice(0, 2)).load()
    volume = 4.0 / 3.0 * math.pi * two.radius.values.astype(float) ** 3
    exact = np.array([two[f"stress_{c}"].values.astype(float) @ volume for c in COMPONENTS])
    with xr.open_dataset(path) as whole:
        virial = np.array([whole[f"virial_{c}"].values[:2] for c in COMPONENTS])
    scale = np.abs(exact[:3]).max()
    area = float(two.attrs["Lx"]) * float(two.attrs["Ly"])
    zmax = float(two.z.max()) + 1.0
    rows = ["| spacing (d) | planes | max error vs particle sum | max error vs LAMMPS virial | "
            "coarse-grain the run (s) |", "|---:|---:|---:|---:|---:|"]
    for dz in SPACINGS:
        grid = PlaneGrid.spanning(-1.0, zmax, dz)
        f = coarse_grain(two, grid, fields="sigma")
        total = np.array([f[f"sigma_c_{c}"].sum("z").values * dz * area for c in COMPONENTS])
        err_sum = np.abs(total - exact).max() / scale
        err_virial = np.abs(total - virial).max() / scale
        run_grid = PlaneGrid.spanning(0.0, float(json.loads(traj.attrs["box"])["zhi"]), dz)
        coarse_grain_average(traj, run_grid)  # warm: compile, page cache
        t0 = time.perf_counter()
        coarse_grain_average(traj, run_grid)
        seconds = time.perf_counter() - t0
        rows.append(f"| {dz:g} | {grid.nz} | {err_sum:.1e} | {err_virial:.1e} | "
                    f"{seconds:.2f} |")
    traj.close()
    return ("Integral over the planes of the contact stress, `sum_k sigma_c(z_k) dz L_x L_y`, "
            f"against the particle sum `sum_i s_i V_i` and LAMMPS's global virial (largest "
            f"difference over the six components and two frames, over the largest diagonal "
            f"component) on `{SPACING_RUN}` ({two.sizes['particle']} particles); cost: "
            f"coarse-graining its {traj.sizes['frame']} frames, all fields, time average with "
            "errors, planes over the box at that spacing (second of two calls).\n\n"
            + "\n".join(rows) + "\n")


def run() -> str:
    load = os.getloadavg()
    results, records = _measure(LABELS)
    if not results:
        return ("## convergence: run time against error\n\n(no trajectories under `runs/`: "
                "nothing measured)\n")
    _write_measurements(records)
    _plot(results)
    held, _ = _held_back(results)
    spacing = _spacing_study()
    seconds = sum(out.attrs["seconds"] for out in results.values())
    return f"""## convergence: run time against error (DEM averaging, coarse-graining grid)

Load average at the start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores
(a LAMMPS run shares them).  `granflow.convergence.error_against_time` on each stored run
({seconds:.0f} s for all): five points spread in log I over the valid points with
1e-4 <= I <= 1, the honest standard error (`granflow.stats`, 32 blocks) of v_x, P,
mu = |sigma_xz|/P and Theta over the first 1/8, 1/4, 1/2 and all of the window, and the law
SE = A (t / t_ref)^-1/2 fitted with its exponent fixed.  The law holds at a point when every
window's error is resolved and none is off the fit by more than 1.5x.  Every 4th frame: the
error at the whole window from every 4th frame over that from every frame (2x if frames are
independent, 1x if four neighbouring frames carry the same information).  Chute runs are not
mirrored here (the catalog's chute errors, mirrored, are smaller).  Core-hours of the window:
its steps times atoms over the run's recorded atom-steps per CPU second (`shear_gravity_V1.0_seed2`
predates that record: its wall-clock rate per rank).

{_summary_table(results)}

Over all runs, {_reading(results)}  A ratio above 2x means neighbouring frames are
anticorrelated (every frame averages out an oscillation that every 4th frame aliases; its cause
is not investigated here); below 1.41x, frames closer than 4 intervals are correlated enough
that fewer frames would cost less I/O at about the same error.

Per point, the whole window's error; (x): the law fails there.

{_point_table(results)}

![standard error against averaging time](convergence.png)

Held back: the law fitted on the windows up to half of each run predicts the whole window's
error (ratio predicted / measured), per series (quantity x point) whose whole-window error is
resolved, split by whether the law held on the first half.  `granflow plan` rests on the same
extrapolation from the measurements (`granflow/data/error_scaling.json`).

{held}

Each whole-window error carries a statistical error of its own (about 19 % with 32 block
means, `granflow.stats`), so a ratio of two of them scatters by about 25 % even where the law
is exact: a factor 1.5 is then about 1.6 standard deviations (89 % of a normal sample).  A
median below 1 means the errors fall slower than t^-1/2 beyond the half window, correlation
longer than the blocks: there the planner's times are too short.

### Coarse-graining grid spacing against quadrature error and cost

{spacing}"""
