"""The free-surface section of REPORT.md (paper_figures/report_free_surface.py) on SYNTHETIC
tables in the layout analysis/free_surface_chute.py writes: verdicts against the issue's
thresholds computed by hand, stale tables refused, a missing table named with its command."""

from __future__ import annotations

from types import SimpleNamespace

import pytest


@pytest.fixture(scope="module")
def section(figure_module):
    return figure_module("report_free_surface")


def row(angle, variant, density, bulge, dem=(1.0, 0.75, 1.25), free=(0.1, 0.6),
        base=(0.08, 0.5)):
    return {"angle": angle, "variant": variant, "density": density, "bulge": bulge,
            "dem_bulge": dem[0], "dem_low": dem[1], "dem_high": dem[2], "time": 3.0,
            "free": {"vx": free[0], "transverse": free[1]},
            "base": {"vx": base[0], "transverse": base[1]}, "base_time": 9.0}


def table(rows):
    return {"grid": [20, 40], "densities": ["dem", "uniform"], "rows": rows,
            "inputs": {"calibration": {"entry": "calibration_quick", "sha256": "c1"},
                       "dem": {"0.60": {"entry": "inclined_chute_t0.60", "sha256": "d1"}}}}


def lines_of(section, rows, **kw):
    return section.free_surface_section(table(rows), **kw)


def test_verdicts_follow_the_issue_thresholds(section):
    rows = [row(0.6, "second_order", "dem", 0.75),  # -25 %: within
            row(0.6, "second_order", "uniform", 0.65),  # -35 %: outside
            row(0.6, "mu2_zero", "dem", -0.3),  # wrong sign
            row(0.6, "first_order", "uniform", 0.01),  # flat
            row(0.6, "first_order", "dem", -0.46),  # not flat
            row(0.47, "second_order", "dem", 0.6, dem=(0.5, 0.0, 0.75)),  # DEM range reaches 0
            row(0.6, "mu3_zero", "dem", 1.0, free=(0.2, 0.6))]  # e_vx 2.5x the baseline's
    text = lines_of(section, rows)
    body = [line for line in text if line.startswith("| 0.")]
    assert len(body) == len(rows)
    assert "-25%, within 30%" in body[0] and "| yes |" in body[0]
    assert "-35%, outside 30%" in body[1]
    assert "wrong sign" in body[2]
    assert "flat" in body[3] and "not flat" not in body[3]
    assert "not flat (> 0.25 d)" in body[4]
    assert ("with DEM phi flat at 0 of 1 angles (bulge -0.46 ... -0.46 d); with phi mean over y "
            "flat at 1 of 1 angles (bulge +0.01 ... +0.01 d).") in " ".join(text)
    assert "DEM does not resolve it" in body[5]
    assert "0.200 (2.50x)" in body[6] and "| no |" in body[6]
    summary = next(line for line in text if line.startswith("- tan theta 0.60"))
    assert "bulge 0.75 d against 1.00 d (-25%)" in summary and "1.25x the baseline's" in summary


def test_a_diverged_row_and_the_ingredients_table(section):
    rows = [row(0.6, "second_order", "dem", 0.9), {**row(0.6, "mu2_zero", "dem", 0.0),
                                                   "error": "Newton stopped"}]
    study = {"inputs": table([])["inputs"], "angles": {"0.60": {
        "dem": {"bulge": 2.5, "outer_drop": 1.5, "mass_bulge": 2.25, "flux_up": 0.04,
                "flux_down": -0.05, "psi_extremum": 0.125},
        "rows": {"reference": {"bulge": 0.94, "outer_drop": 0.09, "wall_time_s": 13.0},
                 "grid 40x80": {"error": "Newton stopped"}}}}}
    text = "\n".join(lines_of(section, rows, ingredients=study))
    assert "| 0.60 | mu2_zero | DEM phi | diverged |" in text
    assert "| 0.60 | DEM | 2.50 | 1.50 | |" in text
    assert "| 0.60 | DEM mass bulge (no dilation) | 2.25 | | |" in text
    assert "of the vortex's psi | 32% / 40% |" in text
    assert "| 0.60 | reference | 0.94 | 0.09 | 13 |" in text
    assert "| 0.60 | grid 40x80 | diverged |" in text


def test_n2_exponent_is_the_log_log_slope(section):
    r = lambda b: {"bulge": b, "outer_drop": 0.1, "wall_time_s": 1.0}  # noqa: E731
    rows = {"uniform phi": r(0.8), "uniform phi, f2, f3 x 0.5": r(0.4),
            "uniform phi, f2, f3 x 1.5": r(1.2), "reference": r(3.0)}
    assert section.n2_exponent(rows) == pytest.approx(1.0, abs=1e-12)
    rows["uniform phi, f2, f3 x 1.5"] = r(0.8 * 1.5**2)
    rows["uniform phi, f2, f3 x 0.5"] = r(0.8 * 0.5**2)
    assert section.n2_exponent(rows) == pytest.approx(2.0, abs=1e-12)
    assert section.n2_exponent({"uniform phi": {"bulge": 0.8}}) is None
    study = {"inputs": table([])["inputs"], "angles": {"0.60": {
        "dem": {"bulge": 2.5, "outer_drop": 1.5}, "rows": rows}}}
    assert "p = 2.00 at tan theta 0.60" in "\n".join(section.ingredient_lines(study))


def test_stale_or_missing_tables_are_named(section):
    index = {"calibration_quick": SimpleNamespace(sha256="c1"),
             "inclined_chute_t0.60": SimpleNamespace(sha256="changed")}
    text = "\n".join(lines_of(section, [row(0.6, "second_order", "dem", 0.9)], index=index))
    assert "other catalog entries than the current inclined_chute_t0.60" in text
    assert "| 0.60 |" not in text
    study = {"inputs": table([])["inputs"], "angles": {}}
    assert "ingredient table was computed from other" in "\n".join(
        section.ingredient_lines(study, index))
    current = {**index, "inclined_chute_t0.60": SimpleNamespace(sha256="d1")}
    assert "| 0.60 |" in "\n".join(lines_of(section, [row(0.6, "second_order", "dem", 0.9)],
                                            index=current))
    assert "free_surface_chute.py --json" in "\n".join(section.free_surface_section(None))


def _entry(h, vx, transverse, calibration="c1"):
    """A SYNTHETIC free-surface (or, with h None, flat-top) solver entry."""
    import json

    import numpy as np
    import xarray as xr

    metrics = json.dumps({"vx_rel_l2_flowing": vx, "transverse_rel_l2": transverse})
    ds = xr.Dataset(attrs={"dem_metrics": metrics, "wall_time_s": 4.5, "dem_entry":
                           "inclined_chute_t0.60", "dem_sha256": "d1",
                           "calibration_entry": "calibration_quick",
                           "calibration_sha256": calibration,
                           "settings": json.dumps({"ny": np.size(h), "nz": 40})})
    return ds if h is None else ds.assign(h=("y", h))


def test_rows_from_the_catalog_entries_against_a_hand_computed_bulge(section):
    import numpy as np
    import xarray as xr

    # SYNTHETIC DEM fields: phi = 0.6 up to 4.0 d at y = 0 and to 3.0 d at y = 10 (bulge 1.0 d)
    y, z = np.array([0.0, 5.0, 10.0]), np.arange(0.0, 6.0, 0.25)
    top = np.array([4.0, 3.5, 3.0])
    phi = np.where(z[None, :] <= top[:, None] + 1e-9, 0.6, 0.0)[None]
    dem = xr.Dataset({"phi": (("angle", "y", "z"), phi),
                      "phi_se": (("angle", "y", "z"), np.full(phi.shape, 0.01))},
                     coords={"angle": [0.6], "y": y, "z": z})
    yc = np.arange(20) * 0.5 + 0.25  # the solver's cell columns; h even about y = 0 and 10 d
    h = 20.0 + 0.4 * np.cos(np.pi * yc / 10.0)  # bulge 0.8 d
    free = {("second_order", 0.6): _entry(h, 0.2, 0.6), ("first_order", 0.6): _entry(h, 0.2, 0.6)}
    flat = {("second_order", 0.6): _entry(None, 0.1, 0.5)}
    index = {"calibration_quick": SimpleNamespace(sha256="c1"),
             "inclined_chute_t0.60": SimpleNamespace(sha256="d1")}
    rows = section.entry_rows(free, flat, dem, index)
    assert [r["variant"] for r in rows] == ["second_order", "first_order"]
    r = rows[0]
    assert r["bulge"] == pytest.approx(0.8, abs=2e-3)
    assert (r["dem_bulge"], r["dem_low"], r["dem_high"]) == (1.0, 1.0, 1.0)
    assert r["free"] == {"vx": 0.2, "transverse": 0.6} and r["stale"] == []
    assert np.isnan(rows[1]["base"]["vx"])  # no flat-top first-order entry: no ratio
    text = section.free_surface_section(None, index=index, entries=rows)
    body = [line for line in text if line.startswith("| 0.60")]
    assert "| 0.80 | 1.00 [1.00, 1.00] | -20%, within 30% |" in body[0]
    assert "0.200 (2.00x) / 0.600 (1.20x) | no | 4.5 |" in body[0]
    assert "not flat" in body[1] and "| no |" in body[1]
    assert any("for the rows with phi averaged over y" in line for line in text)
    assert ("First-order model (the issue: flat, here |bulge| <= 0.25 d): with DEM phi flat at 0 "
            "of 1 angles (bulge +0.80 ... +0.80 d).") in text
    recalibrated = {**index, "calibration_quick": SimpleNamespace(sha256="c2")}
    stale = section.entry_rows(free, flat, dem, recalibrated)
    text = section.free_surface_section(None, index=recalibrated, entries=stale)
    body = [line for line in text if line.startswith("| 0.60")]
    assert len(body) == 2
    assert all("STALE: made from replaced calibration_quick" in line for line in body)
    assert "- tan theta 0.60: no current second-order free-surface solution" in "\n".join(text)
