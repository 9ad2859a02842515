"""The LAMMPS driver: phases of segments, steady-state detection, frame sampling and checkpoints.

A run has three phases, each a sequence of *segments* of a fixed number of steps:

1. ``settle``: insert the spheres, then settle in segments of ``monitor_steps`` until the scene's
   shortest settling time has passed and the pile is at rest; then freeze walls or base;
2. ``flow``: drive the flow in segments of ``monitor_steps``, reading the scene's ``mon_*``
   monitors after each, until :class:`~granflow.dem.steady.SteadyStateDetector` finds a plateau
   (or ``t_steady_max`` passes), then on to the next multiple of ``frame_steps``;
3. ``sample``: ``n_frames`` segments of ``frame_steps``, each followed by a frame gathered by
   atom id.

Every segment starts with LAMMPS's full setup (``run N``) and ends with a restart file
(:data:`RESTART_COMMANDS`): into a checkpoint in ``<out>.work/`` (:mod:`granflow.dem.checkpoint`)
at each phase start and when ``checkpoint_every`` wall seconds have passed, to ``os.devnull``
otherwise.  Inside a segment the steps run in pieces of about :data:`PIECE_ATOM_STEPS`
atom-steps (``run N pre no post no``), so that the progress bar moves and Ctrl-C stops the run
within a second or so.  ``resume=True`` continues from the last checkpoint.  The trajectory is
written atomically once complete and the work folder removed, so a file at ``out`` is always a
whole run.

Reproducibility
---------------
A run with the same scene (seed included), LAMMPS build and number of MPI ranks gives the same
trajectory bit for bit, whatever ``checkpoint_every`` and the progress bar do, and (serial runs,
one process per run as ``granflow run`` does) whether or not it was killed and resumed:

- a restart file is written at the end of every segment, whether or not it is kept, so the
  dynamics never depend on when checkpoints were written.  It is written as ``run 0`` and
  ``write_restart ... noinit``: a plain ``write_restart`` between runs re-wraps the atoms and
  rebuilds the ghost atoms, then reads the contact histories off the neighbour list built for
  the old ghosts, which garbles the tangential springs of contacts across the periodic
  boundaries, in the file and in the running system; ``run 0`` rebuilds the neighbour lists
  first, and ``noinit`` writes without touching the state;
- the setup at a segment's start recomputes the forces (with the current, not the half-step,
  velocities) and rebuilds the neighbour lists, so it too happens on the fixed schedule; a
  resumed run starts the segment after its checkpoint with the same setup, from the same state;
- the pieces of a segment continue the integration exactly, as one ``run`` would;
- a LAMMPS instance restored from a checkpoint must equal the one that wrote it, which needs
  the re-issued pair style and the pair-style numbering of :mod:`granflow.dem.checkpoint`,
  ``newton off`` again (``read_restart`` keeps the input's pair setting, not the file's), a
  box top that does not shrink-wrap (the scenes' ``m`` boundary: a shrink-wrapped top keeps a
  margin that depends on the box's history) and the flow's one-time commands (the top wall's
  velocity) not repeated.

The trajectory's ``lammps_input`` attribute holds this schedule as a plain LAMMPS input (a loop
over the segments of each phase), which ``lmp -in`` replays to the same bits.  With several MPI
ranks a resumed run is a valid continuation but not bit-identical: reading a restart
distributes the atoms over the ranks in another order.
"""

from __future__ import annotations

import datetime as _dt
import json
import numbers
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from granflow._lammps import lammps_module, load_libmpi
from granflow.dem.checkpoint import (
    RunError,
    RunState,
    check_history_fix,
    number_pair_styles_from_zero,
    prepare_output,
    restore_commands,
    resume_hint,
    work_dir_for,
)
from granflow.dem.steady import SteadyStateDetector
from granflow.dem.timing import LogTail, add_runs, parse_runs, summary
from granflow.dem.trajectory import (
    assemble,
    gather_frame,
    provenance_attrs,
    run_command,
    save_block,
    static_particle_data,
    write_trajectory,
)
from granflow.io import check_writable, git_commit, json_attr
from granflow.scenes import Scene, scene_spec

#: How every segment ends: ``run 0`` sets the system up (atoms wrapped into the box, neighbour
#: lists and contact histories rebuilt), ``noinit`` then writes that state without touching it.
RESTART_COMMANDS = ("run 0 post no", "write_restart {path} noinit")
#: Atom-steps per ``run ... pre no post no`` piece of a segment (about a second on one core):
#: the interval at which the progress bar moves and Ctrl-C is noticed.
PIECE_ATOM_STEPS = 2**20


class NotSteadyError(RunError):
    """The flow did not reach steady state within ``t_steady_max``."""


class JammedError(NotSteadyError):
    """The flow came to rest: its kinetic energy per particle fell below the scene's
    :meth:`~granflow.scenes.base.Scene.jam_threshold` (exit status 4)."""

    exit_status = 4


class RunInterrupted(RunError):
    """Ctrl-C stopped the run between two pieces; the last checkpoint stays (exit status 130,
    the shell's for SIGINT)."""

    exit_status = 130


def check_run_options(n_ranks=1, omp_threads=1, checkpoint_every=300.0) -> None:
    """Refuse run options that cannot work, naming the ``granflow run`` option."""
    for option, value in (("--np", n_ranks), ("--omp", omp_threads)):
        if not (isinstance(value, numbers.Integral) and value >= 1):
            raise RunError(f"{option} must be a whole number of at least 1, got {value!r}")
    if not (isinstance(checkpoint_every, numbers.Real) and checkpoint_every >= 0):
        raise RunError("--checkpoint-every must be wall seconds >= 0 (0: after every segment), "
                       f"got {checkpoint_every!r}")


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
    overwrite : bool
        Replace an existing trajectory at ``out`` (once the new one is complete) and delete an
        unfinished run's work folder; without it both are refused.
    omp_threads : int
        OpenMP threads (``-sf omp -pk omp N``); 1 runs the plain styles.
    checkpoint_every : float
        Wall seconds between checkpoints (0: after every segment; ``inf``: only at phase starts).
    progress : bool or None
        Progress bar; ``None`` shows it only on a terminal.
    halt_after_checkpoint : int or None
        Testing aid: end the process abruptly (exit 137) right after that many checkpoints,
        as a kill would (under MPI rank 0 first).

    Raises
    ------
    RunComplete
        ``resume`` found the complete trajectory of this scene at ``out``.
    RunError
        Options, output or checkpoint that do not allow the run (see :func:`prepare_output`).
    """

    def __init__(self, scene: Scene, out, resume=False, overwrite=False, omp_threads=1,
                 checkpoint_every=300.0, progress=None, halt_after_checkpoint=None):
        self.scene = scene.validate()
        check_run_options(1, omp_threads, checkpoint_every)
        if halt_after_checkpoint is not None and not halt_after_checkpoint >= 1:
            raise RunError(
                f"--halt-after-checkpoint must be at least 1, got {halt_after_checkpoint}")
        self.out = check_writable(Path(out))
        self.work = work_dir_for(self.out)
        self.omp_threads = int(omp_threads)
        self.checkpoint_every = float(checkpoint_every)
        self.halt_after_checkpoint = halt_after_checkpoint
        self.progress_flag = progress
        self.state_path = self.work / "state.json"
        self.wall_path = self.work / "wall_time.json"
        spec = scene_spec(self.scene)
        state = prepare_output(self.out, spec, json_attr(self.scene.resolved()), resume, overwrite)
        self.resumed = state is not None
        self.state = state or RunState(scene=spec)
        self.wall_before = self._wall_total_on_disk() if self.resumed else 0.0
        commit = git_commit()
        if not self.state.git_commits or self.state.git_commits[-1] != commit:
            self.state.git_commits.append(commit)
        self.lmp = None
        self.rank = 0
        self.frames, self.frame_steps, self.frame_times = [], [], []
        self.last_checkpoint = self.session_start = self.wall_mark = time.monotonic()
        self.bar = None

    # ---- LAMMPS plumbing ------------------------------------------------------------------
    def _open(self):
        args = ["-log", "none", "-screen", "none", "-nocite"]
        if self.omp_threads > 1:
            args += ["-sf", "omp", "-pk", "omp", str(self.omp_threads)]
        load_libmpi()
        self.lmp = lammps_module().lammps(cmdargs=args)
        number_pair_styles_from_zero(self.lmp)
        self.rank = self.lmp.extract_setting("world_rank")
        self.n_ranks = self.lmp.extract_setting("world_size")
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
        """One LAMMPS command; a LAMMPS error becomes a :class:`RunError` naming the line."""
        try:
            self.lmp.command(line)
        except Exception as exc:  # LAMMPS raises a generic Exception
            raise RunError(f"LAMMPS refused `{line}`: {exc}") from None

    def _segment(self, nsteps: int) -> None:
        """Advance ``nsteps``: LAMMPS's full setup, then the steps in pieces of about
        :data:`PIECE_ATOM_STEPS` (``pre no`` pieces continue the integration exactly); each
        piece's timing table is read from the log."""
        done, piece = 0, max(1, PIECE_ATOM_STEPS // self.natoms)
        while done < nsteps:
            n = min(nsteps - done, piece)
            t0 = time.perf_counter()
            self.cmd(f"run {n}" if done == 0 else f"run {n} pre no")
            dt = time.perf_counter() - t0
            if self.log is not None:
                self.lmp.flush_buffers()
                self.state.timing = add_runs(self.state.timing, parse_runs(self.log.read()))
            done += n
            self.state.step += n
            self.state.run_seconds += dt
            self.state.atom_steps += float(n) * self.natoms
            if self.bar is not None:
                self.bar.update(n)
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
        """End of a segment: a restart file, into a checkpoint when one is due (``force``, or
        ``checkpoint_every`` passed), else to ``os.devnull``, which changes the state LAMMPS
        continues from in the same way (see the module docstring).  Every MPI rank writes
        either way (rank 0 writes the file), so the ranks need not agree on the clock."""
        if not force and time.monotonic() - self.last_checkpoint < self.checkpoint_every:
            self._write_restart(os.devnull)
            self._save_wall_total()
            return
        if self.rank == 0:
            self.work.mkdir(parents=True, exist_ok=True)
        if self.frames and self.rank == 0:
            block = self.work / f"frames_{len(self.state.blocks):05d}.npz"
            save_block(block, self.frames, self.frame_steps, self.frame_times)
            self.state.blocks.append(block.name)
        self.frames, self.frame_steps, self.frame_times = [], [], []
        restart = f"checkpoint_{self.state.step:012d}.restart"
        self._write_restart(self.work / restart)
        old = self.state.restart
        self.state.restart = restart
        self._tick()
        self.state.n_checkpoints += 1
        if self.rank == 0:
            self.state.save(self.state_path)
            if old and old != restart and (self.work / old).exists():
                (self.work / old).unlink()
        self._save_wall_total()
        self.last_checkpoint = time.monotonic()
        self._log(f"checkpoint {self.state.n_checkpoints}")
        if self.halt_after_checkpoint and self.state.n_checkpoints >= self.halt_after_checkpoint:
            sys.stdout.flush()  # as by SIGKILL; other ranks wait for mpiexec to end them
            if self.rank != 0:  # after rank 0 has written the checkpoint's state
                time.sleep(30)
            os._exit(137)

    def _write_restart(self, path) -> None:
        """Write a restart file from a freshly set up state (see the module docstring)."""
        for line in RESTART_COMMANDS:
            self.cmd(line.format(path=path))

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

    @property
    def wall_total(self) -> float:
        """Wall seconds of every session of this run so far, work lost to kills included."""
        return self.wall_before + time.monotonic() - self.session_start

    def _save_wall_total(self) -> None:
        if self.rank == 0 and self.work.exists():
            tmp = self.wall_path.with_name(self.wall_path.name + ".tmp")
            tmp.write_text(json.dumps({"wall_time_total_s": self.wall_total}))
            os.replace(tmp, self.wall_path)

    def _wall_total_on_disk(self) -> float:
        try:
            return float(json.loads(self.wall_path.read_text())["wall_time_total_s"])
        except (OSError, ValueError, KeyError):
            return self.state.wall_seconds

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

    def _frame_globals(self) -> list[str]:
        names = []
        for line in self.scene.commands_flow():
            if line.startswith("variable frm_"):
                names.append(line.split()[1].removeprefix("frm_"))
        return names

    def _start(self) -> None:
        """Create the box and insert the spheres; the settling phase starts."""
        for line in self.scene.commands_build():
            self.cmd(line)
        check_history_fix(self.lmp)
        wanted = self.scene.n_particles()
        if self.natoms != wanted:
            raise RunError(
                f"{self.scene.name}: random insertion placed {self.natoms} of {wanted} particles; "
                "the insertion region is too crowded")
        self.checkpoint(force=True)

    def _restore(self) -> None:
        """A new LAMMPS instance where the last checkpoint left the run."""
        lines = restore_commands(self.work / self.state.restart, self.scene, self.state.phase,
                                 self._sampling_commands())
        for line in lines:
            self.cmd(line)
        check_history_fix(self.lmp)

    def _settle(self) -> None:
        """Settle for the scene's shortest time, then on until the pile is at rest (at most
        three times as long); freeze walls or base and set up the flow."""
        sc = self.scene
        shortest, segment = sc.settle_steps(), sc.monitor_steps
        while True:
            self._segment(segment)
            ke = self.lmp.extract_variable("settle_ke")
            at_rest = self.state.step >= shortest and ke <= sc.settle_threshold()
            self.checkpoint()
            if at_rest:
                break
            if self.state.step >= 3 * shortest:
                raise RunError(
                    f"{sc.name}: the pile is still moving after {self.state.step} settling "
                    f"steps (kinetic energy per particle {ke:.3g} > {sc.settle_threshold():.3g})")
        self.state.settle_end_step = self.state.step
        static = static_particle_data(self.lmp)
        z = np.ctypeslib.as_array(self.lmp.gather("x", 1, 3)).reshape(-1, 3)[:, 2]
        self.state.after_settle_commands = sc.commands_after_settle(z, static["radius"])
        for line in [*self.state.after_settle_commands, *self._flow_commands()]:
            self.cmd(line)
        self.state.phase = "flow"
        self.state.flow_start_step = self.state.step
        self.checkpoint(force=True)

    def _flow_commands(self) -> list[str]:
        """The flow phase's fixes, monitors and frame computes, then its one-time commands."""
        return [*self.scene.commands_flow(), *self._sampling_commands(),
                *self.scene.commands_start_flow()]

    def flow_input(self, restart) -> list[str]:
        """The commands that continue the flow from a restart file (the raw-``lmp``
        comparisons in ``benchmarks/bench_dem.py``)."""
        return restore_commands(Path(restart), self.scene, "flow", self._sampling_commands())

    def build_checkpoint(self) -> Path:
        """Run the settling phase only and return the restart file at the flow's start (for
        benchmarks)."""
        self._open()
        try:
            self._start()
            self._settle()
        finally:
            self.lmp.close()
        return self.work / self.state.restart

    def _flow(self) -> None:
        sc = self.scene
        if self.state.detector:
            det = SteadyStateDetector.from_dict(self.state.detector)
        else:
            det = SteadyStateDetector(sc.steady_window, dict(sc.monitor_tolerances))
        while not self.state.flow_end_step:
            self._segment(sc.monitor_steps)
            det.add(self.sim_time,
                    {n: self.lmp.extract_variable(f"mon_{n}") for n in det.tolerances})
            steady, diag = det.check()
            self.state.detector = det.to_dict()
            if steady or self.sim_time >= sc.t_steady_max:
                self._end_flow(steady, det, diag)
            self.checkpoint()
        while self.state.step < self.state.flow_end_step:
            self._segment(min(sc.monitor_steps, self.state.flow_end_step - self.state.step))
            self.checkpoint()
        self.state.phase = "sample"
        self.state.sample_start_step = self.state.step
        self.checkpoint(force=True)

    def _end_flow(self, steady: bool, det: SteadyStateDetector, diag: dict) -> None:
        """Record the steady-state decision; the flow goes on to the next frame step.

        A scene that requires a steady state stops here, with a report and a checkpoint, when
        the flow jammed (kinetic energy below its jam threshold: a jammed layer passes the
        plateau test too) or found no plateau within ``t_steady_max``.
        """
        sc = self.scene
        ke = diag["ke"]["mean"] if "ke" in diag else det.values["ke"][-1]
        jam = sc.jam_threshold()
        jammed = jam is not None and ke < jam
        self.state.steady = {"reached": bool(steady), "time": self.sim_time,
                             "criterion": det.to_dict() | {"times": None, "values": None},
                             "diagnostics": diag, "jammed": jammed}
        if sc.require_steady and (jammed or not steady):
            report = self.work / ("jammed.json" if jammed else "not_steady.json")
            if self.rank == 0:
                self.work.mkdir(parents=True, exist_ok=True)
                report.write_text(json.dumps(self.state.detector, indent=1))
            self.checkpoint(force=True)
            if jammed:
                raise JammedError(
                    f"{sc.name}: the flow jammed by t = {self.sim_time:.4g}: kinetic energy "
                    f"{ke:.3g} per particle, below the jam threshold {jam:.3g} "
                    f"({type(sc).jam_ke:g} m G d); monitor history in {report}. "
                    "Nothing was sampled")
            raise NotSteadyError(
                f"{sc.name}: no steady state within t_steady_max = {sc.t_steady_max} "
                f"(monitors {diag}); monitor history in {report}. Nothing was sampled")
        self.state.flow_end_step = self.state.step + (-self.state.step) % sc.frame_steps

    def _sample(self) -> None:
        sc = self.scene
        box = self.box()
        globals_ = self._frame_globals()
        while self.state.frames_done < sc.n_frames:
            self._segment(sc.frame_steps)
            self.frames.append(gather_frame(self.lmp, sc.fields, box, globals_))
            self.frame_steps.append(self.state.step)
            self.frame_times.append(self.sim_time)
            self.state.frames_done += 1
            self.checkpoint(force=self.state.frames_done == sc.n_frames)

    def lammps_input(self) -> str:
        """The run as a plain LAMMPS input: each phase's commands, then its segments, each
        ended with :data:`RESTART_COMMANDS` to ``/dev/null``, as the runner ran them."""
        st, sc = self.state, self.scene
        restart = [line.format(path=os.devnull) for line in RESTART_COMMANDS]

        def phase(name: str, steps: int, segment: int) -> list[str]:
            """The phase's segments as a LAMMPS loop (``run every`` would nest ``run 0`` in a
            run, which LAMMPS does not do as a run of its own)."""
            full, rest = divmod(steps, segment)
            lines = list(restart)
            if full:
                lines += [f"variable {name} loop {full}", f"label {name}", f"run {segment}",
                          *restart, f"next {name}", f"jump SELF {name}"]
            if rest:
                lines += [f"run {rest}", *restart]
            return lines

        flags = f" -sf omp -pk omp {self.omp_threads}" if self.omp_threads > 1 else ""
        return "\n".join([
            f"# {self.scene.name} ({self.scene.scale}): settle, flow and sample as granflow ran "
            f"them; `lmp{flags} -in FILE` replays the same steps",
            *sc.commands_build(),
            *phase("settle", st.settle_end_step, sc.monitor_steps),
            *st.after_settle_commands,
            *self._flow_commands(),
            *phase("flow", st.sample_start_step - st.flow_start_step, sc.monitor_steps),
            *phase("sample", st.step - st.sample_start_step, sc.frame_steps),
        ])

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
            "wall_time_total_s": self.wall_total,
            "lammps_run_time_s": self.state.run_seconds,
            "atom_steps_per_s": self.state.atom_steps / max(self.state.run_seconds, 1e-9),
            "lammps_timing": summary(self.state.timing),
            "omp_threads": self.omp_threads,
            "mpi_ranks": self.n_ranks,
            "git_commit": self.state.git_commits[0],
            "git_commits": self.state.git_commits,
            "k_n": self.scene.resolved_material.k_n,
            "stiffness_number_target": self.scene.stiffness_number,
        }
        if self.rank != 0:
            return self.out
        blocks = [self.work / b for b in self.state.blocks]
        history = "\n".join(f"{stamp} {command}" for stamp, command in self.state.sessions)
        attrs = provenance_attrs(self.scene, self.version, self.lammps_input(), stats, history)
        ds = assemble(blocks, static, attrs)
        from granflow.dem.measure import stiffness_number_reached

        ds.attrs["stiffness_number"] = stiffness_number_reached(ds, self.scene)
        write_trajectory(ds, self.out)
        shutil.rmtree(self.work, ignore_errors=True)
        return self.out

    def run(self) -> Path:
        """Run (or continue) the scene to a complete trajectory file; return its path.

        Raises
        ------
        RunInterrupted
            On Ctrl-C, between two pieces of a segment.
        RunError
            LAMMPS refused a command, the pile did not settle, or (:class:`NotSteadyError`) no
            steady state; the message says how to go on from the last checkpoint, and a run
            that kept none leaves no work folder behind.
        """
        from tqdm import tqdm

        self.session_start = self.wall_mark = time.monotonic()
        self._open()
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        self.state.sessions.append([stamp, run_command(
            self.scene, self.out, self.n_ranks, self.omp_threads, resume=self.resumed)])
        show = self.progress_flag if self.progress_flag is not None else sys.stderr.isatty()
        self.bar = tqdm(total=self.scene.total_steps_max(), initial=self.state.step, unit="step",
                        desc=self.scene.name, disable=not show or self.rank != 0, leave=False)
        try:
            if self.resumed:
                self._restore()
            else:
                self._start()
            if self.state.phase == "settle":
                self._settle()
            if self.state.phase == "flow":
                self._flow()
            if self.state.phase == "sample":
                self._sample()
            return self._finish()
        except KeyboardInterrupt:
            self._save_wall_total()
            raise RunInterrupted(f"interrupted: {self.scene.name} stopped at step "
                                 f"{self.state.step}; {self._left_behind()}") from None
        except RunError as exc:
            exc.args = (f"{exc}; {self._left_behind()}",)
            raise
        finally:
            self.bar.close()
            if self.lmp.extract_setting("world_size") > 1:
                # every rank waits for rank 0's writes, then MPI is finalised: a rank that
                # exits without MPI_Finalize makes mpiexec kill the others mid-write
                self.lmp.gather("id", 0, 1)
                self.lmp.finalize()
            else:
                self.lmp.close()

    def _left_behind(self) -> str:
        """What the failed or interrupted run leaves: its checkpoint, or nothing at all."""
        if not self.state_path.exists():
            if self.rank == 0:
                shutil.rmtree(self.work, ignore_errors=True)
            return "nothing was kept"
        return resume_hint(self.work, RunState.load(self.state_path))


def run_scene(scene: Scene, out, **kwargs) -> Path:
    """Run ``scene`` to a trajectory file at ``out`` (see :class:`Runner` for the options)."""
    return Runner(scene, out, **kwargs).run()


