"""The panel exponent as a campaign grows (granflow.calibrate.campaign, issue #21): each row is
panel_exponent on the runs so far, the core-hours add up, the law's held-back arithmetic, and
the catalog's campaign order; all on SYNTHETIC data."""

import numpy as np
import pytest
import xarray as xr
from datasets import planar_run, synthetic_runs

from granflow import catalog
from granflow.calibrate.campaign import (
    campaign_summary,
    core_hours,
    exponent_against_campaign,
    held_back_check,
    se_law,
)
from granflow.calibrate.exponents import PANEL_I_STAR, panel_exponent
from granflow.io import write_netcdf
from granflow.workflow import planar_campaign

#: SYNTHETIC campaign: per run, the panels its points fall in (-1: outside every panel).
LAYOUT = {"run_a": [-1, -1, -1], "run_b": [2, 3, 4, 2, 3, 4], "run_c": [2, 3, 4],
          "run_d": [4, 4, -1],
          "run_e": [2, 3, 4, 0], "run_f": [3, 2]}
#: The campaign's order (run_empty has no point at all: cut away), and every run's wall time
#: (s) and MPI ranks.
ORDER = ("run_a", "run_b", "run_empty", "run_c", "run_d", "run_e", "run_f")
WALL = {"run_a": 3600.0, "run_b": 1800.0, "run_empty": 900.0, "run_c": 7200.0, "run_d": 360.0,
        "run_e": 3600.0, "run_f": 720.0}
RANKS = {"run_a": 1, "run_b": 2, "run_empty": 1, "run_c": 1, "run_d": 4, "run_e": 1, "run_f": 1}


def synthetic_points(p: float = 0.3, noise: float = 0.05, seed: int = 5) -> xr.Dataset:
    """SYNTHETIC points: mu2 = f(I*) Theta^-p with lognormal noise, each run's points at the
    centres of :data:`LAYOUT`'s panels (or at I = 0.05, outside all)."""
    rng = np.random.default_rng(seed)
    run, I, theta = [], [], []
    for name, panels in LAYOUT.items():
        for k in panels:
            run.append(name)
            I.append(PANEL_I_STAR[k] * (1 + 0.02 * rng.uniform(-1, 1)) if k >= 0 else 0.05)
            theta.append(10 ** rng.uniform(-6, -4))
    I, theta = np.array(I), np.array(theta)
    mu2 = 0.1 * (1 + np.log10(I) / 10) * theta ** -p * np.exp(noise * rng.standard_normal(I.size))
    return xr.Dataset({"I": ("point", I), "Theta": ("point", theta), "mu2": ("point", mu2),
                       "mu1": ("point", 2 * mu2)},
                      coords={"run": ("point", np.array(run, dtype=object))})


def hours():
    return {r: core_hours(WALL[r], RANKS[r]) for r in ORDER}


def test_each_row_is_the_panel_fit_of_the_runs_so_far():
    pts = synthetic_points()
    out = exponent_against_campaign(pts, ORDER, hours(), "mu2", n_boot=200, seed=7)
    assert out.sizes["runs"] == len(ORDER) and list(out.run.values) == list(ORDER)
    for i in range(len(ORDER)):
        sub = pts.isel(point=np.flatnonzero(np.isin(pts.run.values, ORDER[: i + 1])))
        ref = panel_exponent(sub, "mu2", n_boot=200, rng=np.random.default_rng(7),
                             require_all=False)
        np.testing.assert_array_equal(out["count"][i].values, ref["p_count"].values)
        assert int(out.filled[i]) == int((ref["p_count"] >= 3).sum())
        for var in ("p", "p_se", "p_boot_se"):
            np.testing.assert_equal(float(out[var][i]), float(ref[var]))
    # run_a has no panel point; three panels fill with run_c, I* = 3e-4 never; p is planted
    assert np.isnan(out.p[0]) and list(out.filled.values) == [0, 0, 0, 3, 3, 3, 3]
    assert float(out.p[-1]) == pytest.approx(0.3, abs=0.05)


def test_core_hours_are_wall_time_times_cores_summed_in_order():
    assert core_hours(7200.0, 2, 3) == 12.0
    out = exponent_against_campaign(synthetic_points(), ORDER, hours(), "mu1", n_boot=0)
    # by hand: 1, 1, 0.25, 2, 0.4, 1, 0.2 core-hours
    np.testing.assert_allclose(out.core_hours.values, np.cumsum([1, 1, 0.25, 2, 0.4, 1, 0.2]))


@pytest.mark.parametrize("runs, hours_of, culprit", [
    (ORDER + ("run_a",), hours(), "more than once"),
    (ORDER[1:], hours(), "run_a"),
    (ORDER, {**hours(), "run_c": float("nan")}, "run_c"),
])
def test_campaign_refuses_bad_runs_naming_them(runs, hours_of, culprit):
    with pytest.raises(ValueError, match=culprit):
        exponent_against_campaign(synthetic_points(), runs, hours_of, "mu2", n_boot=0)


@pytest.mark.parametrize("args", [(0.0, 1), (3600.0, 0)])
def test_core_hours_refuse_no_time_or_no_core(args):
    with pytest.raises(ValueError):
        core_hours(*args)


def test_law_of_an_exact_power_is_its_amplitude_and_slope():
    C = np.array([1.0, 2.0, 4.0, 8.0])
    law = se_law(C, 0.3 * C**-0.5)
    assert law["amplitude"] == pytest.approx(0.3) and law["free_slope"] == pytest.approx(-0.5)
    assert law["worst"] == pytest.approx(1.0)
    assert se_law(C, 0.3 * C**-0.2)["free_slope"] == pytest.approx(-0.2)


def test_held_back_arithmetic_by_hand():
    C = np.array([0.5, 1.0, 2.0, 3.0, 4.0])
    se = np.array([9.0, 0.4, 0.3, 0.25, 0.2])
    out = held_back_check(C, se, first=1, fraction=0.25)
    # rows 1, 2, 3 (C <= 3): A = geometric mean of 0.4 * 1, 0.3 * 2^0.5, 0.25 * 3^0.5
    A = (0.4 * 0.3 * np.sqrt(2) * 0.25 * np.sqrt(3)) ** (1 / 3)
    assert out["amplitude"] == pytest.approx(A)
    assert out["predicted"] == pytest.approx(A / 2) and out["measured"] == 0.2
    assert out["ratio"] == pytest.approx(A / 2 / 0.2)
    assert (out["runs_held"], out["core_hours_held"], out["span"]) == (4, 3.0, pytest.approx(4 / 3))
    assert out["ok"]
    # an error that does not fall: A = 0.2 (0.5 * 1 * 2 * 3)^(1/8), predicted A / 2
    flat = held_back_check(C, np.full(5, 0.2), fraction=0.25)
    assert flat["ratio"] == pytest.approx(0.5 * 3 ** (1 / 8)) and not flat["ok"]


def test_held_back_check_refuses_what_it_cannot_predict_from():
    with pytest.raises(ValueError, match="nothing to predict from"):
        held_back_check([1.0, 10.0], [0.3, 0.1], first=1)
    with pytest.raises(ValueError, match="fraction"):
        held_back_check([1.0, 10.0], [0.3, 0.1], fraction=1.0)


def test_summary_fits_where_every_panel_the_campaign_fills_is_filled():
    out = exponent_against_campaign(synthetic_points(), ORDER, hours(), "mu2", n_boot=100)
    s = campaign_summary(out)
    assert (s["fit_from_runs"], s["filled"], s["runs"]) == (4, 3, 7)
    assert s["fit_from_core_hours"] == pytest.approx(4.25)
    hand = se_law(out.core_hours.values[3:], out.p_se.values[3:])
    assert s["ols"]["amplitude"] == pytest.approx(hand["amplitude"])
    assert s["ols"]["held_back"] == held_back_check(out.core_hours.values, out.p_se.values, 3)
    # holding back half (2.92 of 5.85 core-hours) leaves no filled row: no check, and why
    late = campaign_summary(out, fraction=0.5)["boot"]["held_back"]
    assert not late["ok"] and "nothing to predict from" in late["reason"]


def test_catalog_campaign_is_ordered_by_the_first_run_session(tmp_path, root):
    """Three SYNTHETIC planar entries whose names, histories and ranks disagree on order."""
    runs = dict(list(sorted(synthetic_runs(copies=1, n_z=40).items()))[:3])
    sessions = [["2026-12-03T00:00:00Z"], ["2026-12-04T00:00:00Z", "2026-12-01T00:00:00Z"],
                ["2026-12-02T00:00:00Z"]]
    for i, (name, ds) in enumerate(runs.items()):
        ds = planar_run(name, ds, i)
        ds.attrs.update(wall_time_s=1800.0 * (i + 1), mpi_ranks=i + 1, history="\n".join(
            [f"{t} granflow run simple_shear --scale tiny" for t in sessions[i]]
            + ["2026-12-05T00:00:00Z granflow coarse-grain x.traj.nc"]))
        catalog.add(write_netcdf(ds, tmp_path / f"{name}.nc"), name=name, root=root)
    names = list(runs)
    got = planar_campaign(root)
    assert [g[0] for g in got] == [names[1], names[2], names[0]]
    assert [g[1] for g in got] == ["2026-12-01T00:00:00Z", "2026-12-02T00:00:00Z",
                                   "2026-12-03T00:00:00Z"]
    assert [g[2] for g in got] == pytest.approx([1.0 * 2, 1.5 * 3, 0.5 * 1])
