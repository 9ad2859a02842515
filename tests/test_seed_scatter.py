"""Seed-to-seed scatter in units of the standard errors, on SYNTHETIC profiles with known
errors (the catalog's real seed pairs are measured in REPORT.md, not asserted here)."""

import numpy as np
import pytest
import xarray as xr

from granflow.seed_scatter import difference_zscores, seed_scatter


def synthetic_realisation(rng, z, se, bias=0.0):
    """A SYNTHETIC profile: a smooth truth plus Gaussian noise of standard deviation ``se``."""
    truth = np.sin(z)
    return xr.Dataset({"v_x": ("z", truth + bias + rng.normal(0.0, se)),
                       "v_x_se": ("z", se), "valid": ("z", np.ones(z.size, bool))},
                      coords={"z": z})


def test_honest_errors_give_unit_rms_and_wrong_ones_do_not():
    rng = np.random.default_rng(7)
    z = np.arange(20000) * 0.01
    se_a, se_b = 0.01 + 0.02 * rng.random(z.size), 0.03 * np.ones(z.size)
    a = synthetic_realisation(rng, z, se_a)
    b = synthetic_realisation(rng, z, se_b)
    got = seed_scatter(a, b, ["v_x"], where=None).sel(field="v_x")
    # rms of 20,000 independent unit normals: 1 within 1 % (its sd is 1/sqrt(2 n) = 0.5 %)
    assert float(got["rms_z"]) == pytest.approx(1.0, abs=0.01)
    assert float(got["within_2"]) == pytest.approx(0.9545, abs=0.005)
    # errors reported at half their size: rms 2
    half = a.assign(v_x_se=a["v_x_se"] / 2), b.assign(v_x_se=b["v_x_se"] / 2)
    rms_half = float(seed_scatter(*half, ["v_x"], where=None)["rms_z"][0])
    assert rms_half == pytest.approx(2.0, abs=0.03)
    # a systematic offset of 3 combined errors: rms sqrt(1 + 9)
    shifted = b.assign(v_x=b["v_x"] + 3 * np.sqrt(se_a**2 + se_b**2))
    assert float(seed_scatter(a, shifted, ["v_x"], where=None)["rms_z"][0]) == pytest.approx(
        np.sqrt(10.0), abs=0.04)


def test_zscores_use_common_points_and_both_masks():
    rng = np.random.default_rng(1)
    a = synthetic_realisation(rng, np.arange(10.0), np.full(10, 0.1))
    b = synthetic_realisation(rng, np.arange(2.0, 12.0), np.full(10, 0.1))
    a["valid"][3] = False
    b["valid"][-1] = False  # z = 11: outside a's grid anyway
    z = difference_zscores(a, b, "v_x")
    assert list(z["z"].values) == list(np.arange(2.0, 10.0))
    want = (a["v_x"].values[2:] - b["v_x"].values[:8]) / np.sqrt(0.02)
    want[1] = np.nan
    np.testing.assert_allclose(z.values, want, rtol=1e-12)
    with pytest.raises(KeyError, match="second dataset has no 'P_se'"):
        difference_zscores(a.assign(P=a["v_x"], P_se=a["v_x_se"]), b.assign(P=b["v_x"]), "P")
