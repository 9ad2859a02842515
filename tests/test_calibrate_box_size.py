"""Box-size comparison: per-box and per-run bin means against a plain numpy computation."""

import numpy as np
import pytest
import xarray as xr

from granflow.calibrate.box_size import box_comparison, box_label


def synthetic_points(rng):
    """Synthetic points of three runs: two seeds in the small box, one in the large box, whose
    mu1 is 10 % higher; a fourth run in neither box."""
    runs, I, mu1 = [], [], []
    for run, factor in (("a", 1.0), ("b", 1.0), ("big", 1.1), ("other", 5.0)):
        i = 10 ** rng.uniform(-3, -1, 40)
        runs += [run] * 40
        I.append(i)
        mu1.append(factor * (0.5 + 0.05 * np.log10(i) + 0.01 * rng.standard_normal(40)))
    I, mu1 = np.concatenate(I), np.concatenate(mu1)
    return xr.Dataset({"I": ("point", I), "mu1": ("point", mu1), "mu2": ("point", 2 * mu1),
                       "Theta": ("point", I ** 0.5)},
                      coords={"run": ("point", np.array(runs, dtype=object))})


def test_bin_means_per_box_and_per_run_are_numpy_means():
    rng = np.random.default_rng(5)
    pts = synthetic_points(rng)
    small, large = box_label(10, 10), box_label(20.0, 16.0)
    assert (small, large) == ("10 d x 10 d", "20 d x 16 d")
    edges = np.logspace(-3, -1, 5)
    got = box_comparison(pts, {"a": small, "b": small, "big": large}, edges)
    I, mu1, run = pts["I"].values, pts["mu1"].values, pts["run"].values
    for k in range(4):
        in_bin = (I > edges[k]) & (I <= edges[k + 1])
        for box, members in ((small, ("a", "b")), (large, ("big",))):
            sel = in_bin & np.isin(run, members)
            assert got["mu1"].sel(box=box).values[k] == pytest.approx(mu1[sel].mean(), rel=1e-12)
            assert got["mu1_se"].sel(box=box).values[k] == pytest.approx(
                mu1[sel].std(ddof=1) / np.sqrt(sel.sum()), rel=1e-12)
            assert got["mu1_count"].sel(box=box).values[k] == sel.sum()
        sel = in_bin & (run == "b")
        assert got["run_mu1"].sel(run="b").values[k] == pytest.approx(mu1[sel].mean(), rel=1e-12)
    assert list(got["run"].values) == ["a", "b", "big"]  # "other" left out, no "all"
    assert list(got["run_box"].values) == [small, small, large]
    ratio = (got["mu1"].sel(box=large) / got["mu1"].sel(box=small)).values
    assert np.allclose(ratio, 1.1, rtol=0.05)


def test_one_box_only_is_refused_with_the_runs_named():
    pts = synthetic_points(np.random.default_rng(1))
    with pytest.raises(ValueError, match=r"two boxes.*\['a', 'b'\]"):
        box_comparison(pts, {"a": "10 d x 10 d", "b": "10 d x 10 d"}, np.logspace(-3, -1, 5))
