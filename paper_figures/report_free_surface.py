"""The free-surface section of REPORT.md (issue #19): the predicted surface against the DEM's.

:func:`free_surface_section` renders the bulge table: its rows with DEM phi come from the
catalog's free-surface entries ``solver_free_surface_<variant>_t<angle>`` (:func:`entry_rows`,
made by ``granflow solve --missing``, so ``make figures`` needs no precompute for them), those
with phi averaged over y from the table ``analysis/free_surface_chute.py --json`` writes where it
is there and current.  Per angle, variant and density model: the solver's bulge ``h(0) -
h(10 d)``, the DEM's with its range, the errors of v_x and of the transverse velocity against the
DEM-traction baseline, the cost; and, where given, the one-change-at-a-time table of
``analysis/free_surface_ingredients.py --json``.  It judges what the issue asks: the bulge within
:data:`BULGE_TOLERANCE` of the DEM's wherever the DEM resolves it (the range of its phi -+ 2 se
contours excludes zero), of the DEM's sign; the first-order model flat (within
:data:`FLAT_TOLERANCE`, the DEM surface's own grid spacing); the velocity errors at most
:data:`ERROR_FACTOR` times the baseline's.  An entry or a table computed from other catalog
entries than the catalog's current ones (sha256) is named as such, never judged as current.

Commands that make the tables (about 8 and 4 cpu-minutes)::

    python analysis/free_surface_chute.py --json paper_figures/out/free_surface_chute.json
    python analysis/free_surface_ingredients.py --json paper_figures/out/free_surface_ingredients.json
"""

from __future__ import annotations

import json

import numpy as np

from granflow.solver.variants import GRANULAR_VARIANTS

#: Largest relative difference of the bulge from the DEM's that counts as a match (the issue's).
BULGE_TOLERANCE = 0.30
#: Largest |bulge| (d) of the first-order model that counts as flat: the DEM surface's spacing.
FLAT_TOLERANCE = 0.25
#: Largest ratio of a free-surface velocity error to the DEM-traction baseline's (the issue's).
ERROR_FACTOR = 1.5
DENSITY_TITLES = {"dem": "DEM phi", "uniform": "phi mean over y"}


def stale_inputs(table: dict, index) -> list[str]:
    """Entries of ``table``'s inputs that the catalog ``index`` lacks or holds changed."""
    if index is None:
        return []
    inputs = table.get("inputs", {})
    used = [inputs.get("calibration", {})] + list(inputs.get("dem", {}).values())
    return sorted(u.get("entry", "?") for u in used
                  if u.get("entry") not in index or index[u["entry"]].sha256 != u.get("sha256"))


def _entry_inputs(ds) -> dict:
    """The catalog inputs a solver entry records, in the layout of the tables' ``inputs``."""
    a = ds.attrs
    used = {"dem": {"angle": {"entry": a.get("dem_entry"), "sha256": a.get("dem_sha256")}}}
    if "calibration_entry" in a:
        used["calibration"] = {"entry": a["calibration_entry"], "sha256": a.get("calibration_sha256")}
    return {"inputs": used}


def entry_rows(free: dict, flat: dict, dem, index=None) -> list[dict]:
    """Rows of the bulge table (density ``dem``) from the catalog.

    Parameters
    ----------
    free, flat : dict
        The free-surface and the flat-top (DEM-traction baseline) solver entries,
        ``{(variant, tan theta): Dataset}`` (:func:`data.solver_entries`).
    dem : xr.Dataset or None
        The DEM chute fields on (angle, y, z) (:func:`data.chute`); an angle it lacks has no row.
    index : dict, optional
        The catalog index: ``stale`` of a row names the inputs of its entry that the catalog has
        replaced since (``granflow solve --missing`` remakes it).

    Returns
    -------
    list of dict
        By angle, then variant: the layout of ``analysis/free_surface_chute.py``'s rows, the
        errors from the entries' ``dem_metrics``, the time the entry's (both solves).
    """
    import data  # the catalog readers (xarray): only where entries are read

    from granflow.profiles import free_surface_bulge
    from granflow.solver.surface import end_heights

    order = list(GRANULAR_VARIANTS)
    rows = []
    for (variant, angle), ds in sorted(free.items(), key=lambda kv: (kv[0][1], order.index(kv[0][0]))):
        fields = data.dem_angle(dem, angle)
        if fields is None:
            continue
        bulge, low, high = free_surface_bulge(fields)
        h0, h1 = end_heights(ds["h"].values)
        errors = [data.metrics(e) for e in (ds, flat.get((variant, angle)))] if (
            variant, angle) in flat else [data.metrics(ds), {}]
        free_err, base_err = ({"vx": m.get("vx_rel_l2_flowing", np.nan),
                               "transverse": m.get("transverse_rel_l2", np.nan)} for m in errors)
        settings = json.loads(ds.attrs.get("settings", "{}"))
        rows.append({"angle": angle, "variant": variant, "density": "dem", "bulge": h0 - h1,
                     "grid": [settings.get("ny", "?"), settings.get("nz", "?")],
                     "dem_bulge": bulge, "dem_low": low, "dem_high": high, "free": free_err,
                     "base": base_err, "time": float(ds.attrs.get("wall_time_s", np.nan)),
                     "stale": stale_inputs(_entry_inputs(ds), index)})
    return rows


def _judge(r: dict) -> dict:
    """Bulge error, sign, flatness and error ratios of one row (module docstring)."""
    resolved = r["dem_low"] > 0.0
    rel = (r["bulge"] - r["dem_bulge"]) / r["dem_bulge"] if r["dem_bulge"] else np.nan
    ratios = {k: r["free"][k] / r["base"][k] for k in ("vx", "transverse")}
    return {"resolved": resolved, "relative": rel,
            "match": resolved and abs(rel) <= BULGE_TOLERANCE,
            "sign": np.sign(r["bulge"]) == np.sign(r["dem_bulge"]),
            "flat": abs(r["bulge"]) <= FLAT_TOLERANCE, "ratios": ratios,
            "errors_ok": all(v <= ERROR_FACTOR for v in ratios.values())}


def _row(r: dict) -> str:
    head = f"| {r['angle']:.2f} | {r['variant']} | {DENSITY_TITLES.get(r['density'], r['density'])} |"
    dem = f"{r['dem_bulge']:.2f} [{r['dem_low']:.2f}, {r['dem_high']:.2f}]"
    if "error" in r:
        return f"{head} diverged | {dem} | | | | |"
    if r.get("stale"):
        return (f"{head} {r['bulge']:.2f} | {dem} | STALE: made from replaced "
                f"{', '.join(r['stale'])} (`granflow solve --missing`) | | | |")
    j = _judge(r)
    if r["variant"] == "first_order":  # the issue asks it to stay flat, not to match
        verdict = "flat" if j["flat"] else f"not flat (> {FLAT_TOLERANCE:g} d)"
    elif not j["resolved"]:
        verdict = "DEM does not resolve it"
    else:
        verdict = f"{j['relative']:+.0%}, " + ("within" if j["match"] else "outside") + (
            f" {BULGE_TOLERANCE:.0%}") + ("" if j["sign"] else ", wrong sign")
    errors = " / ".join(f"{r['free'][k]:.3f} ({j['ratios'][k]:.2f}x)" for k in ("vx", "transverse"))
    return (f"{head} {r['bulge']:.2f} | {dem} | {verdict} | {errors} | "
            f"{'yes' if j['errors_ok'] else 'no'} | {r['time']:.3g} |")


def _per_angle(rows: list[dict]) -> list[str]:
    """One line per angle: how close the free-surface second-order model gets."""
    lines = []
    for angle in sorted({r["angle"] for r in rows}):
        best = {r["density"]: r for r in rows if r["angle"] == angle
                and r["variant"] == "second_order" and "error" not in r and not r.get("stale")}
        if not best:
            lines.append(f"- tan theta {angle:.2f}: no current second-order free-surface "
                         "solution (it diverged, or its entry is stale).")
            continue
        parts = []
        for density, r in best.items():
            j = _judge(r)
            parts.append(f"{DENSITY_TITLES.get(density, density)}: bulge {r['bulge']:.2f} d "
                         f"against {r['dem_bulge']:.2f} d ({j['relative']:+.0%}), v_x error "
                         f"{r['free']['vx']:.3f} ({j['ratios']['vx']:.2f}x the baseline's), "
                         f"transverse {r['free']['transverse']:.3f} "
                         f"({j['ratios']['transverse']:.2f}x)")
        lines.append(f"- tan theta {angle:.2f}: " + "; ".join(parts) + ".")
    return lines


def first_order_lines(rows: list[dict]) -> list[str]:
    """The issue's "first-order model flat" per density model: at how many angles its |bulge| is
    within :data:`FLAT_TOLERANCE`, and the range of its bulges."""
    parts = []
    for density in dict.fromkeys(r["density"] for r in rows):
        bulges = [r["bulge"] for r in rows if r["variant"] == "first_order"
                  and r["density"] == density and "error" not in r and not r.get("stale")]
        if bulges:
            flat = sum(abs(b) <= FLAT_TOLERANCE for b in bulges)
            parts.append(f"with {DENSITY_TITLES.get(density, density)} flat at {flat} of "
                         f"{len(bulges)} angles (bulge {min(bulges):+.2f} ... {max(bulges):+.2f} d)")
    if not parts:
        return []
    return [f"First-order model (the issue: flat, here |bulge| <= {FLAT_TOLERANCE:g} d): "
            + "; ".join(parts) + ".", ""]


def ingredient_lines(study: dict, index=None) -> list[str]:
    """The one-change-at-a-time table of ``free_surface_ingredients.py`` (stale: named)."""
    stale = stale_inputs(study, index)
    if stale:
        return [f"The ingredient table was computed from other catalog entries than the "
                f"current {', '.join(stale)}: run `python analysis/free_surface_ingredients.py "
                "--json ...` again.", ""]
    lines = ["One ingredient changed at a time (second order, the reference row as above with "
             "DEM phi; `analysis/free_surface_ingredients.py`): the bulge h(0) - h(10 d) and the "
             "drop over the outer 2 d, h(8 d) - h(10 d), beside the DEM's; the DEM's mass "
             "bulge is the difference of the columns' masses between y = 0 and 10 d over the "
             "bulk phi; the DEM's flow through its phi = 0.3 surface is the mass flux "
             "phi (v_z - h' v_y) there, rising and sinking parts, over the extremum of the "
             "streamfunction of its transverse mass flux (zero through the solver's material "
             "surface).", "",
             "| tan theta | change | bulge (d) | h(8) - h(10) (d) | wall time (s) |",
             "|---|---|---|---|---|"]
    for angle, case in sorted(study["angles"].items()):
        dem = case["dem"]
        lines.append(f"| {angle} | DEM | {dem['bulge']:.2f} | {dem['outer_drop']:.2f} | |")
        if "mass_bulge" in dem:
            lines.append(f"| {angle} | DEM mass bulge (no dilation) | {dem['mass_bulge']:.2f} | "
                         "| |")
        if "flux_up" in dem:
            share = [abs(dem[k] / dem["psi_extremum"]) for k in ("flux_up", "flux_down")]
            lines.append(f"| {angle} | DEM secondary flow through its surface, up / down, of "
                         f"the vortex's psi | {share[0]:.0%} / {share[1]:.0%} | | |")
        for name, r in case["rows"].items():
            if "error" in r:
                lines.append(f"| {angle} | {name} | diverged | | |")
                continue
            lines.append(f"| {angle} | {name} | {r['bulge']:.2f} | {r['outer_drop']:.2f} | "
                         f"{r['wall_time_s']:.3g} |")
    exponents = {a: n2_exponent(case["rows"]) for a, case in sorted(study["angles"].items())}
    found = {a: p for a, p in exponents.items() if p is not None}
    if found:
        lines += ["", "Scaling with N2 (mu2 and mu3 scaled together by c, uniform phi, under "
                  "which N2 = 0 is flat): bulge ~ c^p with p = " + ", ".join(
                      f"{p:.2f} at tan theta {a}" for a, p in found.items())
                  + " (least squares in log-log; 1: linear, as the thin-layer asymptotics of a "
                  "second-order fluid has it)."]
    return lines + [""]


def n2_exponent(rows: dict) -> float | None:
    """Exponent ``p`` of ``bulge ~ c^p`` over the rows ``uniform phi`` (c = 1) and
    ``uniform phi, f2, f3 x c``; None with fewer than two usable rows."""
    points = [(1.0, rows.get("uniform phi", {}).get("bulge"))]
    points += [(float(name.rsplit("x ", 1)[1]), r.get("bulge")) for name, r in rows.items()
               if name.startswith("uniform phi, f2, f3 x ")]
    points = [(c, b) for c, b in points if b is not None and b > 0.0]
    if len(points) < 2:
        return None
    c, b = np.log(np.array(points)).T
    return float(np.polyfit(c, b, 1)[0])


def free_surface_section(table: dict | None, ingredients: dict | None = None,
                         index=None, entries: list[dict] | None = None) -> list[str]:
    """The REPORT.md section of the free-surface mode.

    Parameters
    ----------
    table : dict or None
        What ``analysis/free_surface_chute.py --json`` wrote; None: the section says how to
        make it.  With ``entries`` only its rows of the other density models are shown.
    ingredients : dict, optional
        What ``analysis/free_surface_ingredients.py --json`` wrote.
    index : dict, optional
        The catalog index (:func:`granflow.catalog.load_index`): a table computed from other
        entries than these is reported as stale instead of shown.
    entries : list of dict, optional
        The rows of the catalog's free-surface entries (:func:`entry_rows`).

    Returns
    -------
    list of str
        Markdown lines.
    """
    lines = ["## The free surface: h(y) predicted under a traction-free top", ""]
    command = "`python analysis/free_surface_chute.py --json paper_figures/out/free_surface_chute.json`"
    rows, note = list(entries or []), []
    if table is None:
        note = [f"No free-surface table of the analysis script: run {command} (about 8 "
                "cpu-minutes)" + (" for the rows with phi averaged over y." if rows else "."), ""]
    elif stale_inputs(table, index):
        note = [f"The free-surface table was computed from other catalog entries than the "
                f"current {', '.join(stale_inputs(table, index))}: run {command} again.", ""]
    else:
        rows += [{"grid": table.get("grid", ["?", "?"]), **r} for r in table["rows"]
                 if not entries or r["density"] != "dem"]
    if not rows:
        return lines + note
    grids = " and ".join(sorted({f"{r['grid'][0]} x {r['grid'][1]}" for r in rows}))
    lines += [(f"Steady solves on {grids} cells with the catalog's calibration and the DEM's "
               "Theta: the flat top under the DEM traction (the baseline), then the surface h(y) "
               "solved for under a traction-free top, rho = rho_s phi carried with each column "
               "(DEM phi: the catalog's entries solver_free_surface_<variant>_t<angle>, errors "
               "from their dem_metrics) or averaged over y at each height (phi mean over y, "
               "under which a first-order fluid stays flat; analysis/free_surface_chute.py).  "
               "Bulge: h(0) - h(10 d), the solver's from the end columns (h even about each "
               "end).  The DEM's surface: at each y the highest point of its 0.25 d grid with "
               "phi > 0.3; its range: the bulges of the contours of phi - 2 se and phi + 2 se, se "
               "the standard error of the time average from its averaging blocks (resolved to "
               "the grid's 0.25 d).  Errors: "
               "relative L2 of v_x in the flowing zone and of the transverse velocity against "
               "the DEM, with the ratio to the DEM-traction baseline's.  The issue asks for the "
               f"bulge within {BULGE_TOLERANCE:.0%} of the DEM's, of its sign, where the DEM "
               "resolves it, the first-order model flat, and errors at most "
               f"{ERROR_FACTOR:g}x the baseline's."), "",
              "| tan theta | variant | density | bulge solver (d) | bulge DEM (d) [range] | "
              "bulge vs DEM | e_vx / e_t (x baseline) | errors <= "
              f"{ERROR_FACTOR:g}x | wall time (s) |",
              "|---|---|---|---|---|---|---|---|---|"]
    lines += [_row(r) for r in rows] + [""] + note
    lines += ["How close the chute gets to fully predictive per angle (the second-order model "
              "with the surface predicted; phi and Theta are still the DEM's here: with both "
              "predicted too, see the fully predictive chute in the Theta-closure section):", ""]
    lines += _per_angle(rows) + [""] + first_order_lines(rows)
    if ingredients:
        lines += ingredient_lines(ingredients, index)
    return lines
