"""The catalog never silently mixes, duplicates or overwrites data (on synthetic, not DEM, data):
views refuse two entries for one slot, add refuses duplicates and near-duplicate names, index
updates survive concurrent adds, a killed add leaves nothing unreported, opening checks sizes
(and checksums on request), and the schema checks dims."""

import json
import multiprocessing
import os
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from datasets import synthetic_chute, synthetic_trajectory

from granflow import catalog
from granflow.catalog import CatalogError
from granflow.coarse import coarse_grain_file
from granflow.io import cf_global_attrs
from granflow.workflow import pool_catalog_planar

REPO = Path(__file__).resolve().parent.parent
RUN_ATTRS = {"lammps_version": "synthetic", "wall_time_s": 1.0, "steps": 100,
             "averaging_window": 2.0, "atom_steps_per_s": 1e6,
             "steady_state": json.dumps({"reached": True, "time": 5.0})}


@pytest.fixture(scope="module")
def fields(tmp_path_factory):
    """One planar and one chute fields Dataset from the real coarse-graining (SYNTHETIC runs)."""
    tmp = tmp_path_factory.mktemp("fields")
    out = {}
    for kind, traj in (("planar", synthetic_trajectory()), ("chute", synthetic_chute())):
        scene = "inclined_chute" if kind == "chute" else "simple_shear"
        traj.attrs.update(scene=scene, scale="tiny", **RUN_ATTRS)
        traj.to_netcdf(tmp / f"{kind}.traj.nc")
        out[kind] = xr.load_dataset(coarse_grain_file(tmp / f"{kind}.traj.nc",
                                                      tmp / f"{kind}.fields.nc"))
    return out


def run_file(ds, path, scale="tiny", factor=1.0, **params) -> Path:
    """``ds`` labelled as a run of ``scale`` with ``params``, v_x times ``factor``, at ``path``
    (uncompressed)."""
    out = ds.copy().drop_encoding()
    out.attrs.update(scale=scale, scene_params=json.dumps(params))
    out["v_x"] = ds["v_x"] * factor
    out.to_netcdf(path)
    return path


# ---------------------------------------------------------------------------------------------
# views choose explicitly


def test_chute_fields_never_mixes_in_another_scale_or_a_second_entry(fields, root, tmp_path):
    """A tiny-scale chute at tan 0.60 registered under another name no longer replaces the
    quick one in what the solver and the figures read."""
    quick = catalog.add(run_file(fields["chute"], tmp_path / "q.nc", "quick", tan_theta=0.6),
                        root=root)
    catalog.add(run_file(fields["chute"], tmp_path / "t.nc", "tiny", 0.25, tan_theta=0.6),
                name="tiny_chute_t0.60", root=root)
    with pytest.raises(CatalogError, match="several scales.*quick.*inclined_chute_t0.60.*tiny"):
        catalog.chute_fields(root)
    got = catalog.chute_fields(root, scale="quick").sel(angle=0.6)
    want = xr.open_dataset(root / quick.file)
    assert float(abs(got["v_x"] - want["v_x"]).max()) == 0.0
    # two entries of one scale for one angle: an error naming both
    catalog.add(run_file(fields["chute"], tmp_path / "q2.nc", "quick", 0.5, tan_theta=0.6),
                name="rerun_chute_t0.60", root=root)
    with pytest.raises(CatalogError, match="'inclined_chute_t0.60' and 'rerun_chute_t0.60'"):
        catalog.chute_fields(root, scale="quick")
    with pytest.raises(CatalogError, match="'inclined_chute_t0.60' and 'rerun_chute_t0.60'"):
        catalog.chute_entries(root, angles=[0.6], scale="quick")


def test_a_chute_in_another_box_is_read_only_when_asked_for(fields, root, tmp_path):
    """Scale-study chutes at tan 0.60, one with L_x = 20 d and one of stiffer particles, do not
    compete with the scale's own run for the angle; ``Lx=`` and ``stiffness_number=`` read
    them."""
    own = catalog.add(run_file(fields["chute"], tmp_path / "a.nc", tan_theta=0.6), root=root)
    long = catalog.add(run_file(fields["chute"], tmp_path / "b.nc", factor=0.5, tan_theta=0.6,
                                Lx=20.0), root=root)
    stiff = catalog.add(run_file(fields["chute"], tmp_path / "c.nc", factor=0.25,
                                 tan_theta=0.6, stiffness_number=5e4), root=root)
    assert long.name == "inclined_chute_t0.60_Lx20" and long.params["Lx"] == 20.0
    assert stiff.name == "inclined_chute_t0.60_kn50000"
    assert stiff.params["stiffness_number"] == 5e4
    assert [e.name for e in catalog.chute_entries(root).values()] == [own.name]
    assert [e.name for e in catalog.chute_entries(root, Lx=20.0).values()] == [long.name]
    assert [e.name for e in catalog.chute_entries(root, stiffness_number=5e4).values()] == [
        stiff.name]
    vx_max = float(catalog.chute_fields(root)["v_x"].max())
    assert float(catalog.chute_fields(root, Lx=20.0)["v_x"].max()) == pytest.approx(0.5 * vx_max)
    assert float(catalog.chute_fields(root, stiffness_number=5e4)["v_x"].max()) == (
        pytest.approx(0.25 * vx_max))
    with pytest.raises(CatalogError, match=r"no chute dem_fields for tan\(theta\)"):
        catalog.chute_entries(root, Lx=40.0)


def test_planar_views_refuse_two_entries_for_one_run(fields, root, tmp_path):
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    catalog.add(run_file(fields["planar"], tmp_path / "b.nc", V_wall=2.0), root=root)
    assert list(pool_catalog_planar(root)["run"].to_series().unique()) == [
        "simple_shear_V1.0", "simple_shear_V2.0"]
    catalog.add(run_file(fields["planar"], tmp_path / "c.nc", factor=1.001, V_wall=1.0),
                name="simple_shear_rerun", root=root)
    for view in (catalog.planar_fields, pool_catalog_planar):
        with pytest.raises(CatalogError, match="'simple_shear_V1.0' and 'simple_shear_rerun'"):
            view(root)
    # a run parameter chooses
    assert list(catalog.planar_fields(root, V_wall=2.0)) == ["simple_shear_V2.0"]


def test_another_seed_is_another_realisation_not_a_competitor(fields, root, tmp_path):
    """Independent realisations (seeds) of one run are separate entries, named by their seed,
    pooled as separate runs and chosen by ``seed=``; a seed-less entry is the default seed's."""
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    catalog.add(run_file(fields["planar"], tmp_path / "b.nc", factor=1.001, V_wall=1.0, seed=2),
                root=root)
    assert list(pool_catalog_planar(root)["run"].to_series().unique()) == [
        "simple_shear_V1.0", "simple_shear_V1.0_seed2"]
    assert list(catalog.planar_fields(root, seed=2)) == ["simple_shear_V1.0_seed2"]
    assert int(catalog.open_entry("simple_shear_V1.0_seed2", root)["seed"]) == 2
    assert list(catalog.planar_fields(root, seed=12345)) == ["simple_shear_V1.0"]
    # the chute views read one realisation per angle: two compete unless seed= picks one
    catalog.add(run_file(fields["chute"], tmp_path / "c.nc", tan_theta=0.6), root=root)
    catalog.add(run_file(fields["chute"], tmp_path / "d.nc", factor=0.5, tan_theta=0.6, seed=2),
                root=root)
    with pytest.raises(CatalogError, match="'inclined_chute_t0.60' and 'inclined_chute_t0.60_s"):
        catalog.chute_entries(root)
    assert [e.name for e in catalog.chute_entries(root, seed=12345).values()] == [
        "inclined_chute_t0.60"]
    second = catalog.chute_fields(root, seed=2)
    assert int(second["seed"]) == 2 and float(second["v_x"].max()) == pytest.approx(
        0.5 * float(catalog.chute_fields(root, seed=12345)["v_x"].max()))


def test_an_excluded_entry_is_in_no_view_and_keeps_its_reason(fields, root, tmp_path):
    """``exclude`` leaves an entry out of the planar pool and the chute views (its file and
    index line stay, with the reason); including it again, or replacing it, restores it."""
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    catalog.add(run_file(fields["planar"], tmp_path / "b.nc", factor=1.001, V_wall=2.0),
                root=root)
    catalog.add(run_file(fields["chute"], tmp_path / "c.nc", tan_theta=0.6), root=root)
    catalog.add(run_file(fields["chute"], tmp_path / "d.nc", factor=0.5, tan_theta=0.6, seed=2),
                root=root)
    catalog.exclude(["simple_shear_V2.0", "inclined_chute_t0.60"], "drifts", root=root)
    index = catalog.load_index(root)
    assert index["simple_shear_V2.0"].excluded == "drifts" and not index["simple_shear_V1.0"].excluded
    assert (root / index["simple_shear_V2.0"].file).is_file()
    assert list(pool_catalog_planar(root)["run"].to_series().unique()) == ["simple_shear_V1.0"]
    # the one realisation left is the chute view's, without seed=
    assert [e.name for e in catalog.chute_entries(root).values()] == ["inclined_chute_t0.60_seed2"]
    with pytest.raises(CatalogError, match="it has none"):
        catalog.chute_entries(root, seed=12345)
    # an unknown name changes nothing
    before = (root / "index.json").read_text()
    with pytest.raises(CatalogError, match="no entry 'simple_shear_V9.0'"):
        catalog.exclude(["simple_shear_V1.0", "simple_shear_V9.0"], "x", root=root)
    assert (root / "index.json").read_text() == before
    catalog.exclude(["simple_shear_V2.0"], "", root=root)
    assert len(catalog.planar_entries(root)) == 2
    catalog.add(run_file(fields["chute"], tmp_path / "e.nc", factor=0.7, tan_theta=0.6),
                replace=True, root=root)  # new data for the excluded entry
    assert not catalog.load_index(root)["inclined_chute_t0.60"].excluded


def test_catalog_exclude_command_needs_a_reason(fields, root, tmp_path, monkeypatch):
    from granflow.cli import main

    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    exclude = catalog.exclude
    monkeypatch.setattr(catalog, "exclude", lambda names, reason: exclude(names, reason, root))
    result = CliRunner().invoke(main, ["catalog", "exclude", "simple_shear_V1.0", "--reason", " "])
    assert result.exit_code != 0 and "reason" in result.output
    assert not catalog.load_index(root)["simple_shear_V1.0"].excluded
    result = CliRunner().invoke(main, ["catalog", "exclude", "simple_shear_V1.0", "--reason",
                                       "too short"])
    assert result.exit_code == 0, result.output
    assert catalog.load_index(root)["simple_shear_V1.0"].excluded == "too short"
    result = CliRunner().invoke(main, ["catalog", "exclude", "nope", "--reason", "r"])
    assert result.exit_code != 0 and "'nope'" in result.output


# ---------------------------------------------------------------------------------------------
# add refuses duplicates


def test_add_refuses_a_file_already_in_the_catalog(fields, root, tmp_path):
    path = run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0)
    catalog.add(path, root=root)
    before = (root / "index.json").read_bytes()
    with pytest.raises(CatalogError, match="already in the catalog as 'simple_shear_V1.0'"):
        catalog.add(path, name="simple_shear_copy", root=root)
    assert (root / "index.json").read_bytes() == before
    assert pool_catalog_planar(root).sizes["point"] == fields["planar"].sizes["z"]


def test_add_refuses_a_name_that_differs_only_in_number_formatting(fields, root, tmp_path):
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    other = run_file(fields["planar"], tmp_path / "b.nc", factor=1.001, V_wall=1.0)
    for name in ("simple_shear_V1", "simple_shear_V01.00"):
        with pytest.raises(CatalogError, match="differs from the catalog entry 'simple_shear_V1.0"):
            catalog.add(other, name=name, replace=True, root=root)
    assert list(catalog.load_index(root)) == ["simple_shear_V1.0"]


def test_one_naming_function_writes_every_number_one_way():
    from granflow.catalog.naming import entry_name, name_key

    assert entry_name("simple_shear", {"V_wall": 1}) == "simple_shear_V1.0"
    assert entry_name("simple_shear", {"V_wall": 0.25}) == "simple_shear_V0.25"  # not V0.2
    assert entry_name("concave", {"G_concave": 0.01}) == "concave_G0.010"
    assert entry_name("vertical_chute", {"P_wall": 8.0}) == "vertical_chute_P8"
    assert entry_name("inclined_chute", {"tan_theta": 0.6}, "dem_snapshot") == (
        "inclined_chute_t0.60_snapshot")
    assert entry_name("shear_gravity", {"V_wall": 1.0, "seed": 12345}) == "shear_gravity_V1.0"
    assert entry_name("shear_gravity", {"V_wall": 1.0, "seed": 2}, "dem_snapshot") == (
        "shear_gravity_V1.0_seed2_snapshot")
    assert name_key("simple_shear_V1") == name_key("simple_shear_V1.0")
    assert name_key("concave_G0.01") == name_key("concave_G0.010")
    assert name_key("simple_shear_V0.2") != name_key("simple_shear_V0.25")


def test_a_run_in_another_box_or_stiffness_gets_its_own_name_and_parameters():
    """The quick scale's box lengths and stiffness are no run parameters; any other box or
    stiffness is, and is named."""
    from dataclasses import asdict

    from granflow.catalog.naming import entry_name
    from granflow.catalog.store import run_params
    from granflow.scenes import make_scene

    quick = asdict(make_scene("tilted_chute", "quick", P_wall=6.0, seed=3))
    paper_box = asdict(make_scene("tilted_chute", "quick", P_wall=6.0, seed=3, Lx=20, Ly=16))
    assert run_params("tilted_chute", "quick", quick) == {
        "P_wall": 6.0, "G": 1.0, "theta_deg": 60.0, "V_wall": 0.0, "G_concave": 0.0, "seed": 3}
    assert run_params("tilted_chute", "quick", paper_box) == {
        **run_params("tilted_chute", "quick", quick), "Lx": 20.0, "Ly": 16.0}
    assert entry_name("tilted_chute", run_params("tilted_chute", "quick", paper_box)) == (
        "tilted_chute_P6_Lx20_Ly16_seed3")
    # the paper scale's own box is its default: not in the name
    paper = asdict(make_scene("simple_shear", "paper"))
    assert entry_name("simple_shear", run_params("simple_shear", "paper", paper)) == (
        "simple_shear_V1.0")
    # a chute 40 d long at quick scale
    chute = asdict(make_scene("inclined_chute", "quick", tan_theta=0.6, Lx=40))
    assert entry_name("inclined_chute", run_params("inclined_chute", "quick", chute)) == (
        "inclined_chute_t0.60_Lx40")
    # stiffer particles than the scale's k_n/(P d) = 1e4; the paper scale's 1e5 is its own
    stiff = asdict(make_scene("inclined_chute", "quick", tan_theta=0.6, seed=2,
                              stiffness_number=5e4))
    assert run_params("inclined_chute", "quick", stiff)["stiffness_number"] == 5e4
    assert entry_name("inclined_chute", run_params("inclined_chute", "quick", stiff)) == (
        "inclined_chute_t0.60_kn50000_seed2")
    assert "stiffness_number" not in run_params("simple_shear", "paper", paper)


@pytest.mark.parametrize("name", ["../escape", "a/b", ".hidden"])
def test_add_refuses_a_name_that_is_no_file_name(fields, root, tmp_path, name):
    with pytest.raises(CatalogError, match="entry name"):
        catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), name=name,
                    root=root)
    assert not (root / "index.json").exists()


def test_verify_reports_duplicates_an_edited_or_merged_index_holds(fields, root, tmp_path):
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    index = json.loads((root / "index.json").read_text())
    (one,) = index["entries"]
    index["entries"] += [dict(one, name="simple_shear_copy"), dict(one, name="simple_shear_V1")]
    (root / "index.json").write_text(json.dumps(index))
    problems = catalog.verify(root)
    assert ("entries simple_shear_V1 and simple_shear_V1.0 and simple_shear_copy hold the same "
            "file (sha256)") in problems
    assert ("entry names simple_shear_V1 and simple_shear_V1.0 differ only in number formatting"
            in problems)


# ---------------------------------------------------------------------------------------------
# calibrate writes to the catalog only when asked


def test_calibrate_registers_only_with_register(monkeypatch, tmp_path, root, catalog_at_root):
    import granflow.calibrate
    import granflow.workflow
    from granflow.cli import main

    def fake_calibration(pooled, settings):
        ds = xr.Dataset({k: ((), 1 / 6, {"long_name": f"Theta exponent {k}", "units": "1"})
                         for k in ("p1", "p2")})
        return ds.assign_attrs(cf_global_attrs("SYNTHETIC calibration", "tests", "synthetic"))

    monkeypatch.setattr(granflow.calibrate, "calibrate", fake_calibration)
    monkeypatch.setattr(granflow.workflow, "pool_catalog_planar", lambda root, scale: xr.Dataset())
    out = tmp_path / "cal.nc"
    result = CliRunner().invoke(main, ["calibrate", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.exists() and catalog.load_index(root) == {}
    result = CliRunner().invoke(main, ["calibrate", "--out", str(out), "--register"])
    assert result.exit_code == 0, result.output
    assert list(catalog.load_index(root)) == ["calibration_quick"]


# ---------------------------------------------------------------------------------------------
# concurrent and interrupted adds


def _slow_add(path, root, barrier):
    """``catalog.add`` with a slow checksum, started when every worker is ready (a child)."""
    import time

    import granflow.catalog.store as store

    real = store.sha256

    def slow(p):
        time.sleep(0.2)
        return real(p)

    store.sha256 = slow
    barrier.wait()
    catalog.add(path, root=root)


def test_concurrent_adds_lose_no_entry(fields, root, tmp_path):
    ctx = multiprocessing.get_context("fork")
    n = 5
    paths = [run_file(fields["planar"], tmp_path / f"{i}.nc", V_wall=i + 1.0) for i in range(n)]
    barrier = ctx.Barrier(n)
    procs = [ctx.Process(target=_slow_add, args=(p, root, barrier)) for p in paths]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
    assert [p.exitcode for p in procs] == [0] * n
    assert sorted(catalog.load_index(root)) == [f"simple_shear_V{i + 1}.0" for i in range(n)]
    assert catalog.verify(root) == []


def _add_killed_after_copy(path, root):
    """``catalog.add`` that is killed (SIGKILL) right after copying the file in (a child)."""
    real = shutil.copyfile

    def copy_then_die(src, dst):
        real(src, dst)
        os.kill(os.getpid(), signal.SIGKILL)

    shutil.copyfile = copy_then_die
    catalog.add(path, root=root)


def test_a_killed_add_leaves_a_reported_ignored_temporary_the_next_add_removes(fields, root,
                                                                               tmp_path):
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    proc = multiprocessing.get_context("fork").Process(
        target=_add_killed_after_copy,
        args=(run_file(fields["planar"], tmp_path / "b.nc", V_wall=2.0), root))
    proc.start()
    proc.join(60)
    assert proc.exitcode == -signal.SIGKILL
    left = [p for p in root.rglob("*") if p.is_file() and p.name != "index.json"
            and "simple_shear_V1.0" not in p.name]
    assert len(left) == 1 and left[0].stat().st_size > 0
    rel = left[0].relative_to(root).as_posix()
    assert any(rel in p and "temporary" in p for p in catalog.verify(root))
    if shutil.which("git") and (REPO / ".git").exists():
        ignored = subprocess.run(["git", "-C", str(REPO), "check-ignore", "-q", "--no-index",
                                  f"catalog/{rel}"])
        assert ignored.returncode == 0, f"git would commit catalog/{rel}"
    catalog.add(run_file(fields["planar"], tmp_path / "c.nc", V_wall=3.0), root=root)
    assert not left[0].exists()
    assert catalog.verify(root) == []


def test_verify_reports_every_unlisted_file(fields, root, tmp_path):
    catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    (root / "README.md").write_text("about\n")
    strays = ["dem_fields/.simple_shear_V2.0-0123456789.nc.k2j3h4g5", "dem_fields/stray.nc",
              "notes.txt", "solver/deep/x.bin"]
    for rel in strays:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(b"x")
    problems = catalog.verify(root)
    assert sorted(p.split(" ")[0] for p in problems) == sorted(strays)


# ---------------------------------------------------------------------------------------------
# opening checks the file


def test_opening_checks_size_and_on_request_the_checksum(fields, root, tmp_path):
    entry = catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    path = root / entry.file
    data = bytearray(path.read_bytes())
    v_x = xr.open_dataset(path)["v_x"].values
    value = next(v for v in v_x if np.isfinite(v) and bytes(data).count(v.tobytes()) == 1)
    at = bytes(data).find(value.tobytes())
    data[at] ^= 0x01  # the lowest mantissa byte: same size, only the checksum sees it
    path.write_bytes(bytes(data))
    z = int(np.flatnonzero(v_x == value)[0])
    assert float(catalog.planar_fields(root)["simple_shear_V1.0"]["v_x"][z]) != value
    with pytest.raises(CatalogError, match="'simple_shear_V1.0'.*sha256"):
        catalog.planar_fields(root, verify=True)
    with pytest.raises(CatalogError, match="'simple_shear_V1.0'.*sha256"):
        catalog.open_tree(root, verify=True)
    with open(path, "ab") as fh:
        fh.write(b"\0")
    with pytest.raises(CatalogError, match="'simple_shear_V1.0'.*bytes"):
        pool_catalog_planar(root)
    path.unlink()
    with pytest.raises(CatalogError, match="'simple_shear_V1.0'.*missing"):
        catalog.open_entry("simple_shear_V1.0", root)


# ---------------------------------------------------------------------------------------------
# schema: dims


def test_a_trajectory_is_not_a_snapshot(root, tmp_path):
    traj = synthetic_trajectory(n_frames=10)
    traj.attrs.update(cf_global_attrs("SYNTHETIC trajectory", "tests", "synthetic"),
                      scene="simple_shear", scene_params=json.dumps({"V_wall": 1.0}))
    for var in traj.variables.values():
        var.attrs.setdefault("long_name", "synthetic")
        var.attrs.setdefault("units", "1")
    traj.to_netcdf(tmp_path / "t.nc")
    with pytest.raises(CatalogError, match="dem_snapshot.*frame"):
        catalog.add(tmp_path / "t.nc", kind="dem_snapshot", root=root)
    assert not (root / "index.json").exists()


def test_solver_fields_must_be_on_the_cross_section(root, tmp_path):
    ds = xr.Dataset({v: (("y", "z", "frame"), np.zeros((2, 3, 4)), {"long_name": v, "units": "1"})
                     for v in ("v_x", "v_y", "v_z", "P")},
                    attrs=cf_global_attrs("SYNTHETIC solver output", "tests", "synthetic"))
    ds.to_netcdf(tmp_path / "s.nc")
    with pytest.raises(CatalogError, match="dims.*'frame'"):
        catalog.add(tmp_path / "s.nc", kind="solver", name="s", root=root)


# ---------------------------------------------------------------------------------------------
# labelled entries stack with plain xarray


def solver_file(path, angle, z_min, n_history):
    """A solver-shaped file: fields on a 4 x 5 grid from ``z_min`` to 10, ``n_history`` rows."""
    y = (np.arange(4) + 0.5) * 0.5
    hz = (10.0 - z_min) / 5
    z = z_min + (np.arange(5) + 0.5) * hz
    Y, Z = np.meshgrid(y, z, indexing="ij")
    unit = {"units": "1", "long_name": "synthetic"}
    data = {v: (("y", "z"), Y + Z * angle + i, unit) for i, v in enumerate(("v_x", "v_y", "v_z",
                                                                            "P"))}
    data["history_residual_max"] = ("iteration", 10.0 ** -np.arange(n_history), unit)
    ds = xr.Dataset(data, coords={"y": ("y", y, unit), "z": ("z", z, unit)})
    ds.attrs.update(cf_global_attrs("SYNTHETIC solver output", "tests", "synthetic"),
                    variant="second_order", angle_tan=angle)
    ds.to_netcdf(path)
    return ds


@pytest.mark.parametrize("new_defaults", [False, True])
def test_entries_stack_along_angle_with_plain_xarray(fields, root, tmp_path, new_defaults):
    """Chute entries, planar labels and solver outputs (other z cells and history lengths at
    each angle) stack with plain xarray, under today's and the announced concat defaults."""
    for a in (0.6, 0.47):
        catalog.add(run_file(fields["chute"], tmp_path / f"c{a}.nc", factor=a, tan_theta=a),
                    root=root)
    catalog.add(run_file(fields["planar"], tmp_path / "p.nc", V_wall=2.0, P_wall=1.0), root=root)
    sols = {a: solver_file(tmp_path / f"s{a}.nc", a, z_min, n)
            for a, z_min, n in ((0.47, 3.0, 6), (0.6, 3.5, 4))}
    for a in sols:
        catalog.add(tmp_path / f"s{a}.nc", kind="solver", name=f"solver_t{a:.2f}", root=root)
    tree = catalog.open_tree(root)
    planar = tree["dem_fields/simple_shear_V2.0"]
    assert planar["geometry"].item() == "simple_shear" and float(planar["V_wall"]) == 2.0
    assert float(planar["P_wall"]) == 1.0
    chutes = [tree[f"dem_fields/inclined_chute_t{a:.2f}"].to_dataset() for a in (0.47, 0.6)]
    solvers = [tree[f"solver/solver_t{a:.2f}"].to_dataset() for a in sols]
    with xr.set_options(use_new_combine_kwarg_defaults=new_defaults):
        stacked = xr.concat(chutes, dim="angle")
        combined = xr.combine_by_coords([c.expand_dims("angle") for c in chutes],
                                        combine_attrs="drop_conflicts")
        s = xr.concat(solvers, dim="angle", join="outer")  # histories of different lengths
    for ds in (stacked, combined):
        assert list(ds["angle"].values) == [0.47, 0.6]
        for a in (0.47, 0.6):
            np.testing.assert_array_equal(ds["v_x"].sel(angle=a), fields["chute"]["v_x"] * a)
    assert s["v_x"].dims == ("angle", "y", "zeta")
    for a, ref in sols.items():
        one = s.sel(angle=a)
        np.testing.assert_array_equal(one["v_x"].values, ref["v_x"].values)
        np.testing.assert_array_equal(one["z"].values, ref["z"].values)
        np.testing.assert_allclose([one["z_min"], one["z_max"]], [{0.47: 3.0, 0.6: 3.5}[a], 10.0],
                                   rtol=1e-12)
        n = ref.sizes["iteration"]
        np.testing.assert_array_equal(one["history_residual_max"].values[:n],
                                      ref["history_residual_max"].values)
        assert np.isnan(one["history_residual_max"].values[n:]).all()


def test_remove_takes_an_entry_and_its_file_out(fields, root, tmp_path):
    entry = catalog.add(run_file(fields["planar"], tmp_path / "a.nc", V_wall=1.0), root=root)
    catalog.add(run_file(fields["planar"], tmp_path / "b.nc", factor=1.001, V_wall=2.0), root=root)
    assert catalog.remove("simple_shear_V1.0", root) == entry
    assert list(catalog.load_index(root)) == ["simple_shear_V2.0"]
    assert not (root / entry.file).exists()
    assert catalog.verify(root) == []
    with pytest.raises(CatalogError, match="no entry 'simple_shear_V1.0'"):
        catalog.remove("simple_shear_V1.0", root)
