"""The LAMMPS driver: phases, steady-state detection, frame sampling and checkpoints.

A run has three phases:

1. ``build``: insert and settle the packing, then freeze walls or base (the scene's commands);
2. ``flow``: drive the flow and read the scene's ``mon_*`` monitors every ``monitor_dt`` until
   :class:`~granflow.dem.steady.SteadyStateDetector` finds a plateau (or ``t_steady_max`` passes);
3. ``sample``: gather ``n_frames`` frames, ``frame_dt`` apart, by atom id.

Checkpoints (a LAMMPS restart file, the frames gathered so far and ``state.json``) go into
``<out>.work/`` at every phase change and every ``checkpoint_every`` wall seconds; ``resume=True``
continues from the last one.  The trajectory is written atomically once complete and the work
folder removed, so a file at ``out`` is always a whole run.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granflow._lammps import lammps_module, load_libmpi
from granflow.dem.steady import SteadyStateDetector
from granflow.dem.timing import LogTail, add_runs, parse_runs, summary
from granflow.dem.trajectory import (
    assemble,
    gather_frame,
    provenance_attrs,
    save_block,
    static_particle_data,
    write_trajectory,
)
from granflow.io import check_writable, git_commit
from granflow.scenes import Scene, scene_spec

STATE_VERSION = 1


class RunError(RuntimeError):
    """A run that cannot start or continue; the message says why."""


class NotSteadyError(RunError):
    """The flow did not reach steady state within ``t_steady_max``."""


@dataclass
class RunState:
    """What a checkpoint holds besides the LAMMPS restart file."""

    scene: dict
    phase: str = "build"
    step: int = 0
    settle_end_step: int = 0
    flow_start_step: int = 0
    sample_start_step: int = 0
    frames_done: int = 0
    blocks: list = field(default_factory=list)
    restart: str | None = None
    detector: dict | None = None
    steady: dict = field(default_factory=dict)
    run_seconds: float = 0.0
    wall_seconds: float = 0.0
    atom_steps: float = 0.0
    commands: list = field(default_factory=list)
    n_checkpoints: int = 0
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
        return cls(**json.loads(path.read_text()))


def work_dir_for(out: Path) -> Path:
    return out.with_name(out.name + ".work")


class Runner:
    """Drive one scene through its phases in an in-process LAMMPS (one rank per process).

    Parameters
    ----------
    scene : Scene
        A validated scene.
    out : path
        Trajectory file to write.
    resume : bool
        Continue from the checkpoint in ``<out>.work/``.
    omp_threads : int
        OpenMP threads (``-sf omp -pk omp N``); 1 runs the plain styles.
    checkpoint_every : float
        Wall seconds between checkpoints (0: after every chunk).
    progress : bool or None
        Progress bar; ``None`` shows it only on a terminal.
    halt_after_checkpoint : int or None
        Testing aid: end the process abruptly (exit 137) right after that many checkpoints,
        as a kill would.
    """

    def __init__(self, scene: Scene, out, resume=False, omp_threads=1, checkpoint_every=300.0,
                 progress=None, halt_after_checkpoint=None):
        self.scene = scene.validate()
        self.out = check_writable(Path(out))
        self.work = work_dir_for(self.out)
        self.omp_threads = int(omp_threads)
        self.checkpoint_every = float(checkpoint_every)
        self.halt_after_checkpoint = halt_after_checkpoint
        self.progress_flag = progress
        self.state_path = self.work / "state.json"
        if resume:
            if not self.state_path.exists():
                raise RunError(f"--resume: no checkpoint at {self.state_path}")
            self.state = RunState.load(self.state_path)
            spec = scene_spec(self.scene)
            if self.state.scene != spec:
                diff = sorted(k for k in self.state.scene if self.state.scene.get(k) != spec.get(k))
                raise RunError(f"--resume: scene parameters differ from the checkpoint's: {diff}")
        else:
            if self.state_path.exists():
                raise RunError(
                    f"a checkpoint of an unfinished run exists at {self.work}; "
                    "continue it with --resume or delete that folder")
            self.state = RunState(scene=scene_spec(self.scene))
        commit = git_commit()
        if not self.state.git_commits or self.state.git_commits[-1] != commit:
            self.state.git_commits.append(commit)
        self.lmp = None
        self.rank = 0
        self.pending_setup = True
        self.frames, self.frame_steps, self.frame_times = [], [], []
        self.last_checkpoint = time.monotonic()
        self.wall_mark = time.monotonic()
        self.bar = None

    # ---- LAMMPS plumbing ------------------------------------------------------------------
    def _open(self):
        args = ["-log", "none", "-screen", "none", "-nocite"]
        if self.omp_threads > 1:
            args += ["-sf", "omp", "-pk", "omp", str(self.omp_threads)]
        load_libmpi()
        self.lmp = lammps_module().lammps(cmdargs=args)
        self.rank = self.lmp.extract_setting("world_rank")
        self.version = str(self.lmp.version())
        self._open_log()

    def _open_log(self) -> None:
        """Append LAMMPS's log to ``<out>.work/lammps.log`` (rank 0 writes it), where every
        run's timing breakdown is read from."""
        log = self.work / "lammps.log"
        self.log = None
        if self.rank == 0:
            self.work.mkdir(parents=True, exist_ok=True)
            self.log = LogTail(log)
        self.lmp.command(f"log \"{log}\" append")

    def cmd(self, line: str) -> None:
        self.state.commands.append(line)
        try:
            self.lmp.command(line)
        except Exception as exc:  # LAMMPS raises a generic Exception
            raise RunError(f"LAMMPS refused `{line}`: {exc}") from None
        if not line.startswith("run "):
            self.pending_setup = True

    def advance(self, nsteps: int) -> None:
        if nsteps <= 0:
            return
        line = f"run {nsteps}" if self.pending_setup else f"run {nsteps} pre no"
        t0 = time.perf_counter()
        self.cmd(line)
        dt = time.perf_counter() - t0
        if self.log is not None:
            self.lmp.flush_buffers()
            self.state.timing = add_runs(self.state.timing, parse_runs(self.log.read()))
        self.pending_setup = False
        self.state.step += nsteps
        self.state.run_seconds += dt
        self.state.atom_steps += float(nsteps) * self.natoms
        if self.bar is not None:
            self.bar.update(nsteps)
            self.bar.set_postfix_str(
                f"t={self.sim_time:.1f} {self.state.phase} "
                f"{self.state.atom_steps / max(self.state.run_seconds, 1e-9):.2e} atom-steps/s")

    @property
    def natoms(self) -> int:
        return int(self.lmp.get_natoms())

    @property
    def sim_time(self) -> float:
        return (self.state.step - self.state.flow_start_step) * self.scene.dt

    def box(self) -> dict:
        lo, hi, *_ = self.lmp.extract_box()
        return {"xlo": lo[0], "ylo": lo[1], "zlo": lo[2], "xhi": hi[0], "yhi": hi[1],
                "zhi": hi[2], "Lx": hi[0] - lo[0], "Ly": hi[1] - lo[1]}

    # ---- checkpoints --------------------------------------------------------------------
    def checkpoint(self, force=False) -> None:
        if not force and time.monotonic() - self.last_checkpoint < self.checkpoint_every:
            return
        if self.rank == 0:
            self.work.mkdir(parents=True, exist_ok=True)
        if self.frames and self.rank == 0:
            block = self.work / f"frames_{len(self.state.blocks):05d}.npz"
            save_block(block, self.frames, self.frame_steps, self.frame_times)
            self.state.blocks.append(block.name)
        self.frames, self.frame_steps, self.frame_times = [], [], []
        restart = f"checkpoint_{self.state.step:012d}.restart"
        self.lmp.command(f"write_restart {self.work / restart}")
        old = self.state.restart
        self.state.restart = restart
        self._tick()
        self.state.n_checkpoints += 1
        if self.rank == 0:
            self.state.save(self.state_path)
            if old and old != restart and (self.work / old).exists():
                (self.work / old).unlink()
        self.last_checkpoint = time.monotonic()
        self._log(f"checkpoint {self.state.n_checkpoints}")
        if self.halt_after_checkpoint and self.state.n_checkpoints >= self.halt_after_checkpoint:
            sys.stdout.flush()
            os._exit(137)

    def _log(self, what: str) -> None:
        """One line per checkpoint on stderr when there is no progress bar (background runs)."""
        if self.rank == 0 and (self.bar is None or self.bar.disable):
            rate = self.state.atom_steps / max(self.state.run_seconds, 1e-9)
            print(f"[granflow] {self.scene.name} {what}: phase {self.state.phase}, step "
                  f"{self.state.step}, t = {self.sim_time:.2f}, frames {self.state.frames_done}, "
                  f"{rate:.3g} atom-steps/s", file=sys.stderr, flush=True)

    def _tick(self) -> None:
        now = time.monotonic()
        self.state.wall_seconds += now - self.wall_mark
        self.wall_mark = now

    # ---- phases -------------------------------------------------------------------------
    def _sampling_commands(self) -> list[str]:
        fs = self.scene.frame_steps
        if "stress" not in self.scene.fields:
            return []
        return [
            "compute frame_stress_c all stress/atom NULL pair",
            f"fix frame_stress all ave/atom 1 1 {fs} c_frame_stress_c[*]",
            "compute frame_virial_c all pressure NULL pair",
            f"fix frame_virial all ave/time {fs} 1 {fs} c_frame_virial_c[*]",
            "variable box_volume equal vol",
        ]

    def _setup_flow(self) -> None:
        for line in [*self.scene.commands_flow(), *self._sampling_commands()]:
            self.cmd(line)

    def _frame_globals(self) -> list[str]:
        names = []
        for line in self.scene.commands_flow():
            if line.startswith("variable frm_"):
                names.append(line.split()[1].removeprefix("frm_"))
        return names

    def _build(self) -> None:
        for line in self.scene.commands_build():
            self.cmd(line)
        wanted = self.scene.n_particles()
        if self.natoms != wanted:
            raise RunError(
                f"{self.scene.name}: random insertion placed {self.natoms} of {wanted} particles; "
                "the insertion region is too crowded")
        self._settle()
        static = static_particle_data(self.lmp)
        z = np.ctypeslib.as_array(self.lmp.gather("x", 1, 3)).reshape(-1, 3)[:, 2]
        for line in self.scene.commands_after_settle(z, static["radius"]):
            self.cmd(line)
        self.state.phase = "flow"
        self.state.flow_start_step = self.state.step
        self._setup_flow()
        self.checkpoint(force=True)

    def flow_input(self, restart) -> list[str]:
        """The commands that continue the flow from a restart file: the input of a resumed run,
        and of the raw-``lmp`` comparison in ``benchmarks/bench_dem.py``."""
        return [f"read_restart {restart}", *self.scene.commands_settings(),
                *self.scene.commands_flow(), *self._sampling_commands()]

    def _settle(self) -> None:
        """Settle for the scene's shortest time, then on until the pile is at rest."""
        sc = self.scene
        self.advance(sc.settle_steps())
        extra, limit = 0, 2 * sc.settle_steps()
        while self.lmp.extract_variable("settle_ke") > sc.settle_threshold():
            if extra >= limit:
                raise RunError(
                    f"{sc.name}: the pile is still moving after {extra + sc.settle_steps()} "
                    f"settling steps (kinetic energy per particle "
                    f"{self.lmp.extract_variable('settle_ke'):.3g} > {sc.settle_threshold():.3g})")
            step = max(1, sc.settle_steps() // 4)
            self.advance(step)
            extra += step
        self.state.settle_end_step = self.state.step

    def _restore(self) -> None:
        for line in self.flow_input(self.work / self.state.restart):
            self.cmd(line)

    def build_checkpoint(self) -> Path:
        """Run the build phase only and return its restart file (for benchmarks)."""
        self._open()
        try:
            self._build()
        finally:
            self.lmp.close()
        return self.work / self.state.restart

    def _flow(self) -> None:
        sc = self.scene
        if self.state.detector:
            det = SteadyStateDetector.from_dict(self.state.detector)
        else:
            det = SteadyStateDetector(sc.steady_window, dict(sc.monitor_tolerances))
        steady, diag = False, {}
        while self.sim_time < sc.t_steady_max:
            self.advance(sc.monitor_steps)
            det.add(self.sim_time, {n: self.lmp.extract_variable(f"mon_{n}") for n in det.tolerances})
            steady, diag = det.check()
            self.state.detector = det.to_dict()
            if steady:
                break
            self.checkpoint()
        self.state.steady = {"reached": bool(steady), "time": self.sim_time,
                             "criterion": det.to_dict() | {"times": None, "values": None},
                             "diagnostics": diag}
        if not steady and sc.require_steady:
            report = self.work / "not_steady.json"
            if self.rank == 0:
                self.work.mkdir(parents=True, exist_ok=True)
                report.write_text(json.dumps(self.state.detector, indent=1))
            self.checkpoint(force=True)
            raise NotSteadyError(
                f"{sc.name}: no steady state within t_steady_max = {sc.t_steady_max} "
                f"(monitors {diag}); monitor history in {report}. Nothing was sampled.")
        fs = sc.frame_steps
        self.advance((-self.state.step) % fs)
        self.state.phase = "sample"
        self.state.sample_start_step = self.state.step
        self.checkpoint(force=True)

    def _sample(self) -> None:
        sc = self.scene
        box = self.box()
        globals_ = self._frame_globals()
        while self.state.frames_done < sc.n_frames:
            self.advance(sc.frame_steps)
            self.frames.append(gather_frame(self.lmp, sc.fields, box, globals_))
            self.frame_steps.append(self.state.step)
            self.frame_times.append(self.sim_time)
            self.state.frames_done += 1
            self.checkpoint(force=self.state.frames_done == sc.n_frames)

    def _finish(self) -> Path:
        self._tick()
        static = static_particle_data(self.lmp)
        stats = {
            "steps": self.state.step,
            "atoms": self.natoms,
            "box": self.box(),
            "Lx": self.scene.Lx,
            "Ly": self.scene.Ly,
            "steady_state": self.state.steady,
            "settle_steps": self.state.settle_end_step,
            "flow_start_step": self.state.flow_start_step,
            "sample_start_step": self.state.sample_start_step,
            "averaging_window": self.scene.n_frames * self.scene.frame_steps * self.scene.dt,
            "wall_time_s": self.state.wall_seconds,
            "lammps_run_time_s": self.state.run_seconds,
            "atom_steps_per_s": self.state.atom_steps / max(self.state.run_seconds, 1e-9),
            "lammps_timing": summary(self.state.timing),
            "omp_threads": self.omp_threads,
            "mpi_ranks": self.lmp.extract_setting("world_size"),
            "git_commit": self.state.git_commits[0],
            "git_commits": self.state.git_commits,
            "k_n": self.scene.resolved_material.k_n,
            "stiffness_number_target": self.scene.stiffness_number,
        }
        if self.rank != 0:
            return self.out
        blocks = [self.work / b for b in self.state.blocks]
        attrs = provenance_attrs(self.scene, self.version, "\n".join(self.state.commands), stats)
        ds = assemble(blocks, static, attrs)
        from granflow.dem.measure import stiffness_number_reached

        ds.attrs["stiffness_number"] = stiffness_number_reached(ds, self.scene)
        write_trajectory(ds, self.out)
        shutil.rmtree(self.work, ignore_errors=True)
        return self.out

    def run(self) -> Path:
        """Run (or continue) the scene to a complete trajectory file; return its path."""
        from tqdm import tqdm

        self.wall_mark = time.monotonic()
        self._open()
        show = self.progress_flag if self.progress_flag is not None else sys.stderr.isatty()
        self.bar = tqdm(total=self.scene.total_steps_max(), initial=self.state.step, unit="step",
                        desc=self.scene.name, disable=not show or self.rank != 0, leave=False)
        try:
            if self.state.phase != "build":
                self._restore()
            if self.state.phase == "build":
                self._build()
            if self.state.phase == "flow":
                self._flow()
            if self.state.phase == "sample":
                self._sample()
            return self._finish()
        finally:
            self.bar.close()
            if self.lmp.extract_setting("world_size") > 1:
                # every rank waits for rank 0's writes, then MPI is finalised: a rank that
                # exits without MPI_Finalize makes mpiexec kill the others mid-write
                self.lmp.gather("id", 0, 1)
                self.lmp.finalize()
            else:
                self.lmp.close()


def run_scene(scene: Scene, out, **kwargs) -> Path:
    """Run ``scene`` to a trajectory file at ``out`` (see :class:`Runner` for the options)."""
    return Runner(scene, out, **kwargs).run()
