"""Running a scene on several MPI ranks under the mpich wheel's ``mpiexec``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from granflow._lammps import load_libmpi, mpiexec_executable
from granflow.dem.checkpoint import RunError, RunState, prepare_output, resume_hint, work_dir_for
from granflow.dem.runner import check_run_options
from granflow.io import check_writable, json_attr
from granflow.scenes import Scene, scene_spec


def run_scene_mpi(scene: Scene, out, n_ranks: int, resume=False, overwrite=False,
                  checkpoint_every=300.0, progress=None) -> Path:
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
            "checkpoint_every": checkpoint_every,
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
