"""The ``granflow`` command against the library calls it wraps."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from datasets import synthetic_trajectory

from granflow.coarse import coarse_grain_file

CATALOG = Path(__file__).resolve().parent.parent / "catalog"


def granflow(*args):
    return subprocess.run([sys.executable, "-m", "granflow", *args], capture_output=True, text=True)


def test_coarse_grain_command_equals_the_library(tmp_path):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=8).to_netcdf(src)
    proc = granflow("coarse-grain", str(src), "--fields", "phi,v", "--n-blocks", "4")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "run.fields.nc"
    assert proc.stdout.strip() == str(out)
    ref = coarse_grain_file(src, tmp_path / "ref.nc", fields=("phi", "v"), n_blocks=4)
    a, b = xr.load_dataset(out), xr.load_dataset(ref)
    assert "sigma_xx" not in a
    for name in ("phi", "v_x", "phi_se"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def invoke(*args):
    """The command in this process (faster than a subprocess), stderr kept apart."""
    from click.testing import CliRunner

    from granflow.cli import main

    return CliRunner().invoke(main, [str(a) for a in args])


def test_coarse_grain_command_refuses_a_missing_variable(tmp_path):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=2).drop_vars("stress_xz").to_netcdf(src)
    result = invoke("coarse-grain", src, "--fields", "sigma", "--out", tmp_path / "f.nc")
    assert result.exit_code == 2 and "stress_xz" in result.stderr, result.output
    assert not (tmp_path / "f.nc").exists()


def test_coarse_grain_of_several_trajectories_equals_one_call_each(tmp_path):
    """One process for many files gives each file the fields a call of its own gives; a bad
    file stops the command, keeps the files before it and writes nothing for itself."""
    srcs = []
    for k in range(3):
        srcs.append(tmp_path / f"r{k}.traj.nc")
        synthetic_trajectory(n_frames=4 + k).to_netcdf(srcs[-1])
    result = invoke("coarse-grain", *srcs, "--fields", "phi,v", "--n-blocks", "2")
    assert result.exit_code == 0, result.output
    outs = [tmp_path / f"r{k}.fields.nc" for k in range(3)]
    assert result.stdout.split() == [str(o) for o in outs]
    for src, out in zip(srcs, outs):
        ref = coarse_grain_file(src, tmp_path / "ref.nc", fields=("phi", "v"), n_blocks=2)
        a, b = xr.load_dataset(out), xr.load_dataset(ref)
        for name in ("phi", "v_x", "phi_se", "v_x_se"):
            np.testing.assert_array_equal(a[name].values, b[name].values)
    bad = tmp_path / "bad.traj.nc"
    synthetic_trajectory(n_frames=2).drop_vars("stress_xz").to_netcdf(bad)
    for out in outs:
        out.unlink()
    result = invoke("coarse-grain", srcs[0], bad, srcs[1], "--fields", "sigma")
    assert result.exit_code == 2 and "stress_xz" in result.stderr, result.output
    assert f"stopped at {bad} (1 of 3 written)" in result.stderr
    assert outs[0].exists() and not outs[1].exists()
    assert not (tmp_path / "bad.fields.nc").exists()
    result = invoke("coarse-grain", *srcs[:2], "--out", tmp_path / "x.nc")
    assert result.exit_code == 2 and "--out" in result.output


def test_catalog_add_of_a_bad_file_is_one_line_naming_it(tmp_path, catalog_at_root):
    from granflow import catalog

    text = tmp_path / "notes.nc"
    text.write_text("not a netCDF file at all\n")
    result = invoke("catalog", "add", text, "--kind", "solver")
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
    assert str(text) in result.stderr
    assert catalog.load_index(catalog_at_root) == {}


def test_calibrate_refuses_an_unwritable_output_before_reading_the_catalog(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = invoke("calibrate", "--out", blocker / "cal.nc")
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
    assert str(blocker) in result.stderr


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.mark.parametrize("link", ["same", "symlink", "hardlink"])
def test_coarse_grain_refuses_to_replace_its_input(tmp_path, link):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=2).to_netcdf(src)
    before = sha256(src)
    out = {"same": src, "symlink": tmp_path / "link.nc", "hardlink": tmp_path / "hard.nc"}[link]
    if link == "symlink":
        out.symlink_to(src)
    elif link == "hardlink":
        os.link(src, out)
    result = invoke("coarse-grain", src, "--out", out)
    assert result.exit_code == 2 and "is the input" in result.stderr, result.output
    assert sha256(src) == before and sha256(out) == before


def test_a_truncated_input_is_one_line_naming_it(tmp_path):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=8).to_netcdf(src)
    cut = tmp_path / "cut.nc"
    cut.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    proc = granflow("coarse-grain", str(cut), "--out", str(tmp_path / "f.nc"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert str(cut) in proc.stderr and "truncated" in proc.stderr
    assert not (tmp_path / "f.nc").exists()


def test_a_file_that_is_not_netcdf_is_named(tmp_path):
    text = tmp_path / "notes.nc"
    text.write_text("not a netCDF file at all\n")
    result = invoke("coarse-grain", text, "--out", tmp_path / "f.nc")
    assert result.exit_code == 2
    assert result.stderr == f"error: {text}: not a netCDF file\n"


@pytest.mark.parametrize("spec, culprit", [
    ("planes:dz=0.25,nz=10", "planes need z0"),        # once: a bare KeyError text
    ("planes:z0=0,dz=abc,nz=10", "dz='abc'"),          # once: no spec named
    ("planes:z0=0,nz=10.7", "nz"),                     # once: silently 10 planes
    ("planes:z0=0,nz=10,dx=0.1", "'dx'"),              # once: ignored
    ("planes:z0=0,nz=10,zmax=3", "zmax"),
    ("lines:ny=nan", "ny"),
    ("lines", "planes"),                               # once: lines on a planar run ran
])
def test_bad_grid_specs_are_refused_naming_the_key(tmp_path, spec, culprit):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=2).to_netcdf(src)   # a planar (simple shear) trajectory
    result = invoke("coarse-grain", src, "--grid", spec, "--out", tmp_path / "f.nc")
    assert result.exit_code == 2 and culprit in result.stderr, result.output
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "f.nc").exists()


def test_solve_at_an_angle_the_catalog_lacks_lists_the_angles_it_has():
    index = json.loads((CATALOG / "index.json").read_text())["entries"]
    angles = sorted({e["params"]["tan_theta"] for e in index if e["kind"] == "dem_fields"
                     and e["geometry"] == "inclined_chute" and not e["excluded"]})
    assert angles, "the committed catalog holds chute runs"
    result = invoke("solve", "--angle", 0.7)
    assert result.exit_code == 2
    assert f"it has {', '.join(f'{a:g}' for a in angles)}" in result.stderr, result.stderr


def test_the_projection_wall_time_limit_is_shown_and_can_be_set(tmp_path):
    help_text = " ".join(invoke("solve", "--help").output.split())
    assert "--max-wall-time SECONDS" in help_text and "[default: 3600.0" in help_text
    out = tmp_path / "sol.nc"
    proc = granflow("solve", "--angle", "0.6", "--solver", "projection", "--max-wall-time",
                    "1e-6", "--out", str(out))
    assert proc.returncode == 3, proc.stderr              # the solver did not converge in time
    assert "projection not steady after 50 steps" in proc.stderr
    assert not out.exists()
    steady = invoke("solve", "--angle", 0.6, "--max-wall-time", 10, "--out", out)
    assert steady.exit_code == 2 and "--max-wall-time" in steady.stderr


@pytest.mark.parametrize("option, value", [("--frames", "2:x"), ("--frames", "1:2:3"),
                                           ("--kinds", "0,mobile")])
def test_bad_frame_windows_and_kinds_name_the_option(tmp_path, option, value):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=2).to_netcdf(src)
    result = invoke("coarse-grain", src, option, value, "--out", tmp_path / "f.nc")
    assert result.exit_code == 2 and option in result.stderr, result.output
