"""Running a scene on several MPI ranks under the mpich wheel's ``mpiexec``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from granflow._lammps import load_libmpi, mpiexec_executable
from granflow.dem.runner import RunError, work_dir_for
from granflow.io import check_writable
from granflow.scenes import Scene, scene_spec


def run_scene_mpi(scene: Scene, out, n_ranks: int, resume=False, checkpoint_every=300.0,
                  progress=None) -> Path:
    """Run ``scene`` on ``n_ranks`` MPI ranks (``mpiexec -n N python -m granflow.dem.worker``)."""
    out = check_writable(Path(out))
    scene.validate()
    if n_ranks < 2:
        raise RunError(f"--np must be at least 2 for an MPI run, got {n_ranks}")
    spec = {"scene": scene_spec(scene), "out": str(out), "resume": resume,
            "checkpoint_every": checkpoint_every,
            "progress": sys.stderr.isatty() if progress is None else progress}
    work = work_dir_for(out)
    work.mkdir(parents=True, exist_ok=True)
    fd, spec_path = tempfile.mkstemp(prefix="spec.", suffix=".json", dir=work)
    with os.fdopen(fd, "w") as fh:
        json.dump(spec, fh)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    libmpi = load_libmpi()
    if libmpi is not None:
        env["LD_LIBRARY_PATH"] = f"{libmpi.parent}:{env.get('LD_LIBRARY_PATH', '')}"
    cmd = [mpiexec_executable(), "-n", str(n_ranks), sys.executable, "-m", "granflow.dem.worker", spec_path]
    proc = subprocess.run(cmd, env=env)
    Path(spec_path).unlink(missing_ok=True)
    if proc.returncode != 0:
        raise RunError(f"MPI run failed (exit {proc.returncode}): {' '.join(cmd)}")
    return out
