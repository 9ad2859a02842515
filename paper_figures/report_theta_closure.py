"""The Theta-closure section of REPORT.md (issue #18): Theta and phi predicted, not DEM inputs.

:func:`theta_closure_section` renders two tables.  The planar one comes from the JSON that
``analysis/theta_closure.py --json`` writes (about 20 cpu-seconds, so not part of the
report's own run): per candidate closure and geometry, the rms of ln(Theta_model /
Theta_DEM) and the share of planes within 2 standard errors, fitted on all planar runs and
leave-one-geometry-out (LOGO); a table computed from other planar entries than the catalog's
current ones (sha256) is named as such, never shown.  The chute one is computed here from the
catalog's ``solver_theta_closure_second_order_t*`` entries (``granflow solve --theta closure
--register``) and, where the catalog has them, the ``solver_theta_wall_second_order_t*`` ones
(``--theta closure_wall``: the base condition the planar walls' law, no DEM chute field but the
top traction) beside the DEM-Theta baseline ``solver_second_order_t*`` and the DEM fields, per
angle: v_x and transverse relative L2 errors and the vortex-centre distance (the entries'
``dem_metrics``), the rms pressure error over the bottom pressure, the creeping zone's decay
length on the centre plane against the DEM's, and the rms of ln Theta and of phi against DEM
on the cells; where it fails: the closure alone on DEM's flow (the energy balance with DEM's
shear work, P and phi) against the coupled solve, and the cell of the largest Theta error per
angle with DEM's Theta there.  It judges the issue's goals: the v_x error within :data:`VX_FACTOR` times the
baseline's at tan theta >= :data:`VX_FROM`, the vortex centre within :data:`VORTEX_TOLERANCE`
of the DEM's, the decay length within :data:`DECAY_TOLERANCE` of the DEM's.

How accurate Theta must be (:func:`sensitivity_lines`, from the table
``analysis/theta_sensitivity.py --json`` writes, about 8 cpu-minutes): per angle, the offset of
ln Theta in the DEM-Theta baseline at which its v_x error doubles, by region and sign, beside the
closure's own ln Theta error.

The fully predictive chute (issues #18 and #19 together, the catalog's
``solver_theta_closure_free_surface_second_order_t*``, ``granflow solve --missing``): per angle
beside the DEM-Theta free-surface entry and the Theta-closure entry under the DEM traction, the
v_x and transverse errors, the bulge ``h(0) - h(10 d)`` against the DEM's, the vortex centre,
the creeping zone's decay length and the surface v_x against the DEM's
(:func:`predictive_rows`, :func:`predictive_lines`), judged by the same goals and the free
surface's bulge tolerance.

Commands that make the planar and the sensitivity tables::

    python analysis/theta_closure.py --json paper_figures/out/theta_closure.json
    python analysis/theta_sensitivity.py --json paper_figures/out/theta_sensitivity.json
"""

from __future__ import annotations

import json

import data
import numpy as np
from report_free_surface import stale_inputs

from granflow.catalog.labels import CHUTE
from granflow.closure.energy import CHUTE_OBJECTIVE
from granflow.closure.scoring import CREEPING

#: The issue's goals: v_x error at most this times the baseline's ...
VX_FACTOR = 2.0
#: ... at tan theta from this angle on;
VX_FROM = 0.50
#: vortex centre within this distance (d) of the DEM's;
VORTEX_TOLERANCE = 2.0
#: decay length within this fraction of the DEM's.
DECAY_TOLERANCE = 0.25
#: Cells within this height (d) of the base count as "at the base" in where-it-fails.
BASE_BAND = 3.0
COMMAND = "`python analysis/theta_closure.py --json paper_figures/out/theta_closure.json`"
SENSITIVITY_COMMAND = ("`python analysis/theta_sensitivity.py --json "
                       "paper_figures/out/theta_sensitivity.json`")


def _fmt(x, spec=".3g") -> str:
    return "n/a" if x is None or not np.isfinite(x) else format(float(x), spec)


def _stale(table: dict, index) -> list[str]:
    """Planar entries of ``table``'s inputs that ``index`` lacks or holds changed, and current
    planar entries that the table did not read."""
    used = table.get("inputs", {}).get("planar", {})
    if index is None:
        return []
    changed = [n for n, u in used.items() if n not in index or index[n].sha256 != u.get("sha256")]
    new = [n for n, e in index.items() if e.kind == "dem_fields" and e.geometry != CHUTE
           and not e.excluded and n not in used]
    return sorted(changed + new)


def planar_lines(table: dict | None, index=None) -> list[str]:
    """The per-geometry table of the candidate closures on the planar runs (module doc)."""
    if table is None:
        return [f"No planar table: run {COMMAND} (about 20 cpu-seconds).", ""]
    stale = _stale(table, index)
    if stale:
        return [f"The planar table was computed from other planar entries than the current "
                f"{', '.join(stale)}: run {COMMAND} again.", ""]
    if table["energy"].get("objective", "balance") != CHUTE_OBJECTIVE:
        return [f"The planar table's energy closure is the "
                f"{table['energy'].get('objective', 'balance')} fit, the chute's is the "
                f"{CHUTE_OBJECTIVE} fit: run {COMMAND} again.", ""]
    rows = {(r["candidate"], r["geometry"], r["mode"]): r for r in table["geometries"]}
    lines = ["Planar runs (where the closures were fitted): rms of ln(Theta_model / "
             "Theta_DEM) over the planes clear of the walls with a finite DEM Theta and SE, and "
             "the share of those planes within 2 SE; fit: trained on all planar runs, LOGO: "
             "trained without the geometry it is scored on.", "",
             "| candidate | geometry | planes | rms ln Theta, fit | rms ln Theta, LOGO | "
             "within 2 SE, fit | within 2 SE, LOGO |", "|---|---|---|---|---|---|---|"]
    for cand, geo in dict.fromkeys((c, g) for c, g, _ in rows):
        fit, logo = rows.get((cand, geo, "fit"), {}), rows.get((cand, geo, "logo"), {})
        lines.append(f"| {cand} | {geo} | {fit.get('planes', 0)} | "
                     f"{_fmt(fit.get('rms_log', np.nan))} | {_fmt(logo.get('rms_log', np.nan))} "
                     f"| {_fmt(100 * fit.get('within_2se', np.nan), '.0f')} % | "
                     f"{_fmt(100 * logo.get('within_2se', np.nan), '.0f')} % |")
    creeping = [r for r in table.get("creeping", []) if r["planes"]]
    if creeping:
        rows = {(r["candidate"], r["geometry"], r["mode"]): r for r in creeping}
        lines += ["", f"Creeping planes alone (DEM Theta below {CREEPING:g}, where the held-out chute's "
                  "closure errs most): rms of ln(Theta_model / Theta_DEM).", "",
                  "| candidate | geometry | planes | rms ln Theta, fit | rms ln Theta, LOGO |",
                  "|---|---|---|---|---|"]
        for cand, geo in dict.fromkeys((c, g) for c, g, _ in rows):
            fit, logo = rows.get((cand, geo, "fit"), {}), rows.get((cand, geo, "logo"), {})
            lines.append(f"| {cand} | {geo} | {fit.get('planes', 0)} | "
                         f"{_fmt(fit.get('rms_log', np.nan))} | "
                         f"{_fmt(logo.get('rms_log', np.nan))} |")
    a, b = table["energy"]["a"], table["energy"]["b"]
    fit = f", its {table['energy']['objective']} fit" if "objective" in table["energy"] else ""
    lines += ["", f"Energy closure on all planar runs (the one the chute uses{fit}): Gamma = T^1.5 "
              f"exp({a[0]:.3f} {a[1]:+.3f} ln Theta {a[2]:+.3f} (phi - 0.6)), k = T^0.5 "
              f"exp({b[0]:.3f} {b[1]:+.3f} ln Theta) (reduced units)."]
    if "theta_range" in table:
        lo, hi = table["theta_range"]
        lines.append(f"The planar runs' Theta spans {lo:.2g} to {hi:.2g}.")
    return lines + [""]


def _centre_decay(v_x, phi, sol, v_x_se=None) -> float:
    from granflow.closure.chute import centre_decay_length

    return centre_decay_length(v_x, phi, sol["y"].values, sol["z"].values, v_x_se)


def _closure_alone(d, sol) -> np.ndarray:
    """Theta of the closure the entry records on DEM's flow (shear work, P, phi) on the
    entry's cells (:func:`granflow.closure.chute.theta_on_dem_flow`)."""
    from granflow.closure import EnergyClosure
    from granflow.closure.chute import theta_on_dem_flow
    from granflow.solver.grid import Grid

    g = json.loads(sol.attrs["grid"])
    c = json.loads(sol.attrs["theta_closure"])["closure"]
    symmetrise = json.loads(sol.attrs.get("settings", "{}")).get("symmetrise", True)
    return theta_on_dem_flow(d, Grid(g["ny"], g["nz"], g["y_max"], g["z_min"], g["z_max"]),
                             EnergyClosure(a=tuple(c["a"]), b=tuple(c["b"])), symmetrise)


def _log_ratio(a, b) -> np.ndarray:
    """ln(a / b) where it is finite (flattened)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.log(a / b)
    return r[np.isfinite(r)]


def _rms_log(a, b) -> float:
    return float(np.sqrt(np.mean(_log_ratio(a, b) ** 2)))


def _mean_log(a, b) -> float:
    return float(np.mean(_log_ratio(a, b)))


def chute_rows(root) -> list[dict]:
    """Per angle with a Theta-closure entry: its metrics, the baseline's, the DEM's decay
    length, the closure alone on DEM's flow and where Theta is furthest from the DEM's."""
    closure = data.solver_entries(root, "calibration", theta="closure")
    baseline = data.solver_entries(root, "calibration")
    wall = data.solver_entries(root, "calibration", theta="closure_wall")
    dem, _ = data.chute(root)
    rows = []
    for (variant, a), sol in sorted(closure.items()):
        d = data.dem_angle(dem, a)
        if variant != "second_order" or d is None:
            continue
        on = data.dem_on_cells(d, sol, ("v_x", "v_x_se", "phi", "Theta"))
        alone = _closure_alone(d, sol)
        row = {"angle": a, "dem_decay": _centre_decay(on["v_x"], on["phi"], sol, on["v_x_se"]),
               "alone_rms_log": _rms_log(alone, on["Theta"]),
               "alone_mean_log": _mean_log(alone, on["Theta"]),
               "outer": json.loads(sol.attrs.get("theta_closure", "{}")).get("outer"),
               "grid": (sol.sizes["y"], sol.sizes["z"])}
        for name, s in (("closure", sol), ("baseline", baseline.get(("second_order", a))),
                        ("wall", wall.get(("second_order", a)))):
            if s is None:
                continue
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.log(s["Theta"].values / on["Theta"])
            ok = np.isfinite(r)
            row[name] = data.metrics(s) | {
                "decay": _centre_decay(s["v_x"].values, s["rho"].values, s),
                "theta_rms_log": _rms_log(s["Theta"].values, on["Theta"]),
                "theta_mean_log": _mean_log(s["Theta"].values, on["Theta"]),
                "phi_rms": float(np.sqrt(np.nanmean((s["rho"].values - on["phi"]) ** 2))),
                "wall_time_s": float(s.attrs.get("wall_time_s", np.nan)),
                "converged": int(s.attrs.get("converged", 0))}
            if name == "closure":
                i, k = np.unravel_index(np.argmax(np.where(ok, np.abs(r), -1)), r.shape)
                row["worst"] = {"y": float(s["y"][i]), "z": float(s["z"][k] - s["z"][0]),
                                "height": float(s["z"][-1] - s["z"][0]),
                                "log_ratio": float(r[i, k]), "dem": float(on["Theta"][i, k])}
        rows.append(row)
    return rows


def _judge(row: dict, run: str = "closure") -> dict:
    c, b = row[run], row.get("baseline", {})
    ratio = c.get("vx_rel_l2_flowing", np.nan) / b.get("vx_rel_l2_flowing", np.nan)
    decay = c["decay"] / row["dem_decay"] - 1
    return {"ratio": ratio, "vx_goal": row["angle"] >= VX_FROM - 1e-9,
            "vx_ok": ratio <= VX_FACTOR,
            "vortex_ok": c.get("vortex_centre_distance", np.inf) <= VORTEX_TOLERANCE,
            "decay": decay, "decay_ok": abs(decay) <= DECAY_TOLERANCE}


def _run_cells(m: dict, dem_decay: float, inputs: bool) -> str:
    fields = ("DEM (input) | DEM (input)" if inputs
              else f"{_fmt(m['theta_rms_log'])} | {_fmt(m['phi_rms'], '.2g')}")
    return (f"{_fmt(m.get('vx_rel_l2_flowing', np.nan))} | "
            f"{_fmt(m.get('transverse_rel_l2', np.nan))} | "
            f"{_fmt(m.get('vortex_centre_distance', np.nan))} | "
            f"{_fmt(m.get('pressure_rms_rel_bottom', np.nan))} | {_fmt(m['decay'])} "
            f"({_fmt(dem_decay)}) | {fields} | {_fmt(m['wall_time_s'])} | {m['converged']} |")


#: The runs of the chute table, by their key in :func:`chute_rows`' rows.
RUN_TITLES = {"baseline": "DEM Theta, phi", "closure": "Theta closure",
              "wall": "Theta closure, planar wall law at the base"}


def chute_lines(rows: list[dict]) -> list[str]:
    """The per-angle chute table, the verdicts and where the closure fails (module doc)."""
    if not rows:
        return ["No Theta-closure solver entry: make them with `granflow solve --angle A "
                "--theta closure --register` (or `granflow solve --missing`).", ""]
    grids = " or ".join(sorted({f"{ny} x {nz}" for ny, nz in (r["grid"] for r in rows)}))
    lines = [f"Chute, held out (second order, the catalog's calibration, {grids} cells): Theta from the energy closure and phi from phi(I), "
             "both fitted on the planar runs only, Theta held at DEM's on the base faces, zero "
             "flux elsewhere, the top traction from DEM (with the planar wall law at the base: "
             "Theta's base condition the law fitted on the planar runs' rough walls, "
             "granflow.closure.wall, instead of DEM's base Theta); beside the baseline, which "
             "takes DEM Theta and phi.  Errors against DEM on the solver cells; decay length of v_x on "
             "the centre plane, the DEM's in brackets; P: rms error over the bottom pressure.",
             "", "| tan theta | run | v_x rel L2 | (v_y, v_z) rel L2 | vortex-centre distance "
             "(d) | rms P error / P_bottom | decay length (DEM) (d) | rms ln Theta | rms phi | "
             "wall time (s) | converged |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        for name, title in RUN_TITLES.items():
            if name in row:
                lines.append(f"| {row['angle']:.2f} | {title} | "
                             + _run_cells(row[name], row["dem_decay"], name == "baseline"))
    lines += ["", f"Against the issue's goals (v_x error within {VX_FACTOR:g}x the baseline's "
              f"at tan theta >= {VX_FROM:.2f}, vortex centre within {VORTEX_TOLERANCE:g} d, "
              f"decay length within {DECAY_TOLERANCE:.0%}):", ""]
    for row in rows:
        if "baseline" not in row:
            lines.append(f"- tan theta {row['angle']:.2f}: no baseline entry to compare with.")
            continue
        for run in ("closure", "wall"):
            if run not in row:
                continue
            j = _judge(row, run)
            vx = (f"v_x error {j['ratio']:.2f}x the baseline's"
                  + ((": met" if j["vx_ok"] else ": MISSED") if j["vx_goal"]
                     else " (no goal here)"))
            lines.append(f"- tan theta {row['angle']:.2f}, {RUN_TITLES[run]}: {vx}; vortex "
                         + ("met" if j["vortex_ok"] else "MISSED")
                         + f"; decay length {j['decay']:+.0%}: "
                         + ("met" if j["decay_ok"] else "MISSED") + ".")
    alone = [r["alone_rms_log"] for r in rows]
    coupled = [r["closure"]["theta_rms_log"] for r in rows]
    gain = [c / a for a, c in zip(alone, coupled)]
    low = sum(r["worst"]["z"] < r["worst"]["height"] / 3 for r in rows)
    lines += ["", f"Where it fails: the closure alone, the energy balance solved with DEM's "
              f"shear work, P and phi (no coupling to the momentum balance), is off by rms ln "
              f"Theta {min(alone):.2f}-{max(alone):.2f}; coupled, by {min(coupled):.2f}-"
              f"{max(coupled):.2f}: the feedback through the flow multiplies it by "
              f"{min(gain):.1f}-{max(gain):.1f}.  At {low} of {len(rows)} angles the largest "
              "error lies in the lowest third of the layer (the creeping zone), where DEM's "
              "Theta is smallest (below, with DEM's Theta there; compare the planar runs' "
              "range above).", ""]
    lines += ["Per angle: the cell of the largest |ln(Theta / Theta_DEM)| (height above the "
              "lowest cell), the rms ln Theta of the closure alone and coupled:", ""]
    for row in rows:
        w = row["worst"]
        where = ("at the base" if w["z"] < BASE_BAND else "at the top"
                 if w["z"] > w["height"] - BASE_BAND else "in the bulk")
        lines.append(f"- tan theta {row['angle']:.2f}: Theta {np.exp(w['log_ratio']):.3g}x "
                     f"DEM's ({w['dem']:.2g}) at y = {w['y']:.2f}, {w['z']:.2f} d up of "
                     f"{w['height']:.1f} ({where}); rms ln Theta {row['alone_rms_log']:.2f} "
                     f"alone, {row['closure']['theta_rms_log']:.2f} coupled; "
                     f"{row['outer']} outer iterations.")
    return lines + [""]


def _bound(value, sign: str, largest: float) -> str:
    """A signed tolerance, or beyond the largest offset tried where the error stayed below."""
    return f"{sign}{value:.2f}" if value is not None else f"beyond {sign}{largest:g}"


def _tolerance_cell(t: dict, region: str, largest: float) -> str:
    return " / ".join(_bound(t[f"{region} {s}"], s, largest) for s in "+-")


def sensitivity_lines(table: dict | None, rows: list[dict], index=None) -> list[str]:
    """How accurate Theta must be for the v_x goal: per angle, the tolerance on a uniform
    offset of ln Theta in the DEM-Theta baseline (``analysis/theta_sensitivity.py --json``),
    by region and sign, beside the energy closure's own ln Theta error (``rows``,
    :func:`chute_rows`); a table of other catalog entries is named, not shown."""
    head = ["### How accurate Theta must be: the baseline with ln Theta offset", ""]
    if table is None:
        return head + [f"No sensitivity table: run {SENSITIVITY_COMMAND} (about 8 cpu-minutes).",
                       ""]
    stale = stale_inputs(table, index)
    if stale:
        return head + [f"The sensitivity table was computed from other entries than the current "
                       f"{', '.join(stale)}: run {SENSITIVITY_COMMAND} again.", ""]
    off, factor, (ny, nz) = table["offsets"], table["factor"], table["grid"]
    closure = {round(r["angle"], 4): r for r in rows if "closure" in r}
    goal_note = " (the issue's goal)" if factor == VX_FACTOR else ""
    lines = head + [
        f"The baseline (DEM Theta and phi, the catalog's calibration, {ny} x {nz} cells) solved "
        f"again with ln Theta shifted by +eps or -eps in all cells, in the flowing layer only "
        f"(DEM v_x above {table['layer_fraction']:.0%} of its largest) or in the creeping zone "
        f"below it only ({SENSITIVITY_COMMAND}).  Tolerance: the |eps| at which the v_x error "
        f"reaches {factor:g}x the baseline's{goal_note}, interpolated between the "
        f"offsets {', '.join(f'{o:g}' for o in off)}.  Beside it the energy closure's "
        "ln(Theta / Theta_DEM) on the same cells, mean and rms: alone on DEM's flow and "
        "coupled.", "",
        "| tan theta | baseline v_x error | best uniform offset (v_x error) | tolerance, all "
        "(+ / -) | flowing layer (+ / -) | creeping zone (+ / -) | closure alone, mean / rms "
        "| coupled, mean / rms |", "|---|---|---|---|---|---|---|---|"]
    for r in table["rows"]:
        c = closure.get(round(r["angle"], 4))
        err = (f"{c['alone_mean_log']:+.2f} / {c['alone_rms_log']:.2f} | "
               f"{c['closure']['theta_mean_log']:+.2f} / {c['closure']['theta_rms_log']:.2f}"
               if c else "no entry | no entry")
        cells = " | ".join(_tolerance_cell(r["tolerance"], g, off[-1])
                           for g in ("all", "flowing", "creeping"))
        lines.append(f"| {r['angle']:.2f} | {_fmt(r['baseline'])} | "
                     f"{r['best']['offset']:+g} ({_fmt(r['best']['error'])}) | {cells} | {err} |")
    goal = [r for r in table["rows"] if r["angle"] >= VX_FROM - 1e-9]
    if goal:
        def bound(region: str, sign: str) -> str:
            found = [r["tolerance"][f"{region} {sign}"] for r in goal]
            least = min((t for t in found if t is not None), default=None)
            return _bound(least, sign, off[-1])

        coupled = [closure[k]["closure"]["theta_mean_log"]
                   for k in (round(r["angle"], 4) for r in goal) if k in closure]
        lines += ["", f"At tan theta >= {VX_FROM:.2f} the v_x goal allows a uniform error of ln "
                  f"Theta from {bound('all', '-')} to {bound('all', '+')} (flowing layer "
                  f"alone: {bound('flowing', '-')} to {bound('flowing', '+')}; creeping zone "
                  f"alone: {bound('creeping', '-')} to {bound('creeping', '+')}), the least "
                  "over the angles."
                  + (f"  The coupled closure's mean error there is {min(coupled):+.2f} to "
                     f"{max(coupled):+.2f}." if coupled else "")]
    diverged = [f"tan {r['angle']:.2f} {d}" for r in table["rows"] for d in r.get("diverged", [])]
    if diverged:
        lines += ["", f"Diverged (counted as beyond the goal): {'; '.join(diverged)}."]
    best = [r["best"]["offset"] for r in table["rows"]]
    gain = [r["baseline"] / r["best"]["error"] for r in table["rows"] if r["best"]["error"] > 0]
    if best and gain and all(b == best[0] for b in best) and best[0] != 0:
        lines += ["", f"The baseline itself comes closest to DEM's v_x, of the offsets tried, "
                  f"with ln Theta offset by {best[0]:+g} everywhere at every angle (its v_x "
                  f"error {min(gain):.1f}-{max(gain):.1f}x smaller): under mu1 = f1(I) Theta^-p1, mu2 = f2(I) Theta^-p2, the same as "
                  f"mu1 {np.exp(-table['p1'] * best[0]) - 1:+.1%} and mu2 "
                  f"{np.exp(-table['p2'] * best[0]) - 1:+.1%} at DEM's Theta."]
    return lines + [""]


#: The runs of the fully predictive table, by title: (top, Theta source) of their entries.
PREDICTIVE_RUNS = {"DEM Theta, phi; free surface": ("free_surface", "dem"),
                   "Theta closure; DEM traction": ("traction", "closure"),
                   "Theta closure; free surface": ("free_surface", "closure")}
#: The title of the fully predictive run.
FULL = "Theta closure; free surface"


def _cell_heights(sol) -> np.ndarray:
    """The heights of the centre-plane column of cells (nz,): ``z`` of a flat-top entry, the
    first column of ``z (y, zeta)`` under a free surface."""
    z = sol["z"].values
    return z[0] if z.ndim == 2 else z


def _observables(sol) -> dict:
    """The fully predictive table's columns of one solver entry (module doc)."""
    from granflow.closure.chute import centre_decay_length
    from granflow.solver.surface import end_heights

    m = data.metrics(sol)
    h0, h1 = end_heights(sol["h"].values) if "h" in sol else (np.nan, np.nan)
    return {"vx": m.get("vx_rel_l2_flowing", np.nan),
            "transverse": m.get("transverse_rel_l2", np.nan), "bulge": h0 - h1,
            "vortex": m.get("vortex_centre_solver", [np.nan, np.nan]),
            "vortex_distance": m.get("vortex_centre_distance", np.nan),
            "dem_vortex": m.get("vortex_centre_dem", [np.nan, np.nan]),
            "decay": centre_decay_length(sol["v_x"].values, sol["rho"].values,
                                         sol["y"].values, _cell_heights(sol)),
            "surface_vx": float(np.max(sol["v_x"].values[0])),
            "wall_time_s": float(sol.attrs.get("wall_time_s", np.nan)),
            "converged": int(sol.attrs.get("converged", 0))}


def _dem_observables(d, sol) -> dict:
    """The DEM's bulge (with its phi -+ 2 se range), its decay length on the cells of the
    entry's reference rectangle (as the solver samples its inputs) and its surface v_x (the
    largest on the centre plane)."""
    from granflow import profiles
    from granflow.closure.chute import centre_decay_length
    from granflow.solver.api import sample_inputs
    from granflow.solver.grid import Grid

    g = json.loads(sol.attrs["grid"])
    grid = Grid(g["ny"], g["nz"], g["y_max"], g["z_min"], g["z_max"])
    symmetrise = json.loads(sol.attrs.get("settings", "{}")).get("symmetrise", True)
    on = sample_inputs(d, ("v_x", "v_x_se", "phi"), *grid.points("c"), symmetrise, finite=False)
    bulge, low, high = profiles.free_surface_bulge(d)
    return {"bulge": bulge, "bulge_range": (low, high),
            "decay": centre_decay_length(on["v_x"], on["phi"], grid.y, grid.z, on["v_x_se"]),
            "surface_vx": profiles.flowing_layer_thickness(d)["v_max"]}


def predictive_rows(root) -> list[dict]:
    """Per angle with a fully predictive second-order entry: the DEM's observables and those of
    each run of :data:`PREDICTIVE_RUNS` the catalog holds (module doc)."""
    runs = {title: data.solver_entries(root, "calibration", top=top, theta=theta)
            for title, (top, theta) in PREDICTIVE_RUNS.items()}
    dem, _ = data.chute(root)
    rows = []
    for (variant, a), sol in sorted(runs[FULL].items()):
        d = data.dem_angle(dem, a)
        if variant != "second_order" or d is None:
            continue
        found = {t: e[("second_order", a)] for t, e in runs.items() if ("second_order", a) in e}
        rows.append({"angle": a, "dem": _dem_observables(d, sol),
                     "runs": {t: _observables(s) for t, s in found.items()},
                     "outer": json.loads(sol.attrs.get("theta_closure", "{}")).get("outer"),
                     "grid": (sol.sizes["y"], sol.sizes["zeta"])})
    return rows


def _relative(a, b) -> float:
    return a / b - 1 if b else np.nan


def _verdict(value, limit) -> str:
    """``met`` where ``|value| <= limit``, ``MISSED`` beyond, ``n/a`` where not finite."""
    return "n/a" if not np.isfinite(value) else "met" if abs(value) <= limit else "MISSED"


def _predictive_cells(r: dict) -> str:
    bulge = "flat top" if not np.isfinite(r["bulge"]) else _fmt(r["bulge"])
    y, z = r["vortex"]
    return (f"{_fmt(r['vx'])} | {_fmt(r['transverse'])} | {bulge} | ({_fmt(y, '.2f')}, "
            f"{_fmt(z, '.2f')}), {_fmt(r['vortex_distance'], '.2f')} | {_fmt(r['decay'])} | "
            f"{_fmt(r['surface_vx'])} | {_fmt(r['wall_time_s'])} | {r['converged']} |")


def predictive_lines(rows: list[dict]) -> list[str]:
    """The fully predictive chute's table per angle and how close it gets (module doc)."""
    from report_free_surface import BULGE_TOLERANCE

    head = ["### The fully predictive chute: Theta closure under the free surface", ""]
    if not rows:
        return head + ["No fully predictive solver entry: make them with `granflow solve "
                       "--missing` (or `granflow solve --angle A --theta closure --top "
                       "free_surface --register`).", ""]
    grids = " or ".join(sorted({f"{ny} x {nz}" for ny, nz in (r["grid"] for r in rows)}))
    lines = head + [
        f"Second order, the catalog's calibration, {grids} cells.  Theta from the energy "
        "closure and phi from phi(I), both fitted on the planar runs only, the surface h(y) "
        "solved for under a traction-free top: of the DEM only the domain (base and reference "
        "rectangle), the cross-section's mass (rho_s phi over that rectangle) and Theta on the "
        "base faces enter.  Beside it the DEM-Theta free-surface solve (DEM Theta and phi) and "
        "the Theta closure under the DEM traction (flat top).  Errors against DEM on the solver "
        "cells (v_x: flowing zone); bulge h(0) - h(10 d) from the end columns, the DEM's the "
        "phi > 0.3 surface with its phi -+ 2 se range; vortex centre (y, z) of the transverse "
        "mass flux's streamfunction and its distance (d) from the DEM's on the same cells (the "
        "DEM row: on the fully predictive run's cells); decay length of v_x on the centre "
        "plane (the DEM's on the reference rectangle's cells); surface v_x the largest on the "
        "centre plane.", "",
        "| tan theta | run | v_x rel L2 | (v_y, v_z) rel L2 | bulge (d) | vortex centre (y, z), "
        "distance (d) | decay length (d) | surface v_x | wall time (s) | converged |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        dem, full = row["dem"], row["runs"][FULL]
        y, z = full["dem_vortex"]
        lo, hi = dem["bulge_range"]
        lines.append(f"| {row['angle']:.2f} | DEM | | | {_fmt(dem['bulge'])} [{_fmt(lo)}, "
                     f"{_fmt(hi)}] | ({_fmt(y, '.2f')}, {_fmt(z, '.2f')}) | "
                     f"{_fmt(dem['decay'])} | {_fmt(dem['surface_vx'])} | | |")
        for title in PREDICTIVE_RUNS:
            if title in row["runs"]:
                lines.append(f"| {row['angle']:.2f} | {title} | "
                             + _predictive_cells(row["runs"][title]))
    lines += ["", "How close the chute gets to fully predictive from the planar calibration "
              f"alone, per angle (goals: v_x error within {VX_FACTOR:g}x the DEM-Theta "
              f"free surface's, bulge within {BULGE_TOLERANCE:.0%} of the DEM's, vortex centre "
              f"within {VORTEX_TOLERANCE:g} d, decay length within {DECAY_TOLERANCE:.0%}):", ""]
    for row in rows:
        full, dem = row["runs"][FULL], row["dem"]
        ref = row["runs"].get("DEM Theta, phi; free surface", {})
        flat = row["runs"].get("Theta closure; DEM traction", {})
        ratio = full["vx"] / ref.get("vx", np.nan)
        bulge = _relative(full["bulge"], dem["bulge"])
        decay = _relative(full["decay"], dem["decay"])
        lines.append(
            f"- tan theta {row['angle']:.2f}: v_x error {_fmt(full['vx'])} "
            f"({_fmt(ratio, '.2f')}x the DEM-Theta free surface's: {_verdict(ratio, VX_FACTOR)}"
            f"; {_fmt(full['vx'] / flat.get('vx', np.nan), '.2f')}x the Theta closure's under "
            f"the DEM traction), transverse {_fmt(full['transverse'])}; bulge {_fmt(full['bulge'])} d against "
            f"{_fmt(dem['bulge'])} d ({_fmt(100 * bulge, '+.0f')} %: "
            f"{_verdict(bulge, BULGE_TOLERANCE)}); vortex centre "
            f"{_fmt(full['vortex_distance'], '.2f')} d off "
            f"({_verdict(full['vortex_distance'], VORTEX_TOLERANCE)}); decay length "
            f"{_fmt(100 * decay, '+.0f')} % ({_verdict(decay, DECAY_TOLERANCE)}); surface v_x "
            f"{_fmt(100 * _relative(full['surface_vx'], dem['surface_vx']), '+.0f')} %; "
            f"{row['outer']} outer iterations.")
    return lines + [""]


def theta_closure_section(root, table: dict | None = None, index=None,
                          sensitivity: dict | None = None) -> list[str]:
    """The REPORT.md section of issue #18.

    Parameters
    ----------
    root : path
        The catalog folder (the chute table's entries).
    table : dict or None
        What ``analysis/theta_closure.py --json`` wrote; None: the section says how to make it.
    index : dict, optional
        The catalog index: a planar table of other entries is reported as stale, not shown.
    sensitivity : dict or None
        What ``analysis/theta_sensitivity.py --json`` wrote (:func:`sensitivity_lines`).

    Returns
    -------
    list of str
        Markdown lines.
    """
    lines = ["## Theta and phi predicted: the energy closure (issue #18)", ""]
    rows = chute_rows(root)
    return (lines + objective_lines(root) + planar_lines(table, index) + chute_lines(rows)
            + sensitivity_lines(sensitivity, rows, index)
            + predictive_lines(predictive_rows(root)))


def objective_lines(root) -> list[str]:
    """A warning naming the Theta-closure solver entries whose closure was fitted by another
    objective than the chute's current :data:`CHUTE_OBJECTIVE` (entries made before the
    objective was recorded are the balance fit's); empty where all are current."""
    other = {}
    for theta in ("closure", "closure_wall"):
        for top in ("traction", "free_surface"):
            for (variant, a), sol in data.solver_entries(root, "calibration", top,
                                                         theta).items():
                used = sol.attrs.get("closure_objective", "balance")
                if used != CHUTE_OBJECTIVE:
                    other.setdefault(used, []).append(f"{theta} {top} {variant} {a:g}")
    if not other:
        return []
    listed = "; ".join(f"the {o} fit: {', '.join(sorted(n))}" for o, n in sorted(other.items()))
    return [f"Solved with another closure fit than the chute's current {CHUTE_OBJECTIVE} fit "
            f"(`granflow solve --missing` remakes them; the rows below are of the fit they "
            f"were solved with): {listed}.", ""]
