"""Generate ``REPORT.md``: our results beside the paper's, from the catalog alone.

Sections: what the catalog holds (and lacks); p1, p2 with errors against the paper's 1/6 and
0.154 +- 0.014; f1, f2, f3 against the paper's over the I range of our data (largest relative
difference); how much Eq. 16's Theta scaling collapses mu1; the sigma_yy/sigma_zz range for
I < 0.1; the sign of N2; the standard errors against seed-to-seed scatter; mu1, mu2 and Theta
of runs in two box sizes at matching I, and their standard errors against the box area; whether
the contact stress is symmetric within its errors; per chute angle the creeping zone's decay
length and the flowing layer's thickness; per angle the solver's
DEM-vs-solver errors (v_x, transverse velocity, pressure relative to the bottom pressure, vortex
centre distance) and wall time; each variant's transverse-velocity error; the master curves
fitted with free exponents beside the fixed ones; per angle and field the solver minus DEM in
units of the DEM's standard error, where the DEM resolves the field and where it is
noise-dominated; the pressure metric and the normal stresses against raw and Gaussian-smoothed
DEM; the extremum of the streamfunction of the transverse mass flux per grid (the finer grids
from ``<out>/grid_study.json`` of :mod:`grid_study`, where it is there and current); the
free-surface bulge against the DEM's (:mod:`report_free_surface`, from the catalog's
free-surface entries and the tables of ``analysis/free_surface_chute.py`` and
``analysis/free_surface_ingredients.py`` in ``<out>``, where they are there and current); Theta
and phi predicted by the energy closure of issue #18 (:mod:`report_theta_closure`: the planar
table from ``<out>/theta_closure.json``, the chute table from the Theta-closure solver
entries, the tolerance on Theta from ``<out>/theta_sensitivity.json``).  Every
number is read or computed from the catalog (the solver's metrics are its entries'
``dem_metrics``); the paper's numbers are its published fits and its p2 estimate.  No
timestamps, so the file is reproducible.

Command: ``python report.py --out out [--catalog DIR]``.  Cost: about 1.5 cpu-minutes; a catalog
with planar fields but no calibration entry is an error (exit 2) that names the command making
one.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import data
import grid_study
import numpy as np
import paths
from report_free_surface import entry_rows, free_surface_section
from report_theta_closure import theta_closure_section

from granflow.calibrate import CHUTES, comparison_table
from granflow.calibrate.compare import PAPER_P2_PANEL
from granflow.io import replaced_atomically
from granflow.rheology.parameters import PAPER
from granflow.scenes.planar import GEOMETRIES
from granflow.solver.variants import GRANULAR_VARIANTS

NAME = "REPORT"
#: p2 counts as not determined where our error exceeds the paper's by more than this factor.
UNDETERMINED_FACTOR = 3.0
#: Fields of the seed-to-seed check of the standard errors.
SCATTER_FIELDS = ("phi", "v_x", "v_y", "v_z", "P", "sigma_xz", "sigma_xx", "sigma_zz", "T",
                  "Theta", "I")
#: Fields compared in units of the DEM's standard error: those the solver computes.
COMPARED_FIELDS = ("v_x", "v_y", "v_z", "P", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy",
                   "sigma_xz", "sigma_yz", "I")
SOURCE_TITLES = {"calibration": "f1, f2, f3 of granflow's own calibration (the result)",
                 "paper": "f1, f2, f3 of the paper (the reference)"}


def fmt(x, spec=".4g") -> str:
    return "n/a" if x is None or not np.isfinite(x) else format(float(x), spec)


def fmt_power(x) -> str:
    """``x`` to two figures as mantissa and power of ten: ``13170 -> "1.3e4"``."""
    if x is None or not np.isfinite(x) or x == 0:
        return fmt(x)
    mantissa, exponent = f"{float(x):.1e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def catalog_section(root) -> list[str]:
    from granflow import catalog

    idx = catalog.load_index(root)
    kinds = {}
    for e in idx.values():
        kinds.setdefault(e.kind, []).append(e)
    lines = ["## Catalog", ""]
    if not idx:
        return lines + [f"The catalog at `{root}` is empty.", ""]
    lines += ["| kind | entries |", "|---|---|"]
    for k in ("dem_fields", "dem_snapshot", "calibration", "solver"):
        names = sorted(e.name for e in kinds.get(k, []))
        lines.append(f"| {k} | {len(names)}: {', '.join(names) if names else '-'} |")
    planar = {e.geometry for e in kinds.get("dem_fields", []) if e.geometry in GEOMETRIES
              and not e.excluded}
    angles = sorted({round(float(e.params.get("tan_theta")), 2) for e in kinds.get("dem_fields", [])
                     if e.geometry == "inclined_chute" and "tan_theta" in e.params
                     and not e.excluded})
    lines += ["", "Planar geometries without fields: "
              + (", ".join(g for g in GEOMETRIES if g not in planar) or "none") + ".",
              "Chute angles with fields: " + (", ".join(f"{a:.2f}" for a in angles) or "none")
              + "; missing: " + (", ".join(f"{a:.2f}" for a in data.PAPER_ANGLES if a not in angles)
                                 or "none") + ".", ""]
    excluded = sorted((e.name, e.excluded) for e in idx.values() if e.excluded)
    if excluded:
        lines += [("Excluded entries (`granflow catalog exclude`): kept with their files, in no "
                   "view, so neither calibrated, solved nor plotted:"), "",
                  "| entry | reason |", "|---|---|"]
        lines += [f"| {name} | {reason} |" for name, reason in excluded] + [""]
    steady = [e.name for e in kinds.get("dem_fields", []) if not e.summary.get("steady_state_reached", True)]
    if steady:
        lines += ["Runs whose log says steady state was not reached: " + ", ".join(sorted(steady)) + ".", ""]
    return lines


def exponent_lines(cal) -> list[str]:
    lines = ["| exponent | granflow (OLS se; bootstrap over runs) | Kim & Kamrin 2023 |", "|---|---|---|"]
    for k, ref in ((1, f"{PAPER.p1:.4g} (1/6, used)"),
                   (2, f"{PAPER_P2_PANEL[0]} ± {PAPER_P2_PANEL[1]} (panel); 1/6 used")):
        for method in ("panel", "global"):
            n = f"p{k}_{method}"
            if n not in cal:
                continue
            v, se = float(cal[n]), float(cal[f"{n}_se"])
            b = float(cal[f"{n}_boot_se"]) if f"{n}_boot_se" in cal else np.nan
            lines.append(f"| p{k}, {method} | {fmt(v)} ± {fmt(se, '.2g')}; ± {fmt(b, '.2g')} | {ref} |")
    for k in (1, 2):
        if f"p{k}_panel_count" in cal:
            counts = ", ".join(f"I* = {s:g}: {int(c)}" for s, c in
                               zip(cal["I_star"].values, cal[f"p{k}_panel_count"].values))
            lines += ["", f"Points in the p{k} panels (a panel enters with 3 or more): {counts}."]
    if "p2_panel" in cal and np.isfinite(float(cal["p2_panel"])):
        v, se = float(cal["p2_panel"]), float(cal["p2_panel_se"])
        b = float(cal["p2_panel_boot_se"]) if "p2_panel_boot_se" in cal else np.nan
        ours = max(se, b) if np.isfinite(b) else se
        err = np.hypot(ours, PAPER_P2_PANEL[1])
        if ours > UNDETERMINED_FACTOR * PAPER_P2_PANEL[1]:
            lines += ["", (f"p2 is not determined by these data: the panel fit's error "
                      f"({fmt(ours, '.2g')}, the larger of OLS and bootstrap) is more than "
                      f"{UNDETERMINED_FACTOR:g} times the paper's ({PAPER_P2_PANEL[1]}).")]
        else:
            lines += ["", (f"p2 (panel) differs from the paper's {PAPER_P2_PANEL[0]} by "
                      f"{fmt(v - PAPER_P2_PANEL[0], '+.3g')}, "
                      f"{fmt(abs(v - PAPER_P2_PANEL[0]) / err, '.2g')} combined standard errors "
                      "(ours: the larger of OLS and bootstrap).")]
    elif "p2_panel" in cal:
        lines += ["", "p2 (panel) is not determined: no I* panel holds 3 points yet."]
    return lines


def cut_lines(cal) -> list[str]:
    """How many points the calibration kept, and how many only the shear-resolution cut removed."""
    if "run_points_shear_unresolved" not in cal:
        return []
    removed = cal["run_points_shear_unresolved"].to_series()
    settings = json.loads(cal.attrs.get("settings", "{}"))
    by_run = ", ".join(f"{run} {n}" for run, n in removed[removed > 0].items()) or "none"
    return [(f"Points kept by the cuts: {int(cal['run_points_used'].sum())} of "
             f"{int(cal['run_points'].sum())} profile points. Beside the paper's cuts (total "
             "local shear >= 1, 3 d from the walls), a point needs its mean shear rate resolved, "
             f"|L_xz| >= {settings.get('shear_resolution', np.nan):g} standard errors: where the "
             "mean shear vanishes (a chute's plug) gdot and I measure the noise of the averaged "
             "velocity's gradient, and a long window lets such points pass the total-shear cut. "
             f"That cut alone removed {int(removed.sum())} points ({by_run})."), ""]


def collapse_lines(cal) -> list[str]:
    """Eq. 16's Theta scaling: scatter of log mu1 and log mu1 Theta^p1 about their I-bin means."""
    if "mu1_collapse_ratio" not in cal:
        return []
    v = {k: (float(cal[f"mu1_collapse_{k}"]), float(cal[f"mu1_collapse_{k}_se"]))
         for k in ("scatter_raw", "scatter_scaled", "ratio")}
    p1 = float(cal["p1"]) if "p1" in cal else np.nan
    return [(f"Collapse of mu1 (Fig. 4): the rms of log mu1 about its means in bins of I is "
             f"{fmt(v['scatter_raw'][0], '.3g')} ± {fmt(v['scatter_raw'][1], '.2g')}; of log "
             f"mu1 Theta^{fmt(p1, '.3g')} {fmt(v['scatter_scaled'][0], '.3g')} ± "
             f"{fmt(v['scatter_scaled'][1], '.2g')}: the scaling leaves "
             f"{fmt(100 * v['ratio'][0], '.3g')} ± {fmt(100 * v['ratio'][1], '.2g')} % of the "
             f"scatter ({int(cal['mu1_collapse_points'])} points; errors: bootstrap over runs)."), ""]


def steadiness_section(root) -> list[str]:
    """Per run, the drift between the two halves of the averaging window (``window_drift``)."""
    rows = []
    for name, e in data.entries(root, "dem_fields").items():
        drift = json.loads(data.open_file(root, name).attrs.get("window_drift", "{}"))
        cells = []
        for field in ("v_x", "P"):
            d = drift.get(field)
            cells.append("n/a | n/a | n/a" if d is None else
                         f"{fmt(d['rms_z'], '.3g')} | {fmt(100 * d['fraction_beyond_3se'], '.2g')} | "
                         f"{fmt(100 * d['relative_change'], '.2g')}")
        rows.append(f"| {name}{' (excluded)' if e.excluded else ''} | " + " | ".join(cells)
                    + " |")
    lines = ["## Steadiness over the averaging window (DEM)", ""]
    return lines + [
        ("First against second half of each run's frames, where both halves pass the cuts: "
         "z = difference / combined standard error (rms about 1 and few points beyond 3 for a "
         "steady flow); largest change relative to the field's largest magnitude."), "",
        "| run | v_x rms z | v_x % beyond 3 SE | v_x max change (%) | P rms z | P % beyond 3 SE "
        "| P max change (%) |", "|---|---|---|---|---|---|---|"] + rows + [""]


def _realisation_groups(root) -> list[list[str]]:
    """DEM-fields entries that differ only in their seed (two or more), with honest errors."""
    groups: dict = {}
    for name, e in data.entries(root, "dem_fields").items():
        if not data.autocorrelation_errors(root, name):
            continue
        key = (e.geometry, e.scale, tuple(sorted((k, float(v)) for k, v in e.params.items()
                                                 if k != "seed")))
        groups.setdefault(key, []).append(name)
    return [sorted(g) for _, g in sorted(groups.items()) if len(g) > 1]


def seed_scatter_section(root) -> list[str]:
    """Seed-to-seed differences over their combined standard error, per pair of realisations."""
    from itertools import combinations

    from granflow.seed_scatter import seed_scatter

    lines = ["## Standard errors against seed-to-seed scatter (DEM)", "",
             ("Pairs of runs that differ only in their seed, both with the autocorrelation-time "
              "errors (granflow.stats): rms of z = difference / combined standard error over "
              "the points both runs keep (`valid`); 1 for honest errors, above 1 errors too "
              "small (or a slow mode the window does not resolve), below 1 too large (upper "
              "bounds where frame averages anticorrelate).  Neighbouring points are "
              "correlated, so an rms of n points scatters by more than 1/sqrt(2n)."), ""]
    rows = []
    index = data.catalog.load_index(root)
    mark = {n: " (excluded)" if e.excluded else "" for n, e in index.items()}
    for group in _realisation_groups(root):
        for a, b in combinations(group, 2):
            got = seed_scatter(data.open_file(root, a), data.open_file(root, b), SCATTER_FIELDS)
            cells = " | ".join(fmt(float(r), ".2f") for r in got["rms_z"].values)
            rows.append(f"| {a}{mark[a]} / {b}{mark[b]} | {int(got['n_points'].max())} | "
                        f"{cells} |")
    if not rows:
        return lines + ["No pair of realisations with autocorrelation-time errors yet.", ""]
    return lines + ["| pair | points | " + " | ".join(SCATTER_FIELDS) + " |",
                    "|---|---|" + "---|" * len(SCATTER_FIELDS)] + rows + [""]


def _box_groups(root, pts) -> list[tuple[str, dict]]:
    """``(title, {run: (Lx, Ly)})`` of each set of planar runs with points in ``pts`` that
    differ only in seed and box and fill more than one box."""
    from granflow.calibrate.box_size import run_box

    have = set(pts["run"].values.astype(str))
    groups: dict = {}
    for name, e in data.entries(root, "dem_fields").items():
        if name not in have:
            continue
        driving = tuple(sorted((k, float(v)) for k, v in e.params.items()
                               if k not in ("seed", "Lx", "Ly")))
        groups.setdefault((e.geometry, e.scale, driving), {})[name] = run_box(
            e.scene, e.scale, e.params)
    return [(f"{geo} ({scale} scale, " + ", ".join(f"{k} {v:g}" for k, v in driving
                                                   if k in ("V_wall", "P_wall", "G_concave"))
             + ")", boxes)
            for (geo, scale, driving), boxes in sorted(groups.items())
            if len(set(boxes.values())) > 1]


def _z(a, a_se, b, b_se):
    return (b - a) / np.sqrt(a_se**2 + b_se**2)


def box_size_section(root, pts) -> list[str]:
    """mu1, mu2 and Theta at matching I in two boxes, beside the seed-to-seed spread."""
    from granflow.calibrate.box_size import BOX_VARIABLES, box_comparison, box_label

    lines = ["## Box size (DEM)", "",
             ("Runs that differ only in their periodic box (and seed), binned in I (5 bins per "
              "decade; bins where both boxes hold at least 3 points after the calibration's "
              "cuts): bin means with the points' standard error of the mean, which ignores the "
              "correlation of neighbouring points and so is a lower bound; z = (large - small) "
              "/ combined error.  The yardstick is the same z between two seeds in one box: "
              "a box effect is one whose |z| clearly exceeds the seeds'."), ""]
    groups = _box_groups(root, pts) if pts is not None else []
    if not groups:
        return lines + ["No planar run in a second box yet.", ""]
    edges = 10.0 ** np.arange(-5.0, 0.6, 0.2)
    for title, boxes in groups:
        areas = sorted(set(boxes.values()), key=np.prod)[:2]
        small, large = (box_label(*b) for b in areas)
        labels = {r: box_label(*b) for r, b in boxes.items()}
        got = box_comparison(pts, labels, edges)
        runs = {b: sorted(r for r, box in labels.items() if box == b) for b in (small, large)}
        lines += [f"### {title}: {small} ({', '.join(runs[small])}) against {large} "
                  f"({', '.join(runs[large])})", "",
                  "| I | points | " + " | ".join(f"{v} {small} | {v} {large} | z"
                                                  for v in BOX_VARIABLES) + " |",
                  "|---|---|" + "---|---|---|" * len(BOX_VARIABLES)]
        a, b = got.sel(box=small), got.sel(box=large)
        n_a, n_b = a[f"{BOX_VARIABLES[0]}_count"].values, b[f"{BOX_VARIABLES[0]}_count"].values
        both = (n_a >= 3) & (n_b >= 3)
        zs = {v: [] for v in BOX_VARIABLES}
        for k in np.flatnonzero(both):
            cells = []
            for v in BOX_VARIABLES:
                z = float(_z(a[v][k], a[f"{v}_se"][k], b[v][k], b[f"{v}_se"][k]))
                zs[v].append(z)
                cells += [f"{fmt(float(a[v][k]), '.4g')} +- {fmt(float(a[f'{v}_se'][k]), '.2g')}",
                          f"{fmt(float(b[v][k]), '.4g')} +- {fmt(float(b[f'{v}_se'][k]), '.2g')}",
                          fmt(z, ".1f")]
            lines.append(f"| {float(got['I_bin'][k]):.2g} | {n_a[k]} / {n_b[k]} | "
                         + " | ".join(cells) + " |")
        if not both.any():
            lines.append("| (no bin with 3 points in both boxes) |")
        lines += [""] + _seed_yardstick(got, runs[small], zs)
        lines += _area_lines(root, runs[small], runs[large][0],
                             float(np.prod(areas[1]) / np.prod(areas[0])))
    return lines


def _area_lines(root, small_runs, large_run, area_ratio) -> list[str]:
    """The standard errors of the large box's run over those of each small-box run with the
    autocorrelation-time errors and the same window (:func:`granflow.convergence.error_against_area`)."""
    from granflow.convergence import AREA_FIELDS, error_against_area

    large = data.open_file(root, large_run)
    rows = []
    for name in small_runs:
        if not data.autocorrelation_errors(root, name):
            continue
        try:
            got = error_against_area(data.open_file(root, name), large, area_ratio)
        except ValueError:  # another averaging window: no like-for-like comparison
            continue
        cells = [f"{fmt(float(got['se_ratio_median'].sel(field=f)), '.2f')} "
                 f"[{fmt(float(got['se_ratio_q25'].sel(field=f)), '.2f')}, "
                 f"{fmt(float(got['se_ratio_q75'].sel(field=f)), '.2f')}] "
                 f"({int(got['points'].sel(field=f))})" for f in AREA_FIELDS]
        rows.append(f"| {large_run} / {name} | " + " | ".join(cells) + " |")
    if not rows:
        return []
    return [(f"Standard errors against box area (same window, errors resolved in both runs): "
             f"median [quartiles] (heights) of SE_large / SE_small, against the area^-1/2 law's "
             f"{area_ratio**-0.5:.3f}; the planner (`granflow plan`) assumes that law for a "
             f"box other than its basis run's."), "",
            "| runs | " + " | ".join(AREA_FIELDS) + " |", "|---|" + "---|" * len(AREA_FIELDS),
            *rows, ""]


def _seed_yardstick(got, seeds, box_z) -> list[str]:
    """rms z between boxes beside rms z between the first two seeds of the small box."""
    from granflow.calibrate.box_size import BOX_VARIABLES

    cells = []
    for v in BOX_VARIABLES:
        text = f"{v}: between boxes rms z {fmt(float(np.sqrt(np.mean(np.square(box_z[v])))), '.2g')}" \
            if box_z[v] else f"{v}: no common bin"
        if len(seeds) >= 2:
            r1, r2 = got.sel(run=seeds[0]), got.sel(run=seeds[1])
            ok = (r1[f"run_{v}_count"].values >= 3) & (r2[f"run_{v}_count"].values >= 3)
            z = _z(r1[f"run_{v}"].values, r1[f"run_{v}_se"].values,
                   r2[f"run_{v}"].values, r2[f"run_{v}_se"].values)[ok]
            text += (f", between the seeds {seeds[0]} and {seeds[1]} rms z "
                     f"{fmt(float(np.sqrt(np.mean(z**2))), '.2g')} over {int(ok.sum())} bins"
                     if ok.any() else ", no bin common to two seeds")
        cells.append(text)
    return ["; ".join(cells) + ".", ""]


def symmetry_section(root) -> list[str]:
    """The antisymmetric part of the contact stress against its standard error, per run."""
    from granflow.coarse.averaging import antisymmetry_summary

    rows = []
    for name in data.entries(root, "dem_fields"):
        ds = data.open_file(root, name)
        summary = antisymmetry_summary(ds) if "sigma_a_xz" in ds else {}
        for comp, s in summary.items():
            rows.append(f"| {name} | {comp} | {s['points']} | {fmt(s['rms_z'], '.3g')} | "
                        f"{fmt(100 * s['fraction_beyond_3se'], '.2g')} | "
                        f"{fmt(s['max_over_P'], '.2g')} |")
    lines = ["## Stress symmetry (DEM)", ""]
    if not rows:
        return lines + ["No run in the catalog extracted particle torques.", ""]
    return lines + [
        ("Antisymmetric part (sigma_ab - sigma_ba)/2 of the contact stress, from the particle "
         "torques, over the points the cuts keep: z = value / standard error."), "",
        "| run | component | points | rms z | % beyond 3 SE | max abs value / P |",
        "|---|---|---|---|---|---|"] + rows + [""]


def chute_section(root) -> list[str]:
    """Per angle, the creeping zone's decay length and the flowing layer's thickness at y = 0,
    and how well the secondary flow is resolved."""
    from granflow import profiles

    ds, _ = data.chute(root)
    lines = ["## Chute profiles (centre plane, DEM)", ""]
    if ds is None:
        return lines + ["No chute fields in the catalog.", ""]
    lines += [("Creeping zone: fit of log v_x = a + z / l over the resolved points (v_x > 3 "
               "standard errors) below the flowing layer and beyond 3 d of the base; flowing "
               "layer: depth below the free surface (phi > 0.3) where v_x falls to 10 % of its "
               "largest value; secondary flow: the largest transverse speed |(v_y, v_z)| where "
               "phi > 0.3 beyond 3 d of the base, over its standard error, and where it is."), "",
              ("| tan theta | decay length l (d) | fit R^2 | fit z range (d) | flowing layer (d) | "
               "free surface z (d) | largest v_x (sqrt(G d)) | largest transverse speed / SE "
               "(y, z) |"), "|---|---|---|---|---|---|---|---|"]
    thickness = []
    for a in ds["angle"].values:
        d = ds.sel(angle=a).load()
        fit, layer = profiles.creep_decay_length(d), profiles.flowing_layer_thickness(d)
        vortex = profiles.secondary_flow_resolution(d)
        thickness.append(layer["thickness"])
        lines.append(f"| {float(a):.2f} | {fmt(fit['length'], '.3g')} ± "
                     f"{fmt(fit['length_se'], '.2g')} | {fmt(fit['r2'], '.3f')} | "
                     f"{fmt(fit['z_range'][0], '.3g')}-{fmt(fit['z_range'][1], '.3g')} | "
                     f"{fmt(layer['thickness'], '.3g')} | {fmt(layer['surface_z'], '.3g')} | "
                     f"{fmt(layer['v_max'], '.3g')} | {fmt(vortex['speed'], '.3g')} / "
                     f"{fmt(vortex['speed_se'], '.2g')} = {fmt(vortex['snr'], '.3g')} "
                     f"({fmt(vortex['y'], '.3g')}, {fmt(vortex['z'], '.3g')}) |")
    if len(thickness) > 1 and not np.all(np.isfinite(thickness)):
        lines += ["", "The flowing layer is not measured at every angle."]
    elif len(thickness) > 1:
        grows = bool(np.all(np.diff(thickness) > 0))
        lines += ["", "The flowing layer " + ("thickens" if grows else "does not thicken")
                  + " monotonically with the angle."]
    return lines + [""]


def curve_lines(cal, pts) -> list[str]:
    lines = ["| master curve | I range of our points | largest relative difference, ours vs paper | at I |",
             "|---|---|---|---|"]
    for k, f_paper in (("f1", PAPER.f1), ("f2", PAPER.f2), ("f3", PAPER.f3)):
        ours = data.curve(cal, k)
        if ours is None:
            lines.append(f"| {k} | - | not in the calibration | |")
            continue
        sub = pts
        if k == "f3":
            sub = pts.isel(point=np.flatnonzero(~pts["geometry"].isin(list(CHUTES)).values))
        if sub.sizes["point"] == 0:
            lines.append(f"| {k} | no points | | |")
            continue
        I = data.i_grid(sub, 400)
        rel = np.abs(ours(I) / f_paper(I) - 1.0)
        j = int(np.nanargmax(rel))
        lines.append(f"| {k} | {I.min():.3g} – {I.max():.3g} | {100 * rel[j]:.3g} % | {I[j]:.3g} |")
    return lines


#: Bootstrap replicates of the free fits (each a nonlinear fit: a few seconds in all).
FREE_FIT_BOOT = 30
#: Inertial numbers at which the master curves are compared as values.
CURVE_VALUES_AT = (1e-3, 1e-2, 1e-1)


def free_fit_cases(cal, pts):
    """``(label, curve, subset, fixed p, free-fit Dataset, p fitted)`` per free fit: f1 and f2
    with p free and with p held at the calibration's, f3 (no Theta); each on the calibration's
    points (f3: without the geometries it leaves out), bins and seed, started from its fixed
    exponents (:func:`granflow.calibrate.free.free_fit`); and the bins' edges."""
    from granflow.calibrate.free import free_fit
    from granflow.calibrate.master import log_bins

    settings = data.calibration_settings(cal)
    edges = log_bins(pts["I"].values, settings.get("bins_per_decade", 5))
    rng = np.random.default_rng(settings.get("seed", 0))
    kept = pts.isel(point=np.flatnonzero(~pts["geometry"].isin(
        list(settings.get("f3_excluded", CHUTES))).values))
    cases = []
    for k, sub in (("f1", pts), ("f2", pts), ("f3", kept)):
        p = float(cal[f"p{k[1]}"]) if k != "f3" else None
        exps = cal[f"{k}_exponent"].values
        for fit_p in ((True, False) if p is not None else (False,)):
            label = k + (", p free" if fit_p else f", p = {p:.3g}" if p is not None else "")
            cases.append((label, k, sub, p, free_fit(sub, f"mu{k[1]}", exps, edges, p,
                                                     FREE_FIT_BOOT, rng, k, fit_p), fit_p))
    return cases, edges


def free_fit_lines(cal, pts) -> list[str]:
    """The master curves with every exponent free beside the fixed-exponent fit the solver uses
    and the paper's."""
    from granflow.calibrate.free import weighted_rms
    from granflow.rheology.parameters import PowerSum

    if pts is None or not all(f"f{k}_coefficient" in cal for k in (1, 2, 3)):
        return []
    papers = {"f1": PAPER.f1, "f2": PAPER.f2, "f3": PAPER.f3}
    lines = ["### Master curves with free exponents", "",
             ("The calibration entry fits f1, f2, f3 with the paper's exponents of I and f1, f2 "
              "at the paper's p1 = p2 = 1/6 (the solver uses these).  Here the same points, bins "
              "and weights fit mu1 = Theta^-p1 f1(I), mu2 = Theta^-p2 f2(I) and mu3 = f3(I) with "
              "the exponents of I free (the same number of terms), with p free and with p held "
              "at 1/6 (`granflow.calibrate.free.free_fit`, least squares in mu, bin-weighted; "
              f"errors: bootstrap over runs, {FREE_FIT_BOOT} replicates).  Terms whose exponents "
              "meet within their errors trade off, so their coefficients alone mean little; "
              "with p free, f1 and f2 also change by Theta^(p - 1/6), so the curves compare "
              "directly with the paper's only at p = 1/6.  Curves compared over the I range of "
              "the points each fit used; rms residuals of mu, bin-weighted as fitted."), "",
             "| fit | Theta exponent p | exponents of I (fixed: the paper's) | coefficients "
             "| largest rel. difference from the paper (at I) | rms residual of mu |",
             "|---|---|---|---|---|---|"]
    cases, edges = free_fit_cases(cal, pts)
    values = []
    for k in ("f1", "f2", "f3"):
        p = float(cal[f"p{k[1]}"]) if k != "f3" else None
        mine = [c for c in cases if c[1] == k]
        sub = mine[0][2]
        I = data.i_grid(sub, 400)
        fixed = data.curve(cal, k)
        rel, at = _largest_difference(fixed, papers[k], I)
        lines.append(f"| {k}, fixed exponents (used) | {fmt(p, '.3g') if p is not None else '-'} "
                     f"| {', '.join(f'{e:g}' for e in fixed.exponents)} | "
                     f"{', '.join(fmt(c, '.3g') for c in fixed.coefficients)} | "
                     f"{fmt(100 * rel, '.3g')} % ({fmt(at, '.2g')}) | "
                     f"{fmt(weighted_rms(sub, f'mu{k[1]}', fixed, edges, p), '.3g')} |")
        columns = [[f"{float(fixed(Iv)):.4g}" for Iv in CURVE_VALUES_AT]]
        for label, _, _, _, free, fit_p in mine:
            e, c = free[f"{k}_free_exponent"].values, free[f"{k}_free_coefficient"].values
            curve = PowerSum(tuple(c), tuple(e))
            rel, at = _largest_difference(curve, papers[k], I)
            p_text = ("-" if p is None else fmt(p, ".3g") if not fit_p else
                      f"{fmt(float(free[f'{k}_free_p']), '.3g')} ± "
                      f"{fmt(float(free[f'{k}_free_p_se']), '.2g')}")
            se_e = free[f"{k}_free_exponent_se"].values
            lines.append(f"| {label}, free exponents | {p_text} | "
                         + ", ".join(f"{fmt(a, '.3g')} ± {fmt(b, '.2g')}" for a, b in zip(e, se_e))
                         + f" | {', '.join(fmt(a, '.3g') for a in c)} | "
                         f"{fmt(100 * rel, '.3g')} % ({fmt(at, '.2g')}) | "
                         f"{fmt(float(free[f'{k}_free_rms_residual']), '.3g')} |")
            spread = _curve_spread(free, k)
            columns.append([f"{fmt(float(curve(Iv)), '.4g')} ± {fmt(sd, '.2g')}"
                            for Iv, sd in zip(CURVE_VALUES_AT, spread)])
        columns += [["-"] * len(CURVE_VALUES_AT)] * (3 - len(columns))
        for j, Iv in enumerate(CURVE_VALUES_AT):
            values.append(f"| {k}(I = {Iv:g}) | " + " | ".join(col[j] for col in columns)
                          + f" | {float(papers[k](Iv)):.4g} |")
    lines += ["", "Values (free fits: ± bootstrap over runs):", "",
              "| master curve | fixed exponents (used) | free exponents, p free (f3: no p) "
              "| free exponents, p = 1/6 | Kim & Kamrin 2023 |", "|---|---|---|---|---|"] + values
    return lines + [""]


def _curve_spread(free, k: str) -> np.ndarray:
    """The bootstrap spread of a free fit's curve at :data:`CURVE_VALUES_AT`."""
    reps = np.array([[np.sum(c * Iv**e) for Iv in CURVE_VALUES_AT] for c, e in
                     zip(free[f"{k}_free_coefficient_boot"].values,
                         free[f"{k}_free_exponent_boot"].values)])
    return (np.nanstd(reps, axis=0, ddof=1) if len(reps) > 1
            else np.full(len(CURVE_VALUES_AT), np.nan))


def _largest_difference(f, ref, I) -> tuple[float, float]:
    """The largest relative difference of ``f`` from ``ref`` over ``I``, and where it is."""
    rel = np.abs(f(I) / ref(I) - 1.0)
    j = int(np.nanargmax(rel))
    return float(rel[j]), float(I[j])


def stress_lines(pts) -> list[str]:
    low = pts.isel(point=np.flatnonzero((pts["I"] < 0.1).values))
    lines = []
    r = low["sigma_yy_over_sigma_zz"].values
    r = r[np.isfinite(r)]
    if r.size:
        q5, q95 = np.percentile(r, [5, 95])
        lines.append(f"- sigma_yy/sigma_zz for I < 0.1 ({r.size} points): {r.min():.3f} to {r.max():.3f} "
                     f"(5–95 %: {q5:.3f} to {q95:.3f}); the paper reports 0.85 to 0.95.")
    else:
        lines.append("- sigma_yy/sigma_zz for I < 0.1: no points.")
    n2 = pts["N2_over_P"].values
    n2 = n2[np.isfinite(n2)]
    if n2.size:
        neg = float(np.mean(n2 < 0))
        lines.append(f"- sign of N2 = sigma_zz - sigma_yy: negative at {100 * neg:.1f} % of {n2.size} points "
                     f"(median N2/P = {np.median(n2):.3g}); the paper finds N2 < 0 for every I > 0.")
    return lines


def solver_section(root) -> list[str]:
    """Solver against DEM, with the catalog's own calibration (the result) and with the paper's
    parameter functions (the reference)."""
    from granflow.workflow import PARAMETER_SOURCES

    lines = ["## Solver against DEM", ""]
    for source in PARAMETER_SOURCES:
        lines += [f"### {SOURCE_TITLES[source]}", ""] + _solver_tables(data.solver_entries(root, source))
    return lines


def _solver_tables(sols) -> list[str]:
    """The per-angle metrics of the second-order entries and the variants' transverse errors."""
    lines = []
    if not sols:
        return lines + ["The catalog has no solver entry yet: no DEM-vs-solver comparison.", ""]
    lines += [("Second-order model, per angle (metrics from each entry's `dem_metrics`; pressure "
              "errors relative to the mean DEM bottom pressure; the paper: pressure within 4 %)."), "",
              ("| tan theta | v_x rel. L2 (flowing zone) | (v_y, v_z) rel. L2 | max abs P error / P_bottom "
              "| rms P error / P_bottom | the same beyond 3 d of the base: max, rms "
              "| vortex-centre distance (d) | wall time (s) | converged |"),
              "|---|---|---|---|---|---|---|---|---|"]
    for a in sorted({k[1] for k in sols}):
        s = sols.get(("second_order", a))
        if s is None:
            lines.append(f"| {a:.2f} | no second-order entry | | | | | | | |")
            continue
        m = data.metrics(s)
        lines.append(f"| {a:.2f} | {fmt(m.get('vx_rel_l2_flowing'), '.3g')} | "
                     f"{fmt(m.get('transverse_rel_l2'), '.3g')} | "
                     f"{fmt(m.get('pressure_max_rel_bottom'), '.3g')} | "
                     f"{fmt(m.get('pressure_rms_rel_bottom'), '.3g')} | "
                     f"{fmt(m.get('pressure_max_rel_bottom_interior'), '.3g')}, "
                     f"{fmt(m.get('pressure_rms_rel_bottom_interior'), '.3g')} | "
                     f"{fmt(m.get('vortex_centre_distance'), '.3g')} | "
                     f"{fmt(s.attrs.get('wall_time_s', np.nan), '.3g')} | {s.attrs.get('converged', '?')} |")
    missing = [f"{a:.2f}" for a in data.PAPER_ANGLES if ("second_order", a) not in sols]
    if missing:
        lines += ["", "No second-order solver entry for tan theta = " + ", ".join(missing) + "."]
    lines += ["", "Variants: relative L2 error of the transverse velocity (v_y, v_z) against DEM.", "",
              "| variant | " + " | ".join(f"tan theta = {a:.2f}" for a in data.PAPER_ANGLES) + " |",
              "|---|" + "---|" * len(data.PAPER_ANGLES)]
    for v in GRANULAR_VARIANTS:
        cells = []
        for a in data.PAPER_ANGLES:
            s = sols.get((v, a))
            cells.append("-" if s is None else fmt(data.metrics(s).get("transverse_rel_l2"), ".3g"))
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return lines + [""]


def _region_cells(r) -> str:
    return (f"{r['points']} | {fmt(r['rms_z'], '.3g')} | {fmt(r['mean_z'], '+.2g')} | "
            f"{fmt(100 * r['within_2se'], '.3g')} | {fmt(r['rel_l2'], '.3g')}")


def _second_order_by_source(sources: dict):
    """Per parameter source: its solver entries, the angles of its second-order entries and the
    lines that head its table (saying so where it has none)."""
    for source, sols in sources.items():
        angles = sorted(a for v, a in sols if v == "second_order")
        title = [f"### {SOURCE_TITLES[source]}", ""]
        yield sols, angles, title + ([] if angles else ["No second-order solver entry.", ""])


def uncertainty_section(root) -> list[str]:
    """Second-order solver minus DEM over the DEM's standard error, per angle and field, where
    the DEM resolves the field and where it is noise-dominated."""
    from granflow.solver.metrics import NOISE_RATIO, uncertainty_comparison

    lines = ["## Solver against DEM in units of the DEM's uncertainty", ""]
    dem, _ = data.chute(root)
    sources = {s: data.solver_entries(root, s) for s in SOURCE_TITLES}
    if dem is None or not any(sources.values()):
        return lines + ["No chute fields or no solver entry: nothing to compare.", ""]
    methods = {}
    for sols in sources.values():
        for s in sols.values():
            if "dem_entry" in s.attrs:
                methods[s.attrs["dem_entry"]] = data.se_method(root, s.attrs["dem_entry"])
    lines += [(f"z = (solver - DEM) / SE_DEM at the second-order solver's cell centres, the DEM "
               "value and its standard error interpolated linearly there as the solver samples "
               "its inputs (the interpolated SE is exact where neighbouring DEM points are fully "
               "correlated and an upper bound otherwise); all cells, the wall cut included. "
               f"Noise-dominated: the points where SE_DEM / |DEM| > {NOISE_RATIO:g}; resolved: "
               "the others.  Per region: points, rms z, mean z, % of points within 2 SE "
               "(|z| <= 2; 95 % for a solver equal to the DEM's mean with Gaussian errors) and "
               "the relative L2 error ||solver - DEM|| / ||DEM|| over the region.  An rms z far "
               "above 1 in the resolved region is a difference the DEM's noise cannot explain."),
              "", "Standard errors of the DEM entries compared: "
              + "; ".join(f"{n}: {m}" for n, m in sorted(methods.items())) + ".", ""]
    head = ("| tan theta | field | resolved: points | rms z | mean z | % within 2 SE | rel. L2 "
            "| noise-dominated: points | rms z | mean z | % within 2 SE | rel. L2 |")
    for sols, angles, title in _second_order_by_source(sources):
        lines += title
        if not angles:
            continue
        lines += [head, "|---|---|" + "---|" * 10]
        for a in angles:
            s, d = sols[("second_order", a)], data.dem_angle(dem, a)
            if d is None:
                lines.append(f"| {a:.2f} | no DEM fields | " + "| " * 10)
                continue
            names = [f for f in COMPARED_FIELDS if f in s and f in d and f"{f}_se" in d]
            on = data.dem_on_cells(d, s, names + [f"{f}_se" for f in names])
            for f in names:
                got = uncertainty_comparison(s[f].transpose("y", "z").values, on[f],
                                             on[f"{f}_se"])
                lines.append(f"| {a:.2f} | {f} | {_region_cells(got['resolved'])} | "
                             f"{_region_cells(got['noise_dominated'])} |")
        lines.append("")
    return lines


#: The stresses of the paper's pressure metric and of Fig. 13.
NORMAL_STRESSES = ("P", "sigma_xx", "sigma_yy", "sigma_zz")


def smoothed_stress_section(root) -> list[str]:
    """The paper's pressure metric, and the same for the normal stresses of Fig. 13, against
    the raw DEM and against the DEM smoothed with a Gaussian."""
    lines = ["## Pressure and normal stresses against raw and smoothed DEM", ""]
    dem, _ = data.chute(root)
    sources = {s: data.solver_entries(root, s) for s in SOURCE_TITLES}
    if dem is None or not any(sources.values()):
        return lines + ["No chute fields or no solver entry: nothing to compare.", ""]
    y, z = dem["y"].values, dem["z"].values
    dy, dz = data.grid_spacing(dem)
    w = data.SMOOTHING_WIDTH
    lines += [(f"Largest |solver - DEM| over the cells of the second-order solver, over the mean "
               f"raw-DEM pressure of the lowest cell row (the paper's metric for P, within 4 % "
               f"there), against the raw DEM and against the DEM smoothed with a Gaussian of "
               f"standard deviation {w:g} d in y and in z (cut at 4 standard deviations), "
               f"applied on the DEM's own grid (spacing {dy:g} d x {dz:g} d, "
               f"y = {y.min():g} ... {y.max():g} d, z = {z.min():g} ... {z.max():g} d) before "
               "the sampling at the cells.  The DEM "
               "fields are mirror-symmetrised and the grid spans both sides of y = 0, so there "
               "the kernel sees the mirror image; at the grid's edges (|y| = "
               f"{y.max():g} d, the base z = {z.min():g} d, the top z = {z.max():g} d) it is "
               "truncated and renormalised.  Each cell: all cells; beyond the wall cut (3 d "
               "from the base)."), ""]
    head = ("| tan theta | " + " | ".join(f"{f} raw | {f} smoothed" for f in NORMAL_STRESSES)
            + " |")
    for sols, angles, title in _second_order_by_source(sources):
        lines += title
        if not angles:
            continue
        lines += [head, "|---|" + "---|" * (2 * len(NORMAL_STRESSES))]
        for a in angles:
            s, d = sols[("second_order", a)], data.dem_angle(dem, a)
            if d is None:
                lines.append(f"| {a:.2f} | no DEM fields |" + " |" * (2 * len(NORMAL_STRESSES) - 1))
                continue
            names = [f for f in NORMAL_STRESSES if f in s and f in d]
            cut = ["mask_wall"] if "mask_wall" in d else []
            raw = data.dem_on_cells(d.assign({c: d[c].astype(float) for c in cut}), s,
                                    names + cut)
            smooth = data.dem_on_cells(data.smoothed(d, names), s, names)
            interior = raw["mask_wall"] < 0.5 if cut else np.zeros_like(raw["P"], bool)
            p_bottom = float(np.mean(raw["P"][:, 0]))
            cells = []
            for f in NORMAL_STRESSES:
                if f not in names:
                    cells += ["-", "-"]
                    continue
                for ref in (raw[f], smooth[f]):
                    err = np.abs(s[f].transpose("y", "z").values - ref) / p_bottom
                    inner = np.nanmax(err[interior]) if interior.any() else np.nan
                    cells.append(f"{fmt(np.nanmax(err), '.3g')}; {fmt(inner, '.3g')}")
            lines.append(f"| {a:.2f} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


#: The paper's chute (Section 3.1, Fig. 1): L_x = 120 d, k_n/(P d) above 1e5.
PAPER_SURFACE_VX_060 = 2.5


def chute_run_row(d, window_drift: dict) -> dict:
    """The chute observables of one run's fields ``d`` (one angle, dims ``(y, z)``)."""
    from granflow import profiles
    from granflow.solver.api import chute_bounds
    from granflow.solver.metrics import vortex_measure

    z_min = chute_bounds(d)[0]
    layer, fit = profiles.flowing_layer_thickness(d), profiles.creep_decay_length(d)
    h = profiles.free_surface(d)
    part = d.sel(y=slice(0.0, 10.0), z=slice(z_min, None))
    vortex = vortex_measure(part["phi"].transpose("y", "z").values,
                            part["v_z"].transpose("y", "z").values, part["y"].values,
                            part["z"].values)
    noise = profiles.creeping_pressure_noise(d, z_min)
    h0, h10 = (float(h.sel(y=v, method="nearest")) for v in (0.0, 10.0))
    dense = part["phi"] > 0.3
    se = {f"{v}_se": float(part[f"{v}_se"].where(dense).median()) if f"{v}_se" in part
          else np.nan for v in ("v_x", "P")}
    return {"stationary_vx": window_drift.get("v_x", {}).get("fraction_beyond_3se", np.nan),
            "window": float(d.attrs.get("averaging_window", np.nan)), **se,
            "v_max": layer["v_max"], "v_max_se": layer["v_max_se"],
            "layer": layer["thickness"], "decay": fit["length"],
            "decay_se": fit["length_se"], "h0": h0, "h10": h10, "bulge": h0 - h10,
            "psi": vortex["psi_extremum"], "psi_y": vortex["y"], "psi_z": vortex["z"],
            "phi_bulk": profiles.bulk_packing(d, z_min), "p_noise": noise["rms"],
            "p_bottom": noise["p_bottom"]}


def chute_runs_section(root) -> list[str]:
    """Every chute run (excluded ones too), one row each, and the spread between seeds at one
    angle, box and stiffness: the yardstick for the quick chute's differences from the
    paper's."""
    from granflow.calibrate.box_size import run_box
    from granflow.scenes import make_scene

    lines = ["## Chute runs, one row each (DEM)", "",
             ("Every chute entry of the catalog, excluded ones marked (their reason is in the "
              "index), at the L_x listed (the paper: 120 d) and the stiffness k_n/(P d) listed: "
              "the scene's target over its pressure estimate, then the one reached over the "
              "measured bottom pressure (the paper: above 1e5). "
              "Stationarity: share of centre-plane v_x points whose first and second halves "
              "differ by more than 3 SE.  Surface v_x: the largest on the centre plane; flowing "
              "layer and decay length as in the section above; h(y): the highest point with "
              "phi > 0.3 (resolution 0.25 d); psi: the extremum of the transverse mass flux's "
              "streamfunction over 0 <= y <= 10 d above the solver's z_min and its centre; "
              "bulk phi: centre-plane mean from z_min to 2 d below the surface; P noise: rms of "
              "P about a straight line in z, per column |y| <= 10 d, from z_min to the bottom "
              "of the flowing layer, beside the mean P at z_min (rho_s G d)."), "",
             ("| run | L_x | k_n/(P d) | window | v_x beyond 3 SE (%) | surface v_x | flowing "
              "layer | decay length | h(0) | h(10) | bulge | psi (y, z) | bulk phi | P noise / "
              "P(z_min) |"),
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by_run: dict = {}
    for name, e in data.entries(root, "dem_fields").items():
        if e.geometry != "inclined_chute":
            continue
        d = data.open_file(root, name)
        r = chute_run_row(d, json.loads(d.attrs.get("window_drift", "{}")))
        box = run_box(e.scene, e.scale, e.params)[0]
        stiffness = float(e.params.get("stiffness_number",
                                       make_scene(e.scene, e.scale).stiffness_number))
        by_run.setdefault((float(e.params["tan_theta"]), box, stiffness), []).append(
            (name, e, r))
        lines.append(
            f"| {name}{' (excluded)' if e.excluded else ''} | {fmt(box, '.3g')} | "
            f"{fmt_power(stiffness)}; {fmt_power(d.attrs.get('stiffness_number'))} | "
            f"{fmt(d.attrs.get('averaging_window'), '.0f')} | "
            f"{fmt(100 * r['stationary_vx'], '.2g')} | {fmt(r['v_max'], '.3g')} | "
            f"{fmt(r['layer'], '.3g')} | {fmt(r['decay'], '.3g')} ± {fmt(r['decay_se'], '.2g')}"
            f" | {fmt(r['h0'], '.4g')} | {fmt(r['h10'], '.4g')} | {fmt(r['bulge'], '.3g')} | "
            f"{fmt(r['psi'], '.3g')} ({fmt(r['psi_y'], '.3g')}, {fmt(r['psi_z'], '.3g')}) | "
            f"{fmt(r['phi_bulk'], '.4f')} | {fmt(r['p_noise'], '.2g')} / "
            f"{fmt(r['p_bottom'], '.3g')} |")
    if not by_run:
        return lines[:2] + ["No chute fields in the catalog.", ""]
    lines += ["", ("Between seeds at one angle, box and stiffness (largest minus smallest over "
                   "their mean):"), ""]
    for (angle, box, stiffness), rows in sorted(by_run.items()):
        if len(rows) < 2:
            continue
        spread = {k: _relative_spread([r[k] for _, _, r in rows])
                  for k in ("v_max", "layer", "decay", "psi", "phi_bulk", "p_noise")}
        lines.append(f"- tan {angle:.2f}, L_x {box:.3g} d, k_n/(P d) {fmt_power(stiffness)} "
                     f"({len(rows)} runs): surface v_x "
                     f"{fmt(100 * spread['v_max'], '.2g')} %, flowing layer "
                     f"{fmt(100 * spread['layer'], '.2g')} %, decay length "
                     f"{fmt(100 * spread['decay'], '.2g')} %, psi "
                     f"{fmt(100 * spread['psi'], '.2g')} %, bulk phi "
                     f"{fmt(100 * spread['phi_bulk'], '.2g')} %, P noise "
                     f"{fmt(100 * spread['p_noise'], '.2g')} %.")
    return lines + scale_study_lines(by_run) + [""]


def scale_study_lines(by_run: dict) -> list[str]:
    """The tan 0.60 runs of each box length and stiffness beside those of the smallest box and
    stiffness: the scale study's finite-size and stiffness comparisons, with the P noise
    against the L_x^(-1/2) of averaging over a longer box.

    ``by_run`` maps ``(tan theta, L_x, stiffness target)`` to ``(name, entry, row)`` triples
    (rows of :func:`chute_run_row`)."""
    rows = {(box, stiffness): [r for _, e, r in runs if not e.excluded]
            for (angle, box, stiffness), runs in by_run.items() if angle == 0.6}
    rows = {key: r for key, r in sorted(rows.items()) if r}
    steep = [r["v_max"] for runs in rows.values() for r in runs]
    if not steep:
        return []
    lines = ["", (f"The paper's surface v_x at tan 0.60 is about {PAPER_SURFACE_VX_060} sqrt(G d) "
                  f"(Fig. 1); the quick chute's runs in the catalog's view give "
                  f"{fmt(min(steep), '.3g')}-{fmt(max(steep), '.3g')}.")]
    if len(rows) < 2:
        return lines + [("One box length and stiffness only: seeds alone cannot tell a "
                         "finite-size from a stiffness effect.")]
    ((small, soft), a), *others = rows.items()
    lines += [_scale_comparison(a, b, small, box, soft, stiffness)
              for (box, stiffness), b in others]
    lines += _box_se_lines({box: r for (box, stiffness), r in rows.items() if stiffness == soft},
                           soft)
    if all(stiffness == soft for box, stiffness in rows):
        lines.append("Stiffness (k_n/(P d) >= 5e4) is not varied.")
    changed = {", ".join(([f"L_x {box:.3g} d"] if box != small else [])
                         + ([f"k_n/(P d) {fmt_power(stiffness)}"] if stiffness != soft else [])): b
               for (box, stiffness), b in others}
    return lines + [_scale_verdict(a, changed)]


def _scale_comparison(a: list, b: list, small: float, large: float, soft: float,
                      stiff: float) -> str:
    """One sentence setting the runs ``b`` (box ``large``, stiffness ``stiff``) beside the
    runs ``a`` (box ``small``, stiffness ``soft``)."""

    def span(runs, k, spec=".3g"):
        v = [r[k] for r in runs]
        return fmt(v[0], spec) if len(v) == 1 else f"{fmt(min(v), spec)}-{fmt(max(v), spec)}"

    def ratio(k):
        return np.mean([r[k] for r in b]) / np.mean([r[k] for r in a])

    def z(k):
        return _shift(a, b, k)[1]

    def runs(n):
        return f"{n} run{'s' if n != 1 else ''}"

    exposure = np.mean([r["window"] for r in a]) * small / (np.mean([r["window"] for r in b])
                                                           * large)
    what = [f"L_x = {small:.3g} d" if large != small else "",
            f"k_n/(P d) = {fmt_power(soft)}" if stiff != soft else ""]
    other = [f"{large:.3g} d" if large != small else "",
             fmt_power(stiff) if stiff != soft else ""]
    title = {(True, False): "Box length", (False, True): "Stiffness",
             (True, True): "Box length and stiffness"}[(large != small, stiff != soft)]
    first = "the short box's" if large != small else "the softer particles'"
    box_noise = (f" (averaging over the longer box alone: {fmt(np.sqrt(small / large), '.2g')}x)"
                 if large != small else "")
    return (
        f"{title} at tan 0.60, {', '.join(w for w in what if w)} ({runs(len(a))}) against "
        f"{', '.join(o for o in other if o)} ({runs(len(b))}): surface v_x {span(a, 'v_max')} "
        f"against {span(b, 'v_max')} ({fmt(z('v_max'), '+.2g')} combined SE), flowing layer "
        f"{span(a, 'layer')} against {span(b, 'layer')}, decay length {span(a, 'decay')} "
        f"against {span(b, 'decay')} ({fmt(z('decay'), '+.2g')} combined SE), bulk phi "
        f"{span(a, 'phi_bulk', '.4f')} against {span(b, 'phi_bulk', '.4f')}; creeping-zone P "
        f"noise {fmt(ratio('p_noise'), '.2g')}x {first}{box_noise}; median standard error of "
        f"v_x and P in the dense region {fmt(ratio('v_x_se'), '.2g')}x and "
        f"{fmt(ratio('P_se'), '.2g')}x {first} (independent samples in box length times window: "
        f"{fmt(np.sqrt(exposure), '.2g')}x).")


def _box_se_lines(by_box: dict, stiffness: float) -> list[str]:
    """Where three box lengths or more share a stiffness: the power of the dense region's
    median standard errors of v_x and P in the independent samples ``L_x`` times window
    (least squares on the logs of each box's mean; -1/2 for independent samples)."""
    if len(by_box) < 3:
        return []
    exposure = np.log([box * np.mean([r["window"] for r in runs]) for box, runs in by_box.items()])
    slope = {k: np.polyfit(exposure, np.log([np.mean([r[k] for r in runs])
                                             for runs in by_box.values()]), 1)[0]
             for k in ("v_x_se", "P_se")}
    boxes = ", ".join(f"{box:.3g}" for box in by_box)
    return [f"Standard error against box length at tan 0.60, k_n/(P d) = {fmt_power(stiffness)} "
            f"(L_x = {boxes} d): the dense region's median standard error of v_x goes as "
            f"(L_x window)^{fmt(slope['v_x_se'], '.2f')}, of P as "
            f"(L_x window)^{fmt(slope['P_se'], '.2f')} (independent samples: -0.50)."]


def _shift(a: list, b: list, k: str) -> tuple[float, float]:
    """The change of the runs' mean of ``k`` from the set ``a`` to the set ``b``, relative to
    ``a``'s, and over its combined standard error (``<k>_se`` of each run)."""
    mean = [np.mean([r[k] for r in runs]) for runs in (a, b)]
    se = [np.sqrt(np.sum([r[f"{k}_se"] ** 2 for r in runs])) / len(runs) for runs in (a, b)]
    return (mean[1] - mean[0]) / mean[0], (mean[1] - mean[0]) / np.hypot(*se)


def _scale_verdict(a: list, changed: dict) -> str:
    """Which of the quick chute's box length and stiffness moves its surface v_x and decay
    length beyond 2 combined SE, and how far the surface v_x stays from the paper's.

    ``a`` are the rows of the smallest box and stiffness, ``changed`` maps a label (``"L_x
    20 d"``) to the rows of the runs that change one of them."""
    parts = []
    for label, b in changed.items():
        moved = []
        for k, what in (("v_max", "surface v_x"), ("decay", "decay length")):
            rel, z = _shift(a, b, k)
            moved.append(f"{what} {fmt(100 * rel, '+.2g')} % ({fmt(z, '+.2g')} SE: "
                         f"{'beyond' if abs(z) > 2 else 'within'} 2 SE)")
        parts.append(f"{label}: " + ", ".join(moved))
    v = np.mean([r["v_max"] for r in a])
    return (f"Scale study, against the quick box's surface v_x of {fmt(v, '.3g')} (the paper "
            f"about {PAPER_SURFACE_VX_060}, {fmt(100 * (PAPER_SURFACE_VX_060 / v - 1), '+.2g')} "
            "%): " + "; ".join(parts) + ".")


def _relative_spread(values) -> float:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float((v.max() - v.min()) / abs(v.mean())) if v.size > 1 and v.mean() else np.nan


def _vortex_cells(v: dict) -> str:
    se = f" (SE bound {fmt(v['se_bound'], '.2g')})" if "se_bound" in v else ""
    return (f"{fmt(v['psi_extremum'], '.4g')}{se} | ({fmt(v['y'], '.3g')}, {fmt(v['z'], '.3g')}) "
            f"| {fmt(v.get('transverse_speed_max'), '.3g')}")


def dem_vortex(d, sol) -> dict:
    """The DEM's vortex measure on its own grid over the solver entry's domain (y >= 0), with
    the standard error's bound of full correlation at the extremum."""
    from granflow.solver.metrics import streamfunction, vortex_measure

    grid = json.loads(sol.attrs.get("grid", "{}"))
    z0 = grid.get("z_min", float(sol["z"].min()))
    z1 = grid.get("z_max", float(sol["z"].max()))
    part = d.sel(y=slice(0.0, grid.get("y_max", float(sol["y"].max()))), z=slice(z0, z1))
    get = {k: part[k].transpose("y", "z").values for k in ("phi", "v_y", "v_z")}
    y, z = part["y"].values, part["z"].values
    v = vortex_measure(get["phi"], get["v_z"], y, z)  # rho = rho_s phi with rho_s = 1
    se = part["v_z_se"].transpose("y", "z").values if "v_z_se" in part else np.nan * get["v_z"]
    bound = streamfunction(get["phi"], se, float(y[1] - y[0]), float(y[0]))
    j, k = int(np.searchsorted(y, v["y"])), int(np.searchsorted(z, v["z"]))
    return v | {"transverse_speed_max": float(np.nanmax(np.hypot(get["v_y"], get["v_z"]))),
                "se_bound": float(bound[j, k]), "spacing": float(y[1] - y[0])}


def vortex_section(root, study) -> list[str]:
    """The extremum of the streamfunction of the transverse mass flux per grid (solver) and on
    the DEM's own grid, with the largest transverse speed for contrast."""
    from granflow import catalog
    from granflow.solver.metrics import vortex_measure

    lines = ["## The vortex: a grid-converged measure", ""]
    dem, _ = data.chute(root)
    sols = {a: s for (v, a), s in data.solver_entries(root, "calibration").items()
            if v == "second_order"}
    if dem is None or not sols:
        return lines + ["No chute fields or no own-calibration solver entry.", ""]
    lines += [("psi: the streamfunction of the transverse mass flux (d psi / dy = rho v_z, "
               "psi = 0 on the mirror plane y = 0), its extremum (signed) and centre (y, z) in d, "
               "beside the largest transverse speed |(v_y, v_z)|, a value at one cell, for "
               "contrast.  Solver: the own-calibration second-order entry and "
               "the same case solved on finer grids, nothing else changed (`grid_study.py`, "
               "midpoint rule over the cells).  DEM: on its own grid over the solver's domain "
               "(trapezoidal rule from y = 0, rho = rho_s phi), with the bound of its standard "
               "error at the extremum for fully correlated points (integral of rho SE(v_z)); "
               "and sampled at the entry's cells as the solver samples its inputs."), "",
              "| tan theta | psi of | psi extremum | centre (y, z) | largest transverse speed "
              "| solve wall time (s) |", "|---|---|---|---|---|---|"]
    index = catalog.load_index(root)
    for a, s in sorted(sols.items()):
        d = data.dem_angle(dem, a)
        got = (study or {}).get("angles", {}).get(f"{a:.2f}")
        current = got is not None and all(n in index and index[n].sha256 == sha
                                          for n, sha in got["inputs"].items())
        rows = got["rows"] if current else [grid_study.vortex_row(s)]
        for r in rows:
            lines.append(f"| {a:.2f} | solver, {r['grid']} | {_vortex_cells(r)} | "
                         f"{fmt(r['wall_time_s'], '.3g')} |")
        if not current:
            lines.append(f"| {a:.2f} | solver, finer grids | " + (
                "grid study of other inputs" if got else "no grid study") + ": run `make -C "
                "paper_figures grid-study` (tens of minutes) | | | |")
        if d is None:
            continue
        v = dem_vortex(d, s)
        lines.append(f"| {a:.2f} | DEM, own grid ({v['spacing']:g} d) | {_vortex_cells(v)} | |")
        on = data.dem_on_cells(d, s, ("phi", "v_y", "v_z"))
        c = vortex_measure(on["phi"], on["v_z"], s["y"].values, s["z"].values)
        c["transverse_speed_max"] = float(np.max(np.hypot(on["v_y"], on["v_z"])))
        lines.append(f"| {a:.2f} | DEM at the {s.sizes['y']}x{s.sizes['z']} cells | "
                     f"{_vortex_cells(c)} | |")
    return lines + [""]


#: Targets of the run-planning table: (scene, quantity, standard error, I).
PLAN_TARGETS = (("simple_shear", "mu", 0.005, 0.1), ("shear_gravity", "mu", 0.005, 1e-3),
                ("tilted_chute", "mu", 0.005, 1e-3), ("inclined_chute", "mu", 0.01, 0.03))


def error_budget_section(root) -> list[str]:
    """Run time against error: per measured run where the standard error falls as t^-1/2, and
    what ``granflow plan`` estimates for a few targets (``granflow/data/error_scaling.json``,
    written by ``python -m benchmarks convergence``; tables and plot in benchmarks/RESULTS.md)."""
    from granflow.convergence import FIT_TOLERANCE, QUANTITIES
    from granflow.planner import MEASUREMENTS, Target, load_measurements, plan
    from granflow.scenes import make_scene

    lines = ["## Run time against error (DEM)", ""]
    if not MEASUREMENTS.exists():
        return lines + ["No measurements (`python -m benchmarks convergence` writes them).", ""]
    runs = load_measurements()
    lines += [("Standard error of the time average against averaging time, on five points per "
               "run spread in log I (`granflow.convergence`; tables, plot and the held-back "
               "check in benchmarks/RESULTS.md): points where SE = A (t / t_ref)^-1/2 holds "
               "over 1/8 ... 1 of the window (every window resolved, none off by more than "
               f"{FIT_TOLERANCE:g}x)."), "",
              "| run | window (time units) | " + " | ".join(QUANTITIES) + " |",
              "|---|---:|" + "---|" * len(QUANTITIES)]
    for run in runs:
        cells = [f"{sum(p['ok'] for p in run['quantities'][q])}/{len(run['quantities'][q])}"
                 for q in QUANTITIES]
        lines.append(f"| {run['label']} | {run['t_ref']:.0f} | " + " | ".join(cells) + " |")
    lines += ["", ("`granflow plan` at quick scale, one core (averaging time from the nearest "
                   "measured point's law; core-hours at its run's recorded throughput):"), "",
              "| scene | target | basis run, I | averaging time | core-hours | warnings |",
              "|---|---|---|---:|---:|---|"]
    for scene, q, se, inertial in PLAN_TARGETS:
        try:
            p = plan(make_scene(scene, "quick"), Target(q, se, inertial), runs)
        except ValueError as exc:
            lines.append(f"| {scene} | {q} SE < {se:g} at I = {inertial:g} | {exc} | | | |")
            continue
        lines.append(f"| {scene} | {q} SE < {se:g} at I = {inertial:g} | {p.basis_run}, "
                     f"{fmt(p.basis_inertial, '.3g')} | "
                     f"{fmt(p.averaging_time, '.3g')} | {fmt(p.core_hours, '.3g')} | "
                     f"{'; '.join(p.warnings) or 'none'} |")
    return lines + [""] + exponent_budget_lines(root)


#: Targets of the campaign-planning lines: (exponent, standard error); p2's 0.04 is issue #15's.
EXPONENT_TARGETS = (("p2", 0.04), ("p1", 0.01))


def exponent_budget_lines(root) -> list[str]:
    """What ``granflow plan`` estimates for the Theta exponents' errors from the campaign's
    growth (``granflow/data/exponent_scaling.json``, written by ``python -m benchmarks
    p2_campaign``; the table per run in benchmarks/RESULTS.md), or, where the measurement read
    other planar entries than the catalog's at ``root`` now, which differ."""
    from granflow.planner import (
        EXPONENT_MEASUREMENTS,
        Target,
        load_exponent_measurements,
        plan_exponent,
    )

    if not EXPONENT_MEASUREMENTS.exists():
        return ["No campaign measurements of the exponents (`python -m benchmarks p2_campaign` "
                "writes them).", ""]
    used = json.loads(EXPONENT_MEASUREMENTS.read_text()).get("inputs", {})
    now = {n: e.sha256 for n, e in data.catalog.planar_entries(root).items()}
    differ = sorted(n for n in set(used) | set(now) if used.get(n) != now.get(n))
    if differ:
        return [f"The exponents' campaign measurement read other planar entries than the "
                f"catalog's ({', '.join(differ)}): run `python -m benchmarks p2_campaign` "
                "again (about 90 s).", ""]
    measured = load_exponent_measurements()
    lines = [("The Theta exponents' errors against the planar campaign's core-hours (the panel "
              "fit refitted after each run, in the order the runs were made; "
              "`granflow.calibrate.campaign`, table in benchmarks/RESULTS.md), and what "
              "`granflow plan --target pN_se<...>` estimates from them with more runs of the "
              "catalog's mix:"), ""]
    for exponent, se in EXPONENT_TARGETS:
        if exponent not in measured:
            continue
        try:
            p = plan_exponent(Target(exponent, se), measured)
        except ValueError as exc:
            lines.append(f"- {exponent} SE < {se:g}: {exc}.")
            continue
        lines.append(f"- {exponent} SE < {se:g}: {fmt(p.core_hours, '.3g')} core-hours in all "
                     f"(the catalog holds {fmt(p.measured_core_hours, '.3g')}); rests on: "
                     + "; ".join(p.basis[:3]) + ". Warnings: "
                     + ("; ".join(p.warnings) or "none") + ".")
    return lines + [""]


def report(root, out=None) -> str:
    """The report's text from the catalog at ``root`` and, where ``out`` holds it, the grid
    study of :mod:`grid_study`."""
    lines = ["# granflow against Kim & Kamrin 2023", "",
             "Generated by `paper_figures/report.py` from the catalog alone; do not edit.", ""]
    lines += catalog_section(root)
    cal, origin = data.calibration(root, NAME)
    pts = data.planar_points(root, cal)
    lines += ["## Calibration", "", f"Calibration: {origin}.", ""]
    if cal is None:
        lines += ["No calibration: nothing to compare with the paper's p1, p2, f1, f2, f3.", ""]
    else:
        if "p2_panel" in cal:
            lines += exponent_lines(cal) + [""]
            lines += ["Full comparison table (`granflow.calibrate.comparison_table`):", "",
                      comparison_table(cal)]
        else:
            lines += [("No exponent estimates (p1, p2): too few planar runs for the panel "
                      "regression."), ""]
        lines += cut_lines(cal) + collapse_lines(cal)
        if pts is not None:
            lines += [("Master curves over the I range of our data (f3: without the chute flows, "
                      "as fitted):"), ""] + curve_lines(cal, pts) + [""]
            lines += free_fit_lines(cal, pts)
    lines += ["## Normal stresses", ""]
    lines += (stress_lines(pts) if pts is not None else ["No planar points passed the cuts."]) + [""]
    lines += steadiness_section(root)
    lines += seed_scatter_section(root)
    lines += box_size_section(root, pts)
    lines += symmetry_section(root)
    lines += chute_section(root)
    lines += chute_runs_section(root)
    lines += solver_section(root)
    lines += uncertainty_section(root)
    lines += smoothed_stress_section(root)
    lines += vortex_section(root, _grid_study(out))
    index = data.catalog.load_index(root)
    surfaces = entry_rows(data.solver_entries(root, top="free_surface"),
                          data.solver_entries(root), data.chute(root)[0], index)
    lines += free_surface_section(_out_json(out, "free_surface_chute.json"),
                                  _out_json(out, "free_surface_ingredients.json"), index, surfaces)
    lines += theta_closure_section(root, _out_json(out, "theta_closure.json"), index,
                                   _out_json(out, "theta_sensitivity.json"))
    lines += error_budget_section(root)
    return "\n".join(lines)


def _grid_study(out) -> dict | None:
    """``<out>/grid_study.json`` (:mod:`grid_study`), or None where there is none."""
    return _out_json(out, "grid_study.json")


def _out_json(out, name: str) -> dict | None:
    """``<out>/<name>``, a table a slower script made from the catalog, or None where there is
    none."""
    path = None if out is None else Path(out) / name
    return json.loads(path.read_text()) if path is not None and path.exists() else None


def write(args) -> None:
    """``<out>/REPORT.md`` from the catalog at ``args.catalog`` (written atomically)."""
    text = report(args.catalog, args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    with replaced_atomically(args.out / "REPORT.md") as tmp:
        tmp.write_text(text)


def main(argv=None) -> int:
    return paths.run_script(__doc__, argv, NAME, write)


if __name__ == "__main__":
    sys.exit(main())
