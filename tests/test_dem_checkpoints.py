"""Checkpoints, kills and resumes of ``granflow run`` against an uninterrupted run of the same
tiny scene, bit for bit; refusal of outputs and work folders that are in the way.

Every run is a ``granflow run`` process of its own, as a user runs it.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import granflow.dem.runner as runner_module
from granflow.coarse import coarse_grain_file
from granflow.dem import RunError, Runner
from granflow.dem.snapshot import snapshot
from granflow.scenes import make_scene

pytestmark = pytest.mark.lammps

SCENE = ["simple_shear", "--scale", "tiny", "--set", "n_frames=4", "--set", "t_settle=30"]
COMMAND = "granflow run simple_shear --scale tiny --set n_frames=4 --set t_settle=30.0"


def granflow_run(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "granflow", "run", *SCENE, *args],
                          capture_output=True, text=True, **kwargs)


def assert_same_trajectory(a, b):
    """Every variable and coordinate equal bit for bit (NaN where NaN)."""
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


def state_of(out):
    return json.loads((out.with_name(out.name + ".work") / "state.json").read_text())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The scene run once without interruption and with no checkpoint but the phase starts."""
    out = tmp_path_factory.mktemp("reference") / "ref.nc"
    proc = granflow_run("--out", str(out), "--checkpoint-every", "inf")
    assert proc.returncode == 0, proc.stderr
    return out, xr.load_dataset(out)


@pytest.fixture(scope="module")
def every_segment(tmp_path_factory):
    """The scene with a checkpoint after every segment, run over a killed run's work folder and
    an existing trajectory (``--overwrite``): its stderr, and the phase of each checkpoint."""
    out = tmp_path_factory.mktemp("every") / "every.nc"
    assert granflow_run("--out", str(out), "--halt-after-checkpoint", "2").returncode == 137
    out.write_text("an older trajectory")
    proc = granflow_run("--out", str(out), "--checkpoint-every", "0", "--overwrite")
    assert proc.returncode == 0, proc.stderr
    phases = [phase for _, phase in re.findall(r"checkpoint (\d+): phase (\w+)", proc.stderr)]
    return out, phases


def halt_in(phases, phase):
    """A checkpoint number in the middle of ``phase``'s checkpoints (numbered from 1)."""
    numbers = [k + 1 for k, p in enumerate(phases) if p == phase]
    assert len(numbers) >= 3, (phase, phases)
    return numbers[len(numbers) // 2]


def test_checkpoints_do_not_change_the_trajectory(reference, every_segment):
    """A checkpoint after every segment against none: the same bits."""
    out, phases = every_segment
    assert len(phases) > 50
    assert_same_trajectory(xr.load_dataset(out), reference[1])


@pytest.mark.parametrize("phases_killed", [("settle",), ("flow", "sample")])
def test_killed_run_resumes_to_the_uninterrupted_trajectory(reference, every_segment, tmp_path,
                                                            phases_killed):
    """Killed (as by SIGKILL) right after a checkpoint of the named phases, resumed each time."""
    out = tmp_path / "killed.nc"
    halts = [halt_in(every_segment[1], phase) for phase in phases_killed]
    for k, (halt, phase) in enumerate(zip(halts, phases_killed)):
        args = ["--out", str(out), "--checkpoint-every", "0", "--halt-after-checkpoint", str(halt)]
        assert granflow_run(*args, *(["--resume"] if k else [])).returncode == 137
        assert not out.exists()  # nothing that looks complete
        assert state_of(out)["phase"] == phase
    again = granflow_run("--out", str(out))
    assert again.returncode == 2
    assert "--resume" in again.stderr and "--overwrite" in again.stderr
    # as if the run had been started under another commit: provenance keeps that one first
    state_path = out.with_name(out.name + ".work") / "state.json"
    state_path.write_text(json.dumps(state_of(out) | {"git_commits": ["commit-at-start"]}))
    resumed = granflow_run("--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert not out.with_name(out.name + ".work").exists()
    ds = xr.load_dataset(out)
    assert_same_trajectory(ds, reference[1])
    assert ds.attrs["git_commit"] == ds.attrs["granflow_git_commit"] == "commit-at-start"
    assert json.loads(ds.attrs["git_commits"])[0] == "commit-at-start"
    first, *more = ds.attrs["history"].splitlines()
    assert first.endswith(f"{COMMAND} --out killed.nc")
    assert len(more) == len(halts) and all(s.endswith("--out killed.nc --resume") for s in more)
    assert not any(str(tmp_path) in str(v) for v in ds.attrs.values())


def test_interrupt_stops_within_a_second_and_lost_work_is_counted(tmp_path):
    """Ctrl-C during settling (made long enough to be caught in it): exit 130 at once, the
    checkpoint at the start of settling stays, and ``--resume`` completes the run with
    ``wall_time_total_s`` counting the work lost in between (bit identity after a resume is
    :func:`test_killed_run_resumes_to_the_uninterrupted_trajectory`'s)."""
    out = tmp_path / "interrupted.nc"
    scene = [*SCENE, "--set", "t_settle=300"]
    # SIGINT at its default in the child even where the suite runs in a background job, whose
    # SIGINT is ignored and would stay ignored in the child (Python then sets no handler)
    proc = subprocess.Popen([sys.executable, "-m", "granflow", "run", *scene, "--out", str(out),
                             "--checkpoint-every", "inf"], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    state_path = out.with_name(out.name + ".work") / "state.json"
    deadline = time.monotonic() + 60
    while not state_path.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert json.loads(state_path.read_text())["phase"] == "settle"
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    _, stderr = proc.communicate(timeout=60)
    lost = time.monotonic() - t0
    assert proc.returncode == 130, stderr
    assert lost < 5.0, lost
    assert "interrupted" in stderr and "--resume" in stderr
    assert state_of(out)["step"] == 0  # the checkpoint at the start of settling
    resumed = subprocess.run([sys.executable, "-m", "granflow", "run", *scene, "--out", str(out),
                              "--resume", "--checkpoint-every", "inf"],
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    ds = xr.load_dataset(out)
    assert ds.sizes["frame"] == 4 and len(ds.attrs["history"].splitlines()) == 2
    assert ds.attrs["wall_time_total_s"] - ds.attrs["wall_time_s"] > 1.0


def test_lammps_input_replays_the_trajectory(reference, tmp_path):
    """LAMMPS itself, fed the recorded input as a file, ends at the last frame's positions and
    velocities bit for bit; the input is a loop over the segments of each phase.

    The replay ends after the last segment's restart commands, whose ``run 0`` sets the rigid
    top wall's atom velocities again from its body's (a difference of 1e-16 in v_y, where the
    body has none); the frame was gathered before them, so the wall's velocities are compared
    to 1e-14 and every other particle's bit for bit."""
    from granflow._lammps import new_lammps

    _, ds = reference
    text = ds.attrs["lammps_input"]
    runs = [ln for ln in text.splitlines() if ln.startswith("run ") and ln != "run 0 post no"]
    assert text.count("jump SELF") == 3 and len(runs) <= 6  # per phase a loop, a remainder
    assert "pre no" not in text and "read_restart" not in text
    path = tmp_path / "in.lammps"
    path.write_text(text + "\n")
    lmp = new_lammps()
    try:
        lmp.file(str(path))
        x = np.ctypeslib.as_array(lmp.gather("x", 1, 3)).reshape(-1, 3).copy()
        v = np.ctypeslib.as_array(lmp.gather("v", 1, 3)).reshape(-1, 3).copy()
        step = lmp.extract_global("ntimestep")
    finally:
        lmp.close()
    last = ds.isel(frame=-1)
    assert step == int(last["step"])
    box = json.loads(ds.attrs["box"])
    for k, axis in enumerate("xy"):
        lo, length = box[f"{axis}lo"], box[f"L{axis}"]
        wrapped = (lo + np.mod(x[:, k] - lo, length)).astype(np.float32)
        assert np.array_equal(wrapped, last[axis].values), axis
    assert np.array_equal(x[:, 2].astype(np.float32), last["z"].values)
    wall = ds["kind"].values == 2
    for k, name in enumerate(("vx", "vy", "vz")):
        v32 = v[:, k].astype(np.float32)
        assert np.array_equal(v32[~wall], last[name].values[~wall]), name
        np.testing.assert_allclose(v32[wall], last[name].values[wall], rtol=0, atol=1e-14)


def test_pieces_of_a_segment_do_not_change_the_trajectory(reference, tmp_path, monkeypatch):
    """Segments cut into ``run N pre no post no`` pieces of a few steps (for progress and
    Ctrl-C) give the same bits as whole segments."""
    monkeypatch.setattr(runner_module, "PIECE_ATOM_STEPS", 37 * 303)
    scene = make_scene("simple_shear", "tiny", n_frames=4, t_settle=30.0)
    out = Runner(scene, tmp_path / "pieces.nc", progress=False).run()
    assert_same_trajectory(xr.load_dataset(out), reference[1])


def test_provenance_records_the_command_and_no_paths_of_this_machine(reference, tmp_path):
    path, ds = reference
    assert ds.attrs["history"].endswith(f"{COMMAND} --out ref.nc")
    assert ds.attrs["wall_time_total_s"] >= ds.attrs["wall_time_s"] > 0
    snap = snapshot(path, tmp_path / "snap.nc")
    fields = coarse_grain_file(path, tmp_path / "fields.nc", fields=("phi",), n_blocks=2)
    here = (str(path.parent), str(tmp_path), os.getcwd())
    for f in (path, snap, fields):
        with xr.open_dataset(f) as d:
            for key, value in d.attrs.items():
                assert not any(p in str(value) for p in here), (f.name, key)
    with xr.open_dataset(fields) as d:
        assert d.attrs["source_trajectory"] == "ref.nc"


def test_resume_of_a_complete_run_says_so_and_changes_nothing(reference, tmp_path):
    out = tmp_path / "done.nc"
    shutil.copy(reference[0], out)
    before = out.read_bytes()
    proc = granflow_run("--out", str(out), "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "complete" in proc.stderr and proc.stdout.strip() == str(out)
    assert out.read_bytes() == before
    other = granflow_run("--set", "n_frames=5", "--out", str(out), "--resume")
    assert other.returncode == 2 and "other scene parameters" in other.stderr


def test_an_existing_trajectory_is_not_overwritten(tmp_path):
    out = tmp_path / "exists.nc"
    out.write_text("a finished trajectory")
    proc = granflow_run("--out", str(out))
    assert proc.returncode == 2
    assert "exists" in proc.stderr and "--overwrite" in proc.stderr
    assert out.read_text() == "a finished trajectory"
    assert not out.with_name(out.name + ".work").exists()


class _FailsAtStart(Runner):
    def _start(self):
        self.cmd("not_a_lammps_command")


class _FailsAfterACheckpoint(Runner):
    def _settle(self):
        self.cmd("not_a_lammps_command")


def test_a_failed_run_says_how_to_go_on_and_leaves_nothing_in_the_way(tmp_path):
    scene = make_scene("simple_shear", "tiny")
    out = tmp_path / "failed.nc"
    work = out.with_name(out.name + ".work")
    with pytest.raises(RunError, match="nothing was kept"):
        _FailsAtStart(scene, out, progress=False).run()
    assert not work.exists()
    with pytest.raises(RunError, match="(?s)not_a_lammps_command.*--resume.*--overwrite"):
        _FailsAfterACheckpoint(scene, out, progress=False).run()
    assert (work / "state.json").exists()
    with pytest.raises(RunError, match="--resume.*--overwrite"):
        Runner(scene, out)
    Runner(scene, out, overwrite=True)
    assert not work.exists()
