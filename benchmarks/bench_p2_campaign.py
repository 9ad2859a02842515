"""Core-hours against error of the Theta exponents p1, p2 as the planar campaign grew (issue #21).

The catalog's planar runs in the order they were made (:func:`granflow.workflow.planar_campaign`:
the first ``granflow run`` session of each file's history; core-hours = wall time times MPI
ranks times threads over 3600 s), the panel fit of Fig. 5C refitted on the first ``k`` runs for
every ``k`` (:func:`granflow.calibrate.campaign.exponent_against_campaign`, on the calibration's
points: the cuts and derived fields of :func:`granflow.calibrate.pipeline.derived_fields` at the
default settings), for p2 (of mu2) and p1 (of mu1).  Per exponent and per error (least squares
and bootstrap over runs): ``SE = A C^(-1/2)`` and the free log-log slope over the rows where
every panel the campaign fills is filled, and the held-back check: the law fitted on the campaign
without its last :data:`HELD_BACK` of core-hours predicts the whole campaign's error, within
:data:`TOLERANCE` or not (:func:`granflow.calibrate.campaign.campaign_summary`); then the
core-hours the law asks for :data:`TARGETS`.  Writes ``granflow/data/exponent_scaling.json``, what
``granflow plan --target p2_se<VALUE>`` reads.

The same runs in other orders (the index's alphabetical order and :data:`N_ORDERS` random ones)
tell how much the verdict owes to the order the campaign took.

Run: ``python -m benchmarks p2_campaign`` (about a minute; reads only the catalog).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from granflow import catalog
from granflow.calibrate import apply_cuts
from granflow.calibrate.campaign import campaign_summary, exponent_against_campaign
from granflow.calibrate.pipeline import CalibrationSettings, derived_fields
from granflow.io import write_text
from granflow.planner import EXPONENT_MEASUREMENTS, EXPONENTS
from granflow.workflow import planar_campaign, pool_catalog_planar

#: Share of the campaign's core-hours held back from the law's fit, and the check's tolerance.
HELD_BACK, TOLERANCE = 0.25, 1.5
#: Held-back shares reported beside :data:`HELD_BACK` (not stored for the planner).
OTHER_HELD_BACK = (0.5,)
#: Target errors of an exponent for the core-hours column.
TARGETS = (0.04, 0.02)
#: Bootstrap replicates over runs at every k.
N_BOOT = 1000
#: Random orders of the same runs in the order study (least-squares errors only), their seed.
N_ORDERS, ORDER_SEED = 100, 1


def _measure():
    settings = CalibrationSettings()
    t0 = time.perf_counter()
    pts = derived_fields(apply_cuts(pool_catalog_planar(), settings.shear_resolution),
                         settings).load()
    campaign = planar_campaign()
    runs = [name for name, _, _ in campaign]
    hours = {name: h for name, _, h in campaign}
    t1 = time.perf_counter()
    fits = {p: exponent_against_campaign(pts, runs, hours, mu, settings.I_star,
                                         settings.panel_half_width, N_BOOT, settings.seed)
            for p, mu in EXPONENTS.items()}
    t2 = time.perf_counter()
    orders = {p: _orders(pts, runs, hours, mu, settings) for p, mu in EXPONENTS.items()}
    seconds = (t1 - t0, t2 - t1, time.perf_counter() - t2)
    return campaign, fits, orders, seconds


def _orders(pts, runs, hours, mu, settings) -> dict:
    """The least-squares law and held-back check of the same runs in the index's alphabetical
    order and in :data:`N_ORDERS` random orders: how much the chronological verdict owes to
    the order the campaign happened to take."""
    def law(order):
        fit = exponent_against_campaign(pts, order, hours, mu, settings.I_star,
                                        settings.panel_half_width, n_boot=0)
        return campaign_summary(fit, HELD_BACK, TOLERANCE)["ols"]

    rng = np.random.default_rng(ORDER_SEED)
    random = [law(list(rng.permutation(runs))) for _ in range(N_ORDERS)]
    checked = [r["held_back"] for r in random if "ratio" in r["held_back"]]
    slopes = [r["free_slope"] for r in random if np.isfinite(r["free_slope"])]
    return {"alphabetical": law(sorted(runs)), "orders": N_ORDERS, "checked": len(checked),
            "passed": sum(h["ok"] for h in checked),
            "flat_would_pass": sum(h["span"] ** -0.5 >= 1.0 / TOLERANCE for h in checked),
            "free_slope_percentiles": dict(zip(("10", "50", "90"),
                                               np.percentile(slopes, [10, 50, 90]).tolist()))}


def _record(fit, summary, orders) -> dict:
    steps = [{"runs": int(fit.k[i]), "run": str(fit.run[i].values),
              "core_hours": float(fit.core_hours[i]), "filled": int(fit.filled[i]),
              "se": float(fit.p_se[i]), "boot_se": float(fit.p_boot_se[i])}
             for i in range(fit.sizes["runs"])]
    return {"mu": fit.attrs["mu"], **summary, "held_back_fraction": HELD_BACK,
            "tolerance": TOLERANCE, "I_star": fit.I_star.values.tolist(),
            "count": fit["count"].isel(runs=-1).values.tolist(), "steps": steps,
            "other_orders": orders}


def _write(records: dict) -> None:
    write_text(EXPONENT_MEASUREMENTS, json.dumps(
        {"written_by": "python -m benchmarks p2_campaign",
         "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
         "order": "the catalog's planar runs by the first `granflow run` session of their "
                  "history", "core_hours": "wall_time_s x mpi_ranks x omp_threads / 3600",
         "inputs": {name: e.sha256 for name, e in catalog.planar_entries().items()},
         "exponents": records}, indent=1) + "\n")


def _num(x, fmt=".3g") -> str:
    return format(x, fmt) if np.isfinite(x) else "-"


def _campaign_table(campaign, fits) -> list[str]:
    head = ("| k | run added (started) | core-hours | points per panel | filled | "
            "p2 | OLS SE | boot SE | p1 | OLS SE | boot SE |")
    rows = [head, "|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    p2, p1 = fits["p2"], fits["p1"]
    for i, (name, started, _) in enumerate(campaign):
        count = "/".join(str(int(c)) for c in p2["count"][i].values)
        cells = [_num(float(f[v][i])) for f in (p2, p1) for v in ("p", "p_se", "p_boot_se")]
        rows.append(f"| {i + 1} | {name} ({started[:16]}) | {float(p2.core_hours[i]):.3g} | "
                    f"{count} | {int(p2.filled[i])} | " + " | ".join(cells) + " |")
    return rows


def _summary_table(summaries) -> list[str]:
    head = ("| exponent | error | final SE | A (SE h^1/2) | free slope | worst row off law | "
            "held back: predicted / measured | within 1.5x | "
            + " | ".join(f"core-hours for SE {t}" for t in TARGETS) + " |")
    rows = [head, "|---|---|---:|---:|---:|---:|---|---|" + "---:|" * len(TARGETS)]
    for p, s in summaries.items():
        for key, label in (("ols", "OLS"), ("boot", "bootstrap")):
            e, h = s[key], s[key]["held_back"]
            need = " | ".join(f"{(e['amplitude'] / t) ** 2:.3g}" for t in TARGETS)
            check = (f"{h['predicted']:.3g} / {h['measured']:.3g} = {h['ratio']:.2f}"
                     if "ratio" in h else f"not possible: {h['reason']}")
            rows.append(f"| {p} | {label} | {e['se']:.3g} | {e['amplitude']:.3g} | "
                        f"{e['free_slope']:.2f} | {e['worst']:.2f}x | {check} | "
                        f"{'yes' if h['ok'] else 'no'} | {need} |")
    return rows


def _held_note(s: dict, fraction: float) -> str:
    """The held-back check of one summary as a sentence: what it rests on and what a flat
    error would score."""
    h = s["ols"]["held_back"]
    if "ratio" not in h:
        return f"with the last {fraction:.0%} of core-hours held back: {h['reason']}"
    ratios = ", ".join(f"{label} {s[key]['held_back']['ratio']:.2f}"
                       for key, label in (("ols", "OLS"), ("boot", "bootstrap")))
    return (f"with the last {fraction:.0%} of core-hours held back, the first {h['runs_held']} "
            f"runs ({h['core_hours_held']:.3g} core-hours) predict the whole campaign, "
            f"{h['span']:.2f}x the core-hours: predicted / measured {ratios}; an error that did "
            f"not fall at all would score {h['span'] ** -0.5:.2f}")


def run() -> str:
    campaign, fits, orders, seconds = _measure()
    summaries = {p: campaign_summary(fit, HELD_BACK, TOLERANCE) for p, fit in fits.items()}
    _write({p: _record(fits[p], s, orders[p]) for p, s in summaries.items()})
    notes = []
    for p, fit in fits.items():
        s = summaries[p]
        notes.append(f"{p}: fit over runs {s['fit_from_runs']}-{s['runs']} "
                     f"({s['fit_from_core_hours']:.3g}-{s['core_hours']:.3g} core-hours, where "
                     f"the {s['filled']} panels the campaign fills are filled); "
                     + _held_note(s, HELD_BACK))
        notes += [f"{p}: " + _held_note(campaign_summary(fit, frac, TOLERANCE), frac)
                  for frac in OTHER_HELD_BACK]
        o, alpha = orders[p], orders[p]["alphabetical"]
        h = alpha["held_back"]
        notes.append(f"{p} in other orders of the same runs (OLS): in the index's alphabetical "
                     f"order free slope {alpha['free_slope']:.2f}, held back "
                     + (f"{h['ratio']:.2f} ({'within' if h['ok'] else 'outside'} "
                        f"{TOLERANCE}x)" if "ratio" in h else f"not possible ({h['reason']})")
                     + f"; in {o['orders']} random orders the check was possible in "
                     f"{o['checked']}, within {TOLERANCE}x in {o['passed']}, and an error that "
                     f"did not fall at all would have passed in {o['flat_would_pass']}; free "
                     "slope 10/50/90 % "
                     + "/".join(f"{v:.2f}" for v in o["free_slope_percentiles"].values()))
    no_points = [name for i, (name, _, _) in enumerate(campaign)
                 if int(fits["p2"]["count"][i].sum())
                 == (int(fits["p2"]["count"][i - 1].sum()) if i else 0)]
    notes.append(f"{len(no_points)} of the {len(campaign)} runs add no p2 panel point (they "
                 f"cost core-hours and leave the fit as it was): {', '.join(no_points)}")
    notes.append(f"pooling and cuts {seconds[0]:.1f} s, {2 * len(campaign)} refits with "
                 f"{N_BOOT} bootstrap replicates each {seconds[1]:.1f} s, the order study "
                 f"{seconds[2]:.1f} s (load average at the "
                 f"end {os.getloadavg()[0]:.1f}); measurements written to "
                 f"`granflow/data/{EXPONENT_MEASUREMENTS.name}`")
    return (
        "## p2_campaign: the Theta exponents' errors against the campaign's core-hours\n\n"
        "The catalog's planar runs in the order they were made (the first `granflow run` "
        "session of each file's history; the entries' `git_commit`, the coarse-graining's, "
        "does not order them: several share one, some are not in the repository's history), core-hours = "
        "`wall_time_s` x MPI ranks x threads / 3600 (sessions lost to kills not counted).  "
        "After each run the panel fit of Fig. 5C (I* = 3e-4 ... 4.8e-3, half-width 0.1, a "
        "panel enters with 3 points) is refitted on the runs so far: p2 (mu2) and p1 (mu1) with "
        f"the OLS error and the bootstrap over runs ({N_BOOT} replicates).  Points per panel "
        "are mu2's.\n\n" + "\n".join(_campaign_table(campaign, fits)) + "\n\n"
        "SE = A C^-1/2 fitted (slope fixed, least squares in log SE) over the rows where every "
        "panel the campaign fills is filled; free slope of log SE against log C over the same "
        f"rows; held back: the law fitted without the last {HELD_BACK:.0%} of core-hours "
        f"predicts the whole campaign's error (within {TOLERANCE}x or not); core-hours the law "
        "asks for a target SE with more runs of the same mix, (A / SE)^2 (the whole campaign, "
        "the catalog's included).\n\n" + "\n".join(_summary_table(summaries)) + "\n\n"
        + "\n".join(f"- {n}" for n in notes) + "\n")
