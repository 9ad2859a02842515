"""The free-surface section of REPORT.md (issue #19): the predicted surface against the DEM's.

:func:`free_surface_section` renders the table that ``analysis/free_surface_chute.py --json``
writes (per angle, variant and density model: the solver's bulge ``h(0) - h(10 d)``, the DEM's
with its range, the errors of v_x and of the transverse velocity against the DEM-traction
baseline, the cost) and, where given, the one-change-at-a-time table of
``analysis/free_surface_ingredients.py --json``.  It judges what the issue asks: the bulge within
:data:`BULGE_TOLERANCE` of the DEM's wherever the DEM resolves it (the range of its phi -+ 2 se
contours excludes zero), of the DEM's sign; the first-order model flat (within
:data:`FLAT_TOLERANCE`, the DEM surface's own grid spacing); the velocity errors at most
:data:`ERROR_FACTOR` times the baseline's.  A table computed from other catalog entries than
the catalog's current ones (sha256) is named as such, never shown as current.

Commands that make the tables (about 8 and 4 cpu-minutes)::

    python analysis/free_surface_chute.py --json paper_figures/out/free_surface_chute.json
    python analysis/free_surface_ingredients.py --json paper_figures/out/free_surface_ingredients.json
"""

from __future__ import annotations

import numpy as np

#: Largest relative difference of the bulge from the DEM's that counts as a match (the issue's).
BULGE_TOLERANCE = 0.30
#: Largest |bulge| (d) of the first-order model that counts as flat: the DEM surface's spacing.
FLAT_TOLERANCE = 0.25
#: Largest ratio of a free-surface velocity error to the DEM-traction baseline's (the issue's).
ERROR_FACTOR = 1.5
DENSITY_TITLES = {"dem": "DEM phi", "uniform": "phi mean over y"}


def _stale(table: dict, index) -> list[str]:
    """Entries of ``table``'s inputs that the catalog ``index`` lacks or holds changed."""
    if index is None:
        return []
    inputs = table.get("inputs", {})
    used = [inputs.get("calibration", {})] + list(inputs.get("dem", {}).values())
    return sorted(u.get("entry", "?") for u in used
                  if u.get("entry") not in index or index[u["entry"]].sha256 != u.get("sha256"))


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
                and r["variant"] == "second_order" and "error" not in r}
        if not best:
            lines.append(f"- tan theta {angle:.2f}: the second-order free-surface solve diverged.")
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


def ingredient_lines(study: dict, index=None) -> list[str]:
    """The one-change-at-a-time table of ``free_surface_ingredients.py`` (stale: named)."""
    stale = _stale(study, index)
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
                         index=None) -> list[str]:
    """The REPORT.md section of the free-surface mode.

    Parameters
    ----------
    table : dict or None
        What ``analysis/free_surface_chute.py --json`` wrote; None: the section says how to
        make it.
    ingredients : dict, optional
        What ``analysis/free_surface_ingredients.py --json`` wrote.
    index : dict, optional
        The catalog index (:func:`granflow.catalog.load_index`): a table computed from other
        entries than these is reported as stale instead of shown.

    Returns
    -------
    list of str
        Markdown lines.
    """
    lines = ["## The free surface: h(y) predicted under a traction-free top", ""]
    command = "`python analysis/free_surface_chute.py --json paper_figures/out/free_surface_chute.json`"
    if table is None:
        return lines + [f"No free-surface table: run {command} (about 8 cpu-minutes).", ""]
    stale = _stale(table, index)
    if stale:
        return lines + [f"The free-surface table was computed from other catalog entries than "
                        f"the current {', '.join(stale)}: run {command} again.", ""]
    ny, nz = table.get("grid", ("?", "?"))
    lines += [(f"Steady solves on {ny} x {nz} cells with the catalog's calibration and the DEM's "
               "Theta: the flat top under the DEM traction (the baseline), then the surface h(y) "
               "solved for under a traction-free top, rho = rho_s phi carried with each column "
               "(DEM phi) or averaged over y at each height (phi mean over y, under which a "
               "first-order fluid stays flat).  Bulge: h(0) - h(10 d); the DEM's from its "
               "phi = 0.3 contour, with the contours of phi -+ 2 se as its range.  Errors: "
               "relative L2 of v_x in the flowing zone and of the transverse velocity against "
               "the DEM, with the ratio to the DEM-traction baseline's.  The issue asks for the "
               f"bulge within {BULGE_TOLERANCE:.0%} of the DEM's, of its sign, where the DEM "
               "resolves it, the first-order model flat, and errors at most "
               f"{ERROR_FACTOR:g}x the baseline's."), "",
              "| tan theta | variant | density | bulge solver (d) | bulge DEM (d) [range] | "
              "bulge vs DEM | e_vx / e_t (x baseline) | errors <= "
              f"{ERROR_FACTOR:g}x | wall time (s) |",
              "|---|---|---|---|---|---|---|---|---|"]
    lines += [_row(r) for r in table["rows"]] + [""]
    lines += ["How close the chute gets to fully predictive per angle (the second-order model "
              "with the surface predicted; phi and Theta are still the DEM's, so with Theta "
              "predicted as well phi stays the one DEM input):", ""]
    lines += _per_angle(table["rows"]) + [""]
    if ingredients:
        lines += ingredient_lines(ingredients, index)
    return lines
