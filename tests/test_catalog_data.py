"""Checks on the real DEM data committed to the catalog: they read catalog/ as it is
and skip what it does not hold yet."""

import json

import numpy as np
import pytest
import xarray as xr

from granflow import catalog

INDEX = catalog.load_index()
#: The DEM fields in use: excluded entries (reason in the index) are in no view, so in no check.
FIELDS = {n: e for n, e in INDEX.items() if e.kind == "dem_fields" and not e.excluded}
PLANAR = {n: e for n, e in FIELDS.items() if e.geometry != "inclined_chute"}
CHUTE = {n: e for n, e in FIELDS.items() if e.geometry == "inclined_chute"}


def load(entry):
    return xr.load_dataset(catalog.CATALOG_DIR / entry.file)


def test_committed_catalog_verifies():
    assert catalog.verify() == []


@pytest.mark.parametrize("name", sorted(PLANAR))
def test_top_wall_holds_its_pressure(name):
    e = PLANAR[name]
    p_wall = json.loads(load(e).attrs["scene_params"])["P_wall"]
    mean, se = e.summary["wall_pressure_mean"], e.summary["wall_pressure_se"]
    assert abs(mean - p_wall) < 3 * se + 0.005 * p_wall, (mean, se, p_wall)


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_dense_packing_fraction(name):
    """phi averaged over 2 d windows (in z, and in y for the chute) lies between 0.55 and 0.64
    wherever the flow is dense, taken as I < 0.1 (faster, the flowing layer under the chute's
    free surface dilates below 0.55, as phi(I) says).  The windows average out the layering a
    single plane resolves and the noise of a single line (standard error about 0.01)."""
    ds = load(FIELDS[name])
    window = {d: 8 for d in ("y", "z") if d in ds["phi"].dims}
    smooth = ds[["phi", "I"]].where(ds["valid"]).rolling(window, center=True).mean()
    dense = smooth["phi"].where(smooth["I"] < 0.1)
    if not np.isfinite(dense).any():
        pytest.skip("no dense region: I >= 0.1 wherever the cuts keep points")
    assert float(dense.min()) >= 0.55 and float(dense.max()) <= 0.64, (float(dense.min()), float(dense.max()))


@pytest.mark.parametrize("name", sorted(CHUTE))
def test_chute_middle_zone_forward_outer_zones_back(name):
    ds = load(CHUTE[name])
    flowing = ds["phi"] > 0.3
    vx = ds["v_x"].where(flowing)
    assert float(vx.sel(y=slice(-8, 8)).mean()) > 0
    outer = vx.where(np.abs(ds["y"]) > 10.5)  # the grid reaches 2 d into the outer zones
    assert float(outer.mean()) < 0


@pytest.mark.parametrize("name", sorted(CHUTE))
def test_chute_creeping_zone_decays_exponentially(name):
    """log v_x in the centre plane is close to linear in z over the resolved creeping zone
    (granflow.profiles.creep_decay_length), with a decay length of a few diameters."""
    from granflow import profiles

    fit = profiles.creep_decay_length(load(CHUTE[name]))
    assert fit["n_points"] >= 8, "creeping zone not resolved"
    assert fit["r2"] > 0.95 and 0.5 < fit["length"] < 10.0, fit


def test_secondary_flow_resolved_at_the_steepest_angle():
    """At tan(theta) = 0.60 the transverse speed at the vortex is at least 3 standard
    errors (granflow.profiles.secondary_flow_resolution)."""
    from granflow import profiles

    steepest = [e for e in CHUTE.values() if round(float(e.params["tan_theta"]), 2) == 0.60]
    if not steepest:
        pytest.skip("no tan 0.60 chute in the catalog")
    res = profiles.secondary_flow_resolution(load(steepest[0]))
    assert res["snr"] >= 3.0, res


def test_flowing_layer_thickens_with_angle():
    from granflow import profiles

    if len(CHUTE) < 2:
        pytest.skip("fewer than two chute angles in the catalog")
    ds = catalog.chute_fields().load()
    thickness = [profiles.flowing_layer_thickness(ds.sel(angle=a))["thickness"]
                 for a in ds["angle"].values]
    assert np.all(np.diff(thickness) > 0), dict(zip(ds["angle"].values, thickness))


def test_theta_scaling_collapses_mu1():
    """Eq. 16: mu1 Theta^p1 scatters less about its I-bin means than mu1 does, by more than two
    bootstrap-over-runs standard errors of the ratio."""
    cal = [e for e in INDEX.values() if e.kind == "calibration"]
    if not cal:
        pytest.skip("no calibration in the catalog")
    ds = load(cal[0])
    if "mu1_collapse_ratio" not in ds:
        pytest.skip("calibration made before the collapse measure")
    ratio, se = float(ds["mu1_collapse_ratio"]), float(ds["mu1_collapse_ratio_se"])
    assert ratio + 2 * se < 1.0, (ratio, se)


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_contact_stress_is_symmetric_within_its_error(name):
    """The antisymmetric part of the contact stress (from the particle torques, runs that
    extracted them) is zero within its standard error: z-scores of rms below 1.5 and at most 5 %
    of the kept points beyond 3 standard errors, for every component."""
    from granflow.coarse.averaging import antisymmetry_summary

    summary = antisymmetry_summary(load(FIELDS[name]))
    if not summary:
        pytest.skip("run made without torques")
    for comp, s in summary.items():
        assert s["rms_z"] < 1.5 and s["fraction_beyond_3se"] <= 0.05, (comp, s)


# ---------------------------------------------------------------------------------------------
# names, sizes and labels of the committed entries

SOLVER = {n: e for n, e in INDEX.items() if e.kind == "solver"}


def test_committed_entries_record_their_sizes():
    sizes = {n: e.size for n, e in INDEX.items()}
    assert sizes == {n: (catalog.CATALOG_DIR / e.file).stat().st_size for n, e in INDEX.items()}


def test_committed_dem_entries_bear_the_canonical_names():
    """Every DEM entry is named by granflow.catalog.entry_name of its own index parameters."""
    dem = {n: e for n, e in INDEX.items() if e.kind in ("dem_fields", "dem_snapshot")}
    assert {n: catalog.entry_name(e.geometry, e.params, e.kind) for n, e in dem.items()} == {
        n: n for n in dem}


def test_campaign_labels_are_the_canonical_names():
    """analysis/campaign.py's labels are what analysis/ingest.py registers the runs as: the
    canonical names of the scenes it runs (defaults and overrides resolved by make_scene)."""
    import importlib.util
    from dataclasses import asdict

    from granflow.catalog.store import run_params
    from granflow.scenes import make_scene

    path = catalog.CATALOG_DIR.parent / "analysis" / "campaign.py"
    spec = importlib.util.spec_from_file_location("analysis_campaign", path)
    campaign = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(campaign)
    for label, scene, overrides in campaign.RUNS:
        sc = make_scene(scene, "quick", **overrides)
        assert catalog.entry_name(scene, run_params(scene, "quick", asdict(sc))) == label


def test_committed_chute_entries_stack_with_plain_xarray():
    default = catalog.chute_entries()  # one realisation per angle: the default seed's
    if len(default) < 2:
        pytest.skip("fewer than two chute angles in the catalog")
    parts = [catalog.open_entry(e.name) for e in default.values()]
    stacked = xr.concat(parts, dim="angle")
    angles = sorted(float(e.params["tan_theta"]) for e in default.values())
    assert list(stacked["angle"].values) == angles
    for e in default.values():
        own = load(e)
        np.testing.assert_array_equal(stacked["v_x"].sel(angle=e.params["tan_theta"]), own["v_x"])
    xr.testing.assert_equal(stacked[["v_x", "P"]], catalog.chute_fields()[["v_x", "P"]])


@pytest.mark.parametrize(("top", "theta"), [("traction", "dem"), ("free_surface", "dem"),
                                           ("traction", "closure")])
def test_committed_solver_entries_stack_along_angle(top, theta):
    """The solver outputs of one variant, parameter source, top boundary and Theta source on
    (angle, y, zeta): each angle's z cells, domain and convergence history are its file's."""
    second = {n: e for n, e in SOLVER.items()
              if load(e).attrs.get("variant") == "second_order"
              and load(e).attrs.get("parameter_source") == "calibration"
              and load(e).attrs.get("top", "traction") == top
              and load(e).attrs.get("theta_source", "dem") == theta}
    if len(second) < 2:
        pytest.skip("fewer than two second-order solver entries in the catalog")
    stacked = xr.concat([catalog.open_entry(n) for n in sorted(second)], dim="angle", join="outer")
    for e in second.values():
        own = load(e)
        one = stacked.sel(angle=float(own.attrs["angle_tan"]))
        np.testing.assert_array_equal(one["v_x"].values, own["v_x"].values)
        np.testing.assert_array_equal(one["z"].values, own["z"].values)
        grid = json.loads(own.attrs["grid"])
        np.testing.assert_allclose([float(one["z_min"]), float(one["z_max"])],
                                   [grid["z_min"], grid["z_max"]], rtol=1e-12)
        n = own.sizes["iteration"]
        np.testing.assert_array_equal(one["history_residual_max"].values[:n],
                                      own["history_residual_max"].values)


@pytest.mark.parametrize("name", sorted(
    n for n, e in INDEX.items() if e.kind == "dem_fields"
    and e.geometry in ("inclined_chute", "tilted_chute", "vertical_chute")))
def test_every_flowing_run_is_well_above_its_scenes_jam_threshold(name):
    """The runner stops a gravity-driven run whose kinetic energy per particle falls below its
    scene's jam threshold; every catalogued run flowed, so its kinetic energy, from its fields
    (phi-weighted mean of |v|^2 / 2 + 3 T / 2 per unit mass), is at least 10x above it."""
    from granflow.scenes import make_scene

    e = INDEX[name]
    ds = load(e)
    # the driving of the run (the recorded parameters also hold derived values)
    driving = {k: v for k, v in json.loads(ds.attrs["scene_params"]).items()
               if k in ("G", "V_wall", "P_wall", "tan_theta")}
    scene = make_scene(e.scene, e.scale, **driving)
    threshold = scene.jam_threshold()
    ke = 0.5 * (ds["v_x"] ** 2 + ds["v_y"] ** 2 + ds["v_z"] ** 2) + 1.5 * ds["T"]
    w = ds["phi"].where(np.isfinite(ke), 0.0).fillna(0.0)
    per_particle = float((w * ke.fillna(0.0)).sum() / w.sum()) * scene.material.mass
    assert per_particle > 10 * threshold, (per_particle, threshold)
