"""analysis/theta_sensitivity.py: the tolerance interpolation against hand-computed crossings on
SYNTHETIC error curves, and the ln Theta offset on the catalog's tan 0.60 chute problem
against a plain numpy mask of DEM v_x; its REPORT lines (paper_figures/report_theta_closure.py)
on a SYNTHETIC table."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ANALYSIS = Path(__file__).resolve().parent.parent / "analysis"


@pytest.fixture(scope="module")
def script():
    if str(ANALYSIS) not in sys.path:  # the script imports its sibling free_surface_chute
        sys.path.insert(0, str(ANALYSIS))
    spec = importlib.util.spec_from_file_location("analysis_theta_sensitivity",
                                                  ANALYSIS / "theta_sensitivity.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_tolerance_is_the_linear_crossing_of_the_limit(script):
    offsets = [0.05, 0.1, 0.2, 0.4]
    # errors 0.1 + 0.5 eps: 2x the baseline 0.1 at eps = 0.2 exactly, at a grid point
    line = [0.1 + 0.5 * e for e in [0.0, *offsets]]
    assert script.tolerance(offsets, line, 0.2) == pytest.approx(0.2)
    # a crossing between 0.1 (0.15) and 0.2 (0.25): 0.1 + (0.2 - 0.15) / (0.25 - 0.15) * 0.1
    kinked = [0.1, 0.12, 0.15, 0.25, 0.4]
    assert script.tolerance(offsets, kinked, 0.2) == pytest.approx(0.15)
    # an error that falls first (the best offset is not zero) crosses later
    dip = [0.1, 0.07, 0.05, 0.12, 0.3]
    assert script.tolerance(offsets, dip, 0.2) == pytest.approx(0.2 + 0.2 * 0.08 / 0.18)
    assert script.tolerance(offsets, [0.1, 0.11, 0.12, 0.13, 0.19], 0.2) is None
    # a diverged solve (infinite error) bounds the tolerance by the last converged offset
    assert script.tolerance(offsets, [0.1, 0.15, 0.18, np.inf, 0.3], 0.2) == pytest.approx(0.1)


@pytest.fixture(scope="module")
def chute_problem():
    from granflow import catalog
    from granflow.solver.api import build_problem
    from granflow.solver.settings import SolverSettings
    from granflow.workflow import parameter_functions

    inputs = catalog.chute_fields(angles=[0.60]).isel(angle=0).load()
    return inputs, build_problem(inputs, 0.60, SolverSettings(), parameter_functions("paper"))


def test_offset_shifts_ln_theta_in_its_region_only(script, chute_problem):
    from granflow.solver.api import sample_inputs

    inputs, prob = chute_problem
    masks = script.region_masks(inputs, prob)
    vx_c = sample_inputs(inputs, ("v_x",), *prob.grid.points("c"))["v_x"]
    flowing = vx_c > script.LAYER_FRACTION * vx_c.max()
    assert 0 < flowing.sum() < flowing.size
    np.testing.assert_array_equal(masks["flowing"].c, flowing)
    np.testing.assert_array_equal(masks["creeping"].c, ~flowing)
    for where in ("c", "fy", "fz"):
        total = sum(getattr(masks[r], where) for r in ("flowing", "creeping"))
        np.testing.assert_array_equal(total, 1.0)
        np.testing.assert_array_equal(getattr(masks["all"], where), 1.0)
    shifted = script.offset_theta(prob, masks["flowing"], 0.3)
    ratio = shifted.theta.c / prob.theta.c
    np.testing.assert_allclose(ratio[flowing], np.exp(0.3), rtol=1e-14)
    np.testing.assert_array_equal(ratio[~flowing], 1.0)
    # mu1 = f1(I) Theta^-p1: the offset is mu1 times exp(-p1 eps) at every I in the layer
    I = np.array([1e-3, 1e-2])
    inside = tuple(np.argwhere(flowing)[0])
    mu_0 = prob.law.params.mu(I, prob.theta.c[inside])[0]
    mu_1 = prob.law.params.mu(I, shifted.theta.c[inside])[0]
    np.testing.assert_allclose(mu_1, mu_0 * np.exp(-prob.law.params.p1 * 0.3), rtol=1e-12)


@pytest.fixture(scope="module")
def section(figure_module):
    return figure_module("report_theta_closure")


def sensitivity_table(sha="c1"):
    tol = {"all +": 0.2, "all -": 0.6, "flowing +": 0.25, "flowing -": None,
           "creeping +": 0.7, "creeping -": None}
    row = lambda a, t: {"angle": a, "baseline": 0.1, "best": {"offset": -0.2, "error": 0.025},  # noqa: E731
                        "tolerance": tol | t, "errors": {}}
    return {"offsets": [0.1, 0.2, 0.4, 0.8], "factor": 2.0, "grid": [20, 40], "p1": 1 / 6,
            "p2": 1 / 6, "layer_fraction": 0.1,
            "rows": [row(0.47, {"all +": 0.05}), row(0.55, {}), row(0.60, {"all +": 0.15})],
            "inputs": {"calibration": {"entry": "cal", "sha256": sha}, "dem": {}}}


def test_sensitivity_lines_bound_the_goal_angles_and_name_stale_inputs(section):
    index = {"cal": SimpleNamespace(sha256="c1")}
    closure = {"angle": 0.55, "alone_mean_log": 0.3, "alone_rms_log": 0.5,
               "closure": {"theta_mean_log": 1.2, "theta_rms_log": 1.7}}
    text = "\n".join(section.sensitivity_lines(sensitivity_table(), [closure], index))
    assert ("| 0.55 | 0.1 | -0.2 (0.025) | +0.20 / -0.60 | +0.25 / beyond -0.8 | "
            "+0.70 / beyond -0.8 | +0.30 / 0.50 | +1.20 / 1.70 |") in text
    # the least over tan >= 0.50 (0.55 and 0.60): +0.15, not 0.47's +0.05
    assert "uniform error of ln Theta from -0.60 to +0.15" in text
    assert "creeping zone alone: beyond -0.8 to +0.70" in text
    assert "mean error there is +1.20 to +1.20" in text
    assert f"mu1 {np.exp(0.2 / 6) - 1:+.1%}" in text and "4.0-4.0x smaller" in text
    assert "Diverged" not in text
    table = sensitivity_table()
    table["rows"][1]["diverged"] = ["all +0.8: no convergence"]
    assert ("Diverged (counted as beyond the goal): tan 0.55 all +0.8: no convergence."
            in "\n".join(section.sensitivity_lines(table, [closure], index)))
    stale = "\n".join(section.sensitivity_lines(sensitivity_table("c0"), [], index))
    assert "other entries than the current cal" in stale and "| 0.55 |" not in stale
    assert "analysis/theta_sensitivity.py --json" in "\n".join(section.sensitivity_lines(None, []))
