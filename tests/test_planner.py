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
