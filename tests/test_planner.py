"""The run planner (granflow.planner, ``granflow plan``): its arithmetic against a planted
measurement, its held-back prediction of a whole window's error from the first half, and its
refusals."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from datasets import independent_frames

from granflow.cli import main
from granflow.coarse import coarse_grain_average
from granflow.coarse.files import open_trajectory
from granflow.convergence import error_against_time
from granflow.planner import measurement_record, parse_target, predicted_se
from granflow.scenes import make_scene

RUNS = Path(os.environ.get("GRANFLOW_RUNS", Path(__file__).resolve().parent.parent / "runs"))


def held_back_ratios(traj, n_blocks=32):
    """Predicted over measured whole-window error of v_x, P and Theta at the points where the
    law held on the first half of ``traj``: the law from the first half's measurement record,
    the measured error from the time average of the whole window."""
    n = traj.sizes["frame"]
    half = error_against_time(traj.isel(frame=slice(0, n // 2)), n_blocks=n_blocks)
    record = measurement_record("half", half, traj.attrs)
    full = coarse_grain_average(traj, n_blocks=n_blocks)
    t_full = float(traj.sim_time[-1] - traj.sim_time[0])
    ratios = []
    for q in ("v_x", "P", "Theta"):
        for p in record["quantities"][q]:
            if not p["ok"]:
                continue
            where = {"z": p["z"], **({"y": p["y"]} if "y" in p else {})}
            measured = float(full[f"{q}_se"].sel(where))
            ratios.append(predicted_se(p, record["t_ref"], t_full) / measured)
    return np.array(ratios)


def test_first_half_predicts_the_whole_window_error_of_independent_frames():
    ratios = held_back_ratios(independent_frames(seed=11))
    assert ratios.size >= 9
    # each error is estimated from 32 block means (scatter ~19 %): a factor 1.5 is ~2 sigma
    assert np.mean((ratios > 1 / 1.5) & (ratios < 1.5)) >= 0.9, ratios
    assert 0.85 < np.median(ratios) < 1.18, ratios


@pytest.mark.slow
@pytest.mark.parametrize("label", [
    "simple_shear_V2.5", "tilted_chute_P6_seed2",
    pytest.param("shear_gravity_V1.0_seed2", marks=pytest.mark.xfail(
        strict=True, reason="its creeping-zone errors fall slower than t^-1/2: the law from the "
                            "first half predicts 0.72x the measured error (median)"))])
def test_first_half_predicts_the_whole_window_error_of_a_dem_run(label):
    path = RUNS / f"{label}.traj.nc"
    if not path.exists():
        pytest.skip(f"no {path}")
    ratios = held_back_ratios(open_trajectory(path))
    assert ratios.size >= 5
    assert np.mean((ratios > 1 / 1.5) & (ratios < 1.5)) >= 0.8, ratios
    assert 1 / 1.5 < np.median(ratios) < 1.5, ratios


PLANTED = {"label": "planted_run", "scene": "simple_shear", "scale": "quick", "area": 100.0,
           "t_ref": 100.0, "n_frames": 200, "warmup_time": 50.0, "dt": 1e-3, "atoms": 2644,
           "atom_steps_per_cpu_s": 5e6, "throughput_source": "planted",
           "quantities": {q: [{"z": 10.0, "I": 0.1, "se": 0.01, "resolved": True,
                               "amplitude": 0.01, "exponent": -0.5, "residual": 1.0, "ok": True},
                              {"z": 12.0, "I": 0.01, "se": 0.02, "resolved": False,
                               "amplitude": 0.02, "exponent": -0.1, "residual": 2.0,
                               "ok": False}]
                          for q in ("v_x", "P", "mu", "Theta")}}


@pytest.fixture
def planted(tmp_path):
    path = tmp_path / "scaling.json"
    path.write_text(json.dumps({"runs": [PLANTED]}))
    return path


def _plan(args, measurements):
    return CliRunner().invoke(main, ["plan", *args, "--measurements", str(measurements)])


def _value(output, key):
    line = next(ln for ln in output.splitlines() if ln.startswith(key))
    return float(line.split()[len(key.split())])


def test_plan_extrapolates_the_planted_law_and_costs_it(planted):
    res = _plan(["simple_shear", "--target", "mu_se<0.005@I=0.12", "--cores", "4"], planted)
    assert res.exit_code == 0, res.output
    scene = make_scene("simple_shear", "quick")
    t = 100.0 * (0.01 / 0.005) ** 2                     # SE halves: four times the window
    steps = math.ceil((50.0 + t) / scene.dt)
    assert _value(res.output, "averaging time") == pytest.approx(t, rel=1e-3)
    assert _value(res.output, "steps") == pytest.approx(steps, rel=1e-3)
    assert _value(res.output, "particles") == scene.n_particles()
    core_hours = scene.n_particles() * steps / 5e6 / 3600
    assert _value(res.output, "core-hours") == pytest.approx(core_hours, rel=1e-3)
    assert "on 4 cores" in res.output and "planted_run" in res.output
    assert "warning" not in res.output


def test_plan_on_a_bigger_box_and_a_failed_law_says_so(planted):
    res = _plan(["simple_shear", "--set", "Lx=20", "--target", "P_se<0.01@I=0.008"], planted)
    assert res.exit_code == 0, res.output
    # the nearest point (I = 0.01) failed the law; twice the area halves the time
    assert _value(res.output, "averaging time") == pytest.approx(100.0 * 4 / 2, rel=1e-3)
    assert "law fails at the basis point" in res.output and "area is 2x" in res.output


@pytest.mark.parametrize("args, culprit", [
    (["simple_shear", "--target", "mu<0.005@I=1e-3"], "--target"),
    (["simple_shear", "--target", "phi_se<0.005@I=1e-3"], "unknown quantity 'phi'"),
    (["simple_shear", "--target", "mu_se<-1@I=1e-3"], "positive"),
    (["simple_shear", "--target", "mu_se<0.005@I=abc"], "not a number"),
    (["simple_shear", "--target", "mu_se<0.005@I=1e-3", "--cores", "0"], "--cores"),
    (["concave", "--target", "mu_se<0.005@I=1e-3"], "scene 'concave'"),
    (["no_such_scene", "--target", "mu_se<0.005@I=1e-3"], "no_such_scene"),
    (["simple_shear", "--set", "V_wall=x", "--target", "mu_se<0.005@I=1e-3"], "V_wall"),
])
def test_plan_refuses_bad_input_naming_the_culprit(planted, args, culprit):
    res = _plan(args, planted)
    assert res.exit_code == 2, res.output
    assert culprit in res.output


def test_plan_names_a_missing_measurements_file(tmp_path):
    res = _plan(["simple_shear", "--target", "mu_se<0.005@I=1e-3"], tmp_path / "none.json")
    assert res.exit_code == 2 and "none.json" in res.output


def test_target_accepts_less_or_equal_and_spaces():
    t = parse_target(" Theta_se <= 2e-4 @ I = 3e-3 ")
    assert (t.quantity, t.se, t.inertial) == ("Theta", 2e-4, 3e-3)


def campaign_measurement(ok: bool = True, boot_slope: float = -0.5, late: bool = False) -> dict:
    """A made-up (SYNTHETIC) campaign measurement of p2: 8 core-hours, A = 0.5 (bootstrap)
    and 0.3 (OLS), steps at 2 and 5 runs, the held-back check passing or not."""
    def error(se, amplitude, slope, ratio):
        return {"se": se, "amplitude": amplitude, "free_slope": slope, "worst": 1.2,
                "held_back": {"runs_held": 6, "core_hours_held": 5.0, "amplitude": amplitude,
                              "predicted": ratio * se, "measured": se, "ratio": ratio,
                              "span": 1.6, "ok": 1 / 1.5 <= ratio <= 1.5}}
    steps = [{"runs": k, "run": f"synthetic_{k}", "core_hours": float(k), "filled": f,
              "se": se, "boot_se": 1.5 * se}
             for k, f, se in ((1, 0, float("nan")), (2, 1, 2.0), (5, 3, 0.2), (8, 3, 0.11))]
    orders = {"orders": 100, "checked": 70, "passed": 60, "flat_would_pass": 65,
              "free_slope_percentiles": {"10": -1.5, "50": -0.5, "90": 0.1}}
    ols = error(0.11, 0.3, -0.26, 0.85)
    if late:
        ols["held_back"] = {"ok": False, "reason": "SYNTHETIC: the panels fill too late"}
    return {"p2": {"mu": "mu2", "runs": 8, "other_orders": orders, "core_hours": 8.0, "filled": 3, "fit_from_runs": 5,
                   "fit_from_core_hours": 5.0, "p": 0.1, "held_back_fraction": 0.25,
                   "tolerance": 1.5, "I_star": [3e-4, 6e-4, 1.2e-3, 2.4e-3, 4.8e-3],
                   "count": [1, 2, 5, 9, 8], "steps": steps,
                   "boot": error(0.17, 0.5, boot_slope, 0.9 if ok else 0.5),
                   "ols": ols}}


@pytest.fixture
def planted_campaign(tmp_path):
    def write(**kw):
        path = tmp_path / "exponents.json"
        path.write_text(json.dumps({"exponents": campaign_measurement(**kw)}))
        return path
    return write


def test_plan_p2_asks_the_law_core_hours_of_the_campaign(planted_campaign):
    res = _plan(["--target", "p2_se<0.05", "--cores", "4"], planted_campaign())
    assert res.exit_code == 0, res.output
    assert _value(res.output, "core-hours") == pytest.approx((0.5 / 0.05) ** 2)
    assert _value(res.output, "more core-hours") == pytest.approx(100 - 8)
    assert _value(res.output, "wall time") == pytest.approx(92 / 4)
    assert f"asks {(0.3 / 0.05) ** 2:.4g} core-hours" in res.output       # OLS, a lower bound
    # OLS slope -0.26: 8 (0.05 / 0.11)^(1 / -0.26) core-hours
    assert f"{8 * (0.05 / 0.11) ** (1 / -0.26):.4g} core-hours" in res.output
    assert "bootstrap error fell" not in res.output                       # its slope is -0.5
    assert "would have passed it too (0.79x)" in res.output               # 1.6^-1/2
    assert "panels I* = 0.0003, 0.0006 hold fewer than 3 points" in res.output
    assert "possible in 70, passed in 60" in res.output and "-1.50 to 0.10" in res.output


def test_plan_p2_refuses_when_the_held_back_check_missed(planted_campaign):
    res = _plan(["--target", "p2_se<0.05"], planted_campaign(ok=False))
    assert res.exit_code == 2, res.output
    assert "held-back check" in res.output and "bootstrap predicted 0.50x" in res.output
    assert ("SE 3 (OLS 2) at 2 runs, 2 core-hours, 1 panels filled; SE 0.3 (OLS 0.2) at 5 runs"
            in res.output)
    assert "core-hours       " not in res.output


def test_plan_p2_refuses_when_no_check_was_possible(planted_campaign):
    res = _plan(["--target", "p2_se<0.05"], planted_campaign(late=True))
    assert res.exit_code == 2 and "the panels fill too late" in res.output


@pytest.mark.parametrize("args, culprit", [
    (["simple_shear", "--target", "p2_se<0.05"], "give no SCENE"),
    (["--target", "p2_se<0.05", "--set", "Lx=20"], "got --set Lx=20"),
    (["--target", "p2_se<0.05", "--scale", "paper"], "got --scale paper"),
    (["--target", "mu_se<0.005@I=1e-3"], "needs the SCENE"),
    (["--target", "p3_se<0.05"], "unknown exponent 'p3'"),
    (["--target", "p2_se<0"], "positive"),
    (["--target", "p2_se<0.05", "--cores", "0"], "--cores"),
])
def test_plan_p2_refuses_bad_input_naming_the_culprit(planted_campaign, args, culprit):
    res = _plan(args, planted_campaign())
    assert res.exit_code == 2, res.output
    assert culprit in res.output


def test_plan_p1_needs_a_measurement_of_p1(planted_campaign):
    res = _plan(["--target", "p1_se<0.01"], planted_campaign())
    assert res.exit_code == 2 and "'p1' was not measured" in res.output


def test_plan_p2_met_target_says_so_without_a_slope_extrapolation(planted_campaign):
    """SYNTHETIC: a target above both measured errors (0.17 bootstrap, 0.11 OLS) is met by the
    campaign already; the OLS slope's extrapolation would run backwards and is not printed."""
    res = _plan(["--target", "p2_se<0.2"], planted_campaign())
    assert res.exit_code == 0, res.output
    assert "the catalog's campaign already reaches it: SE 0.17" in res.output
    assert "at that slope" not in res.output
