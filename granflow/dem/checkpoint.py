"""Checkpoints of a DEM run: the work folder, its state file, and restoring LAMMPS from it.

A run writes into ``<out>.work/``: a LAMMPS restart file, the frames gathered so far in blocks
(``frames_*.npz``), ``state.json`` (:class:`RunState`: phase, step, detector, provenance) and
``wall_time.json`` (every second the run's sessions spent, kills included).  ``state.json`` is
replaced last and atomically, so it always names a complete checkpoint.

A restart file does not hold everything a run needs to continue exactly, and LAMMPS has two
defects on the way back that :func:`restore_commands` and :func:`number_pair_styles_from_zero`
work around:

- ``gran/hooke/history`` does not store its ``limit_damping`` flag in the restart file and
  leaves it uninitialised when it is rebuilt from one (valgrind: a conditional jump on an
  uninitialised value in ``PairGranHookeHistory::compute`` after ``read_restart``); a non-zero
  value clips the normal force at zero, another contact law.  The pair style is re-issued after
  ``read_restart``, which sets the flag.
- the contact history of a granular pair style lives in a fix named after a per-process count of
  pair styles (``NEIGH_HISTORY_HH<n>``), and a restart file's history is only restored into a fix
  of the same name: a resume in a process that had created other pair styles first lost every
  contact's tangential spring without a word.  The count is reset to zero for every instance.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from granflow.scenes.base import DECOMPOSITION

STATE_VERSION = 2
PHASES = ("settle", "flow", "sample")
#: The fix of the pair style's contact history, given that pair styles are numbered from zero.
HISTORY_FIX = "NEIGH_HISTORY_HH0"


class RunError(RuntimeError):
    """A run that cannot start or continue; the message says why."""


class RunComplete(RunError):
    """``--resume`` found the run's trajectory complete: there is nothing to continue."""


@dataclass
class RunState:
    """What a checkpoint holds besides the LAMMPS restart file.

    ``*_step`` mark the phase boundaries (``flow_end_step`` is 0 until steady state is decided);
    ``after_settle_commands`` are the commands that froze the walls or base, which depend on the
    settled packing and are part of the run's LAMMPS input.
    """

    scene: dict
    phase: str = "settle"
    step: int = 0
    settle_end_step: int = 0
    flow_start_step: int = 0
    flow_end_step: int = 0
    sample_start_step: int = 0
    frames_done: int = 0
    blocks: list = field(default_factory=list)
    restart: str | None = None
    detector: dict | None = None
    steady: dict = field(default_factory=dict)
    after_settle_commands: list = field(default_factory=list)
    run_seconds: float = 0.0
    wall_seconds: float = 0.0
    atom_steps: float = 0.0
    n_checkpoints: int = 0
    #: ``[UTC time, command]`` of every session (the start and each resume)
    sessions: list = field(default_factory=list)
    #: git commit of the code at the start and at each resume that changed it
    git_commits: list = field(default_factory=list)
    #: LAMMPS's timing breakdown summed over the runs so far (:func:`granflow.dem.timing.add_runs`)
    timing: dict = field(default_factory=dict)
    version: int = STATE_VERSION

    def save(self, path: Path) -> None:
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.__dict__, indent=1, default=float))
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> "RunState":
        data = json.loads(path.read_text())
        if data.get("version") != STATE_VERSION:
            raise RunError(
                f"the checkpoint at {path.parent} was written by another granflow version "
                f"(state version {data.get('version')}, this one reads {STATE_VERSION}); finish "
                "it with that version, or start afresh with --overwrite")
        return cls(**data)


def work_dir_for(out: Path) -> Path:
    return out.with_name(out.name + ".work")


def resume_hint(work: Path, state: RunState | None) -> str:
    """How to go on from the work folder a failed or interrupted run left."""
    if state is None or not state.n_checkpoints:
        return "nothing was kept"
    return (f"its last checkpoint (phase {state.phase}, step {state.step}) is in {work}: "
            "continue with --resume, or start afresh with --overwrite")


def prepare_output(out: Path, spec: dict, scene_params: str, resume: bool,
                   overwrite: bool) -> RunState | None:
    """Check the output and the work folder before anything runs.

    Returns the checkpoint's state to continue from (``resume``) or ``None`` for a fresh start,
    after removing a stale work folder when ``overwrite`` is set.  A finished trajectory is only
    replaced with ``overwrite`` (atomically, at the end of the new run).

    Raises
    ------
    RunComplete
        ``resume`` and the trajectory at ``out`` is a complete run of the same scene.
    RunError
        Anything else that stands in the way, with what to do about it.
    """
    work = work_dir_for(out)
    state_path = work / "state.json"
    if resume and overwrite:
        raise RunError("--resume continues a run and --overwrite starts afresh: choose one")
    if resume:
        if state_path.exists():
            state = RunState.load(state_path)
            if state.scene != spec:
                diff = sorted(k for k in spec if state.scene.get(k) != spec.get(k))
                raise RunError(f"--resume: scene parameters differ from the checkpoint's: {diff}")
            return state
        if out.exists():
            _check_complete(out, scene_params)
        raise RunError(f"--resume: no checkpoint at {work} and no trajectory at {out}")
    if state_path.exists():
        if not overwrite:
            raise RunError(f"an unfinished run of {out.name} exists: "
                           + resume_hint(work, RunState.load(state_path)))
        shutil.rmtree(work)
    if out.exists() and not overwrite:
        raise RunError(f"{out} exists (a finished trajectory); pass --overwrite to replace it, "
                       "or choose another --out")
    return None


def _check_complete(out: Path, scene_params: str) -> None:
    import xarray as xr

    try:
        with xr.open_dataset(out) as ds:
            params, n_frames = ds.attrs.get("scene_params"), ds.sizes.get("frame", 0)
    except (OSError, ValueError) as exc:
        raise RunError(f"--resume: {out} is not a readable trajectory ({exc})") from None
    if params != scene_params:
        raise RunError(f"--resume: {out} is a complete run of other scene parameters; "
                       "choose another --out, or pass --overwrite (without --resume) to replace it")
    raise RunComplete(f"{out} is complete ({n_frames} frames); nothing to resume")


def restore_commands(restart: Path, scene, phase: str, sampling: list[str]) -> list[str]:
    """The commands that put a new LAMMPS instance where the checkpoint left the run.

    ``read_restart`` restores atoms, velocities, contact histories, groups and the box, but not
    how the box is split across MPI ranks, so the decomposition comes first; the pair style is
    re-issued (see the module docstring), then everything a restart file does not keep:
    settings, the phase's fixes and monitors, and ``sampling`` (the frame computes).
    """
    lines = [DECOMPOSITION, f"read_restart {restart}",
             *scene.resolved_material.lammps_pair_commands(),
             *scene.commands_settings()]
    if phase == "settle":
        return lines + scene.commands_settle()
    return lines + scene.commands_flow() + sampling


def number_pair_styles_from_zero(lmp) -> None:
    """Reset LAMMPS's per-process count of pair styles, so that the next pair style's contact
    history is :data:`HISTORY_FIX` in every instance (see the module docstring).

    A LAMMPS build without that symbol is left alone; :func:`check_history_fix` then refuses
    what would go wrong.
    """
    try:
        ctypes.c_int.in_dll(lmp.lib, "_ZN9LAMMPS_NS4Pair14instance_totalE").value = 0
    except ValueError:
        pass


def check_history_fix(lmp) -> None:
    """Refuse to go on when the pair style's contact history is not :data:`HISTORY_FIX`, the fix
    a checkpoint's restart file restores it into."""
    ids = {n for n in lmp.available_ids("fix") if n.startswith("NEIGH_HISTORY_HH")}
    if not ids <= {HISTORY_FIX, "NEIGH_HISTORY_HH_DUMMY0"}:
        raise RunError(f"LAMMPS keeps the contact history in fix {sorted(ids)}, not "
                       f"{HISTORY_FIX}: a restart file would not restore it; run in a fresh "
                       "process")
