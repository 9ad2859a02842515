"""Running a scene on several MPI ranks under the mpich wheel's ``mpiexec``, and choosing how
many when the user does not say."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from granflow._lammps import load_libmpi, mpiexec_executable
from granflow.dem.checkpoint import RunError, RunState, prepare_output, resume_hint, work_dir_for
from granflow.dem.runner import check_run_options
from granflow.io import check_writable, json_attr
from granflow.scenes import Scene, scene_spec

#: Fewest particles per MPI rank for which :func:`choose_layout` adds a rank: below that, ghost
#: exchange outweighs the work a rank takes over.
MIN_PARTICLES_PER_RANK = 2000


@dataclass(frozen=True)
class Layout:
    """MPI ranks and OpenMP threads of a run, and why they were chosen."""

    mpi_ranks: int
    omp_threads: int
    reason: str

    def describe(self) -> str:
        return (f"layout: {self.mpi_ranks} MPI rank(s) x {self.omp_threads} OpenMP thread(s) "
                f"({self.reason})")


def idle_cores(cores: int | None = None, load: float | None = None) -> int:
    """Cores this process may use less the one-minute load average, rounded, at least one."""
    cores = len(os.sched_getaffinity(0)) if cores is None else cores
    load = os.getloadavg()[0] if load is None else load
    return max(1, min(cores, int(cores - load + 0.5)))


def choose_layout(n_particles: int, cores: int | None = None, load: float | None = None) -> Layout:
    """The parallel layout of a run given neither ``--np`` nor ``--omp``.

    MPI ranks, one per idle core (:func:`idle_cores`) but no more than one per
    ``MIN_PARTICLES_PER_RANK`` particles, and one OpenMP thread each: on the quick chute two MPI
    ranks (``processors * * 1``) ran 1.94x faster than one core, two OpenMP threads 1.23x.
    """
    idle = idle_cores(cores, load)
    by_size = max(1, n_particles // MIN_PARTICLES_PER_RANK)
    ranks = min(idle, by_size)
    if ranks == 1:
        why = (f"{idle} idle core(s)" if idle == 1 else f"{n_particles} particles: too few for "
               f"2 ranks of at least {MIN_PARTICLES_PER_RANK}")
    else:
        why = f"{idle} idle core(s), {n_particles} particles"
    return Layout(ranks, 1, why)


def run_scene_mpi(scene: Scene, out, n_ranks: int, resume=False, overwrite=False,
                  checkpoint_every=300.0, progress=None, halt_after_checkpoint=None) -> Path:
    """Run ``scene`` on ``n_ranks`` MPI ranks (``mpiexec -n N python -m granflow.dem.worker``).

    The output and checkpoint are checked here, once, before ``mpiexec`` starts (see
    :func:`~granflow.dem.checkpoint.prepare_output`); the ranks then only run.
    """
    out = check_writable(Path(out))
    scene.validate()
    check_run_options(n_ranks, 1, checkpoint_every)
    if n_ranks < 2:
        raise RunError(f"--np must be at least 2 for an MPI run, got {n_ranks}")
    state = prepare_output(out, scene_spec(scene), json_attr(scene.resolved()), resume, overwrite)
    spec = {"scene": scene_spec(scene), "out": str(out), "resume": state is not None,
            "checkpoint_every": checkpoint_every, "halt_after_checkpoint": halt_after_checkpoint,
            "progress": sys.stderr.isatty() if progress is None else progress}
    fd, spec_path = tempfile.mkstemp(prefix="granflow-mpi.", suffix=".json")
    with os.fdopen(fd, "w") as fh:
        json.dump(spec, fh)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    libmpi = load_libmpi()
    if libmpi is not None:
        env["LD_LIBRARY_PATH"] = f"{libmpi.parent}:{env.get('LD_LIBRARY_PATH', '')}"
    cmd = [mpiexec_executable(), "-n", str(n_ranks), sys.executable, "-m", "granflow.dem.worker",
           spec_path]
    try:
        proc = subprocess.run(cmd, env=env)
    finally:
        Path(spec_path).unlink(missing_ok=True)
    if proc.returncode != 0:
        state_path = work_dir_for(out) / "state.json"
        left = resume_hint(work_dir_for(out), RunState.load(state_path)
                           if state_path.exists() else None)
        raise RunError(f"MPI run failed (exit {proc.returncode}); {left}")
    return out
