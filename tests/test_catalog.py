"""The catalog: atomic add, verify, and the labelled views (on synthetic, not DEM, data)."""

import json

import dask.array as da
import pytest
import xarray as xr
from datasets import synthetic_chute, synthetic_trajectory

from granflow import catalog
from granflow.catalog import CatalogError
from granflow.catalog.index import INDEX_NAME
from granflow.coarse import coarse_grain_file


def synthetic_fields(tmp_path, name, scene="simple_shear", **params):
    """Fields of a synthetic trajectory (through the real coarse-graining), labelled as a run."""
    traj = synthetic_chute() if scene == "inclined_chute" else synthetic_trajectory(scene=scene)
    traj.attrs.update(scene=scene, scale="tiny", scene_params=json.dumps(params),
                      steady_state=json.dumps({"reached": True, "time": 5.0}),
                      lammps_version="synthetic", wall_time_s=1.0, steps=100,
                      averaging_window=2.0, atom_steps_per_s=1e6)
    src = tmp_path / f"{name}.traj.nc"
    traj.to_netcdf(src)
    return coarse_grain_file(src, tmp_path / f"{name}.fields.nc")


def test_add_then_verify(tmp_path, root):
    f = synthetic_fields(tmp_path, "a", V_wall=1.0, P_wall=1.0)
    entry = catalog.add(f, root=root)
    assert entry.name == "simple_shear_V1.0"
    assert entry.params == {"V_wall": 1.0, "P_wall": 1.0}
    assert entry.summary["steady_state_time"] == 5.0
    assert (root / entry.file).exists()
    assert catalog.verify(root) == []
    index = json.loads((root / INDEX_NAME).read_text())
    assert [e["name"] for e in index["entries"]] == ["simple_shear_V1.0"]


def test_verify_finds_a_changed_file_and_a_stray_one(tmp_path, root):
    entry = catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    with open(root / entry.file, "r+b") as fh:  # one byte changed in place: same size
        fh.seek(-1, 2)
        last = fh.read(1)
        fh.seek(-1, 2)
        fh.write(bytes([last[0] ^ 0xFF]))
    (root / "dem_fields" / "stray.nc").write_bytes(b"x")
    problems = catalog.verify(root)
    assert any("sha256" in p for p in problems)
    assert any("stray.nc is not in the index" in p for p in problems)


def test_verify_command_exits_1_naming_the_problem(tmp_path, root, monkeypatch):
    """``granflow catalog verify`` prints each problem and exits 1; a sound catalog: exit 0."""
    from click.testing import CliRunner

    from granflow.cli import main

    catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    verify, load_index = catalog.verify, catalog.load_index
    monkeypatch.setattr(catalog, "verify", lambda: verify(root))
    monkeypatch.setattr(catalog, "load_index", lambda: load_index(root))
    result = CliRunner().invoke(main, ["catalog", "verify"])
    assert result.exit_code == 0 and "catalog ok: 1 entries" in result.output
    (root / "dem_fields" / "stray.nc").write_bytes(b"x")
    result = CliRunner().invoke(main, ["catalog", "verify"])
    assert result.exit_code == 1 and "stray.nc is not in the index" in result.output


def test_a_failed_add_leaves_the_catalog_as_it_was(tmp_path, root, monkeypatch):
    catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    before = {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    second = synthetic_fields(tmp_path, "b", V_wall=2.0)
    # a name already taken
    with pytest.raises(CatalogError, match="exists"):
        catalog.add(second, name="simple_shear_V1.0", root=root)
    # a file without the schema's variables
    bad = tmp_path / "bad.nc"
    xr.open_dataset(second).drop_vars(["phi", "P_se"]).to_netcdf(bad)
    with pytest.raises(CatalogError, match="'phi'"):
        catalog.add(bad, root=root)
    # a crash while the index is rewritten
    import granflow.catalog.store as store

    def crash(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(store, "save_index", crash)
    with pytest.raises(OSError, match="disk full"):
        catalog.add(second, root=root)
    after = {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    assert after == before


def test_replace_keeps_one_file_per_entry(tmp_path, root):
    catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    other = synthetic_fields(tmp_path, "b", V_wall=1.0, seed_note=2)
    ds = xr.load_dataset(other)
    ds["phi"] = ds["phi"] * 1.0001
    changed = tmp_path / "changed.nc"
    ds.to_netcdf(changed)
    entry = catalog.add(changed, name="simple_shear_V1.0", replace=True, root=root)
    files = sorted(p.name for p in (root / "dem_fields").glob("*.nc"))
    assert files == [entry.file.split("/")[-1]]
    assert catalog.verify(root) == []


def test_open_is_lazy_and_views_label_what_they_pool(tmp_path, root):
    catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    catalog.add(synthetic_fields(tmp_path, "b", scene="inclined_chute", tan_theta=0.6), root=root)
    catalog.add(synthetic_fields(tmp_path, "c", scene="inclined_chute", tan_theta=0.47), root=root)
    tree = catalog.open_tree(root)
    phi = tree["dem_fields/simple_shear_V1.0"]["phi"]
    assert isinstance(phi.data, da.Array)
    chute = catalog.chute_fields(root)
    assert list(chute["angle"].values) == [0.47, 0.6]
    assert chute["phi"].dims == ("angle", "y", "z")
    # the stacked values are the entries' own
    single = xr.open_dataset(root / catalog.load_index(root)["inclined_chute_t0.60"].file)
    assert float(abs(chute["phi"].sel(angle=0.6) - single["phi"]).max()) == 0.0
    with pytest.raises(CatalogError, match="0.55"):
        catalog.chute_fields(root, angles=[0.55])
    assert list(catalog.planar_fields(root)) == ["simple_shear_V1.0"]


def test_stacked_chutes_keep_each_angles_base_height(tmp_path, root):
    """Stacking drops attributes that differ between files; the base heights that the solver's
    z_min needs stay, as variables on angle, and give each angle's own bounds."""
    from granflow.solver.api import chute_bounds

    for name, tan, shift in (("b", 0.6, 0.0), ("c", 0.47, 0.5)):
        ds = xr.load_dataset(synthetic_fields(tmp_path, name, scene="inclined_chute",
                                              tan_theta=tan))
        ds.attrs["z_lowest_mobile"] = 3.5 + shift
        path = tmp_path / f"{name}.shifted.nc"
        ds.to_netcdf(path)
        catalog.add(path, root=root)
    chute = catalog.chute_fields(root)
    assert "z_lowest_mobile" not in chute.attrs
    assert list(chute["z_lowest_mobile"].values) == [4.0, 3.5]
    for tan, z_lowest in ((0.47, 4.0), (0.6, 3.5)):
        one = catalog.chute_fields(root, angles=[tan]).isel(angle=0)
        assert one.attrs["z_lowest_mobile"] == z_lowest
        assert chute_bounds(chute.sel(angle=tan)) == chute_bounds(one)
        assert chute_bounds(one)[0] == z_lowest + 2.0


def test_a_snapshot_is_its_own_entry(tmp_path, root):
    from granflow.dem.snapshot import snapshot

    traj = synthetic_trajectory()
    traj.attrs.update(scene="simple_shear", scene_params=json.dumps({"V_wall": 1.0}))
    for var in traj.variables.values():  # the synthetic fixture has no per-variable labels
        var.attrs.setdefault("long_name", "synthetic")
        var.attrs.setdefault("units", "1")
    src = tmp_path / "t.nc"
    traj.to_netcdf(src)
    snap = snapshot(src, tmp_path / "snap.nc")
    catalog.add(synthetic_fields(tmp_path, "a", V_wall=1.0), root=root)
    entry = catalog.add(snap, kind="dem_snapshot", root=root)
    assert entry.name == "simple_shear_V1.0_snapshot"
    ds = xr.open_dataset(root / entry.file)
    assert ds["z"].dims == ("particle",)
    assert float(abs(ds["z"] - traj["z"].isel(frame=-1)).max()) == 0.0
    assert catalog.verify(root) == []
    # excluding the run's fields leaves its snapshot out too (the same run); including the
    # fields brings both back; a snapshot named alone goes alone
    got = catalog.exclude(["simple_shear_V1.0"], "drifts", root=root)
    assert [e.name for e in got] == ["simple_shear_V1.0", "simple_shear_V1.0_snapshot"]
    assert catalog.load_index(root)["simple_shear_V1.0_snapshot"].excluded == "drifts"
    catalog.exclude(["simple_shear_V1.0"], "", root=root)
    assert not any(e.excluded for e in catalog.load_index(root).values())
    catalog.exclude(["simple_shear_V1.0_snapshot"], "blurred", root=root)
    assert not catalog.load_index(root)["simple_shear_V1.0"].excluded
