"""The free-surface section of REPORT.md (paper_figures/report_free_surface.py) on SYNTHETIC
tables in the layout analysis/free_surface_chute.py writes: verdicts against the issue's
thresholds computed by hand, stale tables refused, a missing table named with its command."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

FIGDIR = Path(__file__).resolve().parent.parent / "paper_figures"


@pytest.fixture(scope="module")
def section():
    if str(FIGDIR) not in sys.path:
        sys.path.insert(0, str(FIGDIR))
    import report_free_surface

    return report_free_surface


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
