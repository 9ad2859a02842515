"""The Theta-closure section of REPORT.md (paper_figures/report_theta_closure.py) on SYNTHETIC
tables and rows: verdicts against the issue's thresholds computed by hand, a planar table of
other entries refused, a missing table named with its command; the fully predictive chute's
table (issues #18 and #19) likewise, and its absence named with the command."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest


@pytest.fixture(scope="module")
def section(figure_module):
    return figure_module("report_theta_closure")


def planar_table():
    rec = lambda mode, rms, w2: {"candidate": "energy", "geometry": "concave",  # noqa: E731
                                 "mode": mode, "planes": 161, "rms_log": rms, "rms_z": 1.0,
                                 "run": "all", "within_1se": 0.5, "within_2se": w2}
    creeping = lambda mode, rms: rec(mode, rms, 0.3) | {  # noqa: E731
        "geometry": "shear_gravity", "planes": 225, "run": "creeping"}
    return {"geometries": [rec("fit", 0.0962, 0.7453), rec("logo", 0.108, 0.689)],
            "creeping": [creeping("fit", 0.2913), creeping("logo", 0.436)],
            "packing": [], "energy": {"a": [0.486, -0.803, -3.2], "b": [-0.381, -0.958],
                                      "objective": "profile"},
            "theta_range": [1e-5, 0.03],
            "inputs": {"planar": {"concave_G0.005": {"entry": "concave_G0.005", "sha256": "p1"}}}}


def entry(sha, kind="dem_fields", geometry="concave"):
    return SimpleNamespace(sha256=sha, kind=kind, geometry=geometry, excluded="")


def run(vx, decay, vortex=1.0, rms=1.0):
    return {"vx_rel_l2_flowing": vx, "transverse_rel_l2": 0.5, "vortex_centre_distance": vortex,
            "pressure_rms_rel_bottom": 0.05, "decay": decay, "theta_rms_log": rms,
            "phi_rms": 0.03, "wall_time_s": 90.0, "converged": 1}


def chute_row(angle, vx, decay, vortex=1.0):
    return {"angle": angle, "dem_decay": 2.0, "alone_rms_log": 0.5, "outer": 25,
            "grid": (20, 40), "baseline": run(0.1, 2.0, 0.5, 0.0),
            "closure": run(vx, decay, vortex, 1.5),
            "worst": {"y": 1.25, "z": 3.0, "height": 18.5, "log_ratio": 2.0, "dem": 1e-7}}


def test_planar_table_rendered_while_its_entries_are_current(section):
    index = {"concave_G0.005": entry("p1")}
    text = "\n".join(section.planar_lines(planar_table(), index))
    assert "| energy | concave | 161 | 0.0962 | 0.108 | 75 % | 69 % |" in text
    assert "| energy | shear_gravity | 225 | 0.291 | 0.436 |" in text
    assert "(the one the chute uses, its profile fit)" in text
    assert "spans 1e-05 to 0.03" in text


def test_planar_table_of_changed_or_missing_entries_is_refused(section):
    for index in ({"concave_G0.005": entry("p2")},
                  {"concave_G0.005": entry("p1"), "concave_G0.010": entry("p3")}):
        text = "\n".join(section.planar_lines(planar_table(), index))
        assert "other planar entries" in text and "| energy |" not in text
    text = "\n".join(section.planar_lines(None))
    assert "analysis/theta_closure.py --json" in text


def test_planar_table_of_another_objective_is_refused(section):
    """A table whose energy closure is not the chute's fit (or predates the objective: the
    balance fit) names both fits and the command, and shows no row."""
    index = {"concave_G0.005": entry("p1")}
    for energy in ({"a": [0.0] * 3, "b": [0.0] * 2, "objective": "balance"},
                   {"a": [0.0] * 3, "b": [0.0] * 2}):
        table = planar_table() | {"energy": energy}
        text = "\n".join(section.planar_lines(table, index))
        assert "is the balance fit, the chute's is the profile fit" in text
        assert "| energy |" not in text and "analysis/theta_closure.py --json" in text


def test_verdicts_follow_the_issues_thresholds(section):
    # v_x 0.2 / 0.1 = 2.0x: met (at the limit); 0.21: missed; decay 1.5 / 2.0 = -25 %: met,
    # 1.49: missed; vortex 2.0 d: met, 2.1: missed; at 0.47 the v_x goal does not apply
    rows = [chute_row(0.47, 0.5, 2.0), chute_row(0.50, 0.2, 1.5, 2.0),
            chute_row(0.55, 0.21, 1.49, 2.1)]
    text = "\n".join(section.chute_lines(rows))
    assert ("- tan theta 0.47, Theta closure: v_x error 5.00x the baseline's (no goal here); "
            "vortex met") in text
    assert ("- tan theta 0.50, Theta closure: v_x error 2.00x the baseline's: met; vortex met; "
            "decay length -25%: met.") in text
    assert ("- tan theta 0.55, Theta closure: v_x error 2.10x the baseline's: MISSED; vortex "
            "MISSED; decay length -26%: MISSED.") in text
    assert "planar wall law" not in "\n".join(text.splitlines()[4:])  # no wall-law entry
    assert "| 0.50 | DEM Theta, phi | 0.1 | 0.5 | 0.5 | 0.05 | 2 (2) | DEM (input) |" in text
    assert "rms ln Theta 0.50-0.50; coupled, by 1.50-1.50" in text
    assert "At 3 of 3 angles the largest error lies in the lowest third" in text


def test_the_wall_law_run_gets_its_row_and_verdict(section):
    """A row with the planar-wall-law run: its line in the table and its own verdict, judged
    against the same baseline (0.3 / 0.1 = 3x: missed; decay 2.1 / 2.0: +5 %, met)."""
    row = chute_row(0.60, 0.25, 1.6) | {"wall": run(0.3, 2.1, 1.2, 1.4)}
    text = "\n".join(section.chute_lines([row]))
    assert ("| 0.60 | Theta closure, planar wall law at the base | 0.3 | 0.5 | 1.2 | 0.05 | "
            "2.1 (2) | 1.4 | 0.03 |") in text
    assert ("- tan theta 0.60, Theta closure, planar wall law at the base: v_x error 3.00x the "
            "baseline's: MISSED; vortex met; decay length +5%: met.") in text
    assert "- tan theta 0.60, Theta closure: v_x error 2.50x" in text


def test_no_closure_entry_names_the_command(section):
    assert "granflow solve --angle A --theta closure --register" in "\n".join(
        section.chute_lines([]))


def predictive_run(vx, bulge, decay, vortex=1.0, surface_vx=2.0):
    return {"vx": vx, "transverse": 0.6, "bulge": bulge, "vortex": [4.0, 18.0],
            "vortex_distance": vortex, "dem_vortex": [5.0, 17.5], "decay": decay,
            "surface_vx": surface_vx, "wall_time_s": 70.0, "converged": 1}


def predictive_row(angle, vx, bulge, decay, vortex=1.0):
    return {"angle": angle, "outer": 23, "grid": (20, 40),
            "dem": {"bulge": 1.0, "bulge_range": (0.75, 1.25), "decay": 2.0, "surface_vx": 2.5},
            "runs": {"DEM Theta, phi; free surface": predictive_run(0.1, 0.9, 2.1),
                     "Theta closure; DEM traction": predictive_run(0.15, np.nan, 1.8),
                     "Theta closure; free surface": predictive_run(vx, bulge, decay, vortex)}}


def test_fully_predictive_verdicts_follow_the_goals(section):
    # v_x 0.2 / 0.1 = 2.0x: met, 0.21: missed; bulge 1.25 / 1.0 = +25 %: met, 0.69: -31 %,
    # missed; decay 1.5 / 2.0 = -25 %: met, 2.52: +26 %, missed; vortex 2.0: met, 2.1: missed
    text = "\n".join(section.predictive_lines([predictive_row(0.50, 0.2, 1.25, 1.5, 2.0),
                                               predictive_row(0.60, 0.21, 0.69, 2.52, 2.1)]))
    assert ("- tan theta 0.50: v_x error 0.2 (2.00x the DEM-Theta free surface's: met; 1.33x "
            "the Theta closure's under the DEM traction), transverse 0.6; bulge 1.25 d against 1 d (+25 %: met); vortex centre 2.00 d off "
            "(met); decay length -25 % (met); surface v_x -20 %; 23 outer iterations.") in text
    assert ("- tan theta 0.60: v_x error 0.21 (2.10x the DEM-Theta free surface's: MISSED; "
            "1.40x the Theta closure's under the DEM traction), transverse 0.6; bulge 0.69 d against 1 d (-31 %: MISSED); vortex centre 2.10 d off "
            "(MISSED); decay length +26 % (MISSED)") in text
    assert "| 0.50 | DEM | | | 1 [0.75, 1.25] | (5.00, 17.50) | 2 | 2.5 | | |" in text
    assert ("| 0.50 | Theta closure; DEM traction | 0.15 | 0.6 | flat top | (4.00, 18.00), "
            "1.00 | 1.8 | 2 | 70 | 1 |") in text
    assert text.count("| 0.60 |") == 4


def test_no_fully_predictive_entry_names_the_command(section):
    text = "\n".join(section.predictive_lines([]))
    assert "granflow solve --missing" in text and "--top free_surface" in text
