"""DEM stage: LAMMPS throughput per scene, the runner's overhead, and the 2-core speed-up.

Run: ``python -m benchmarks dem`` (part of ``make bench``).  Cost: about 10 minutes on 2 cores,
most of it building the quick-scale packings once (cached in ``benchmarks/out/dem/``).

- Throughput: every scene at ``quick`` scale, continued from its settled packing for a short
  window with the flow phase's fixes, LAMMPS's own loop time, median of 3.
- Overhead: ``granflow run`` of a short simple-shear schedule against raw ``lmp -in`` on the
  exact input the run recorded (its ``lammps_input`` attribute), alternating, median of 3.
- Speed-up: the quick chute (11k particles) on 1 core, 2 OpenMP threads and 2 MPI ranks.
"""

from __future__ import annotations

import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

from granflow._lammps import lmp_executable, load_libmpi, mpiexec_executable
from granflow.dem.runner import Runner, work_dir_for
from granflow.scenes import SCENE_NAMES, make_scene

CACHE = Path(__file__).resolve().parent / "out" / "dem"
REPEATS = 3


def _env(threads: int = 1) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    libmpi = load_libmpi()
    if libmpi is not None:
        env["LD_LIBRARY_PATH"] = f"{libmpi.parent}:{env.get('LD_LIBRARY_PATH', '')}"
    return env


def settled_restart(name: str) -> tuple[Path, Runner]:
    """The quick-scale packing of ``name`` after its build phase (built once, then cached)."""
    CACHE.mkdir(parents=True, exist_ok=True)
    restart = CACHE / f"{name}.restart"
    runner = Runner(make_scene(name, "quick"), CACHE / f"{name}.traj.nc", checkpoint_every=1e9)
    if not restart.exists():
        shutil.rmtree(work_dir_for(runner.out), ignore_errors=True)
        runner = Runner(make_scene(name, "quick"), CACHE / f"{name}.traj.nc", checkpoint_every=1e9)
        built = runner.build_checkpoint()
        shutil.move(built, restart)
        shutil.rmtree(runner.work, ignore_errors=True)
    return restart, runner


def loop_time(lines: list[str], launcher: list[str], extra: list[str], threads: int = 1) -> float:
    """Run an input with ``lmp`` and return LAMMPS's reported loop time (s)."""
    with tempfile.TemporaryDirectory() as tmp:
        inp, log = Path(tmp) / "in.lmp", Path(tmp) / "log.lammps"
        inp.write_text("\n".join(lines) + "\n")
        subprocess.run([*launcher, lmp_executable(), *extra, "-in", str(inp), "-log", str(log),
                        "-screen", "none", "-nocite"], check=True, env=_env(threads), cwd=tmp)
        times = re.findall(r"Loop time of ([0-9.eE+-]+)", log.read_text())
    return float(times[-1])


def throughput() -> str:
    rows = ["| scene (quick) | particles | steps | atom-steps/s (1 core, median of 3) |",
            "|---|---:|---:|---:|"]
    for name in SCENE_NAMES:
        restart, runner = settled_restart(name)
        scene = runner.scene
        n, steps = scene.n_particles(), (2000 if scene.family == "planar" else 1000)
        lines = [*runner.flow_input(restart), "run 100", f"run {steps}"]
        t = statistics.median(loop_time(lines, [], []) for _ in range(REPEATS))
        rows.append(f"| {name} | {n} | {steps} | {n * steps / t:.3g} |")
    return "\n".join(rows)


def overhead() -> str:
    sets = ["t_steady_max=30", "n_frames=30", "frame_dt=1.0", "require_steady=false"]
    runner_times, raw_times = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(REPEATS):
            out = Path(tmp) / f"ss{k}.nc"
            cmd = [sys.executable, "-m", "granflow", "run", "simple_shear", "--scale", "quick",
                   "--out", str(out)] + [a for s in sets for a in ("--set", s)]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, env=_env(), capture_output=True)
            runner_times.append(time.perf_counter() - t0)
            recorded = xr.open_dataset(out).attrs["lammps_input"]
            inp = Path(tmp) / "raw.lmp"
            inp.write_text(recorded + "\n")
            t0 = time.perf_counter()
            subprocess.run([lmp_executable(), "-in", str(inp), "-log", "none", "-screen", "none",
                            "-nocite"], check=True, env=_env(), cwd=tmp)
            raw_times.append(time.perf_counter() - t0)
    r, w = statistics.median(runner_times), statistics.median(raw_times)
    return (f"Runner overhead: simple_shear quick, short schedule ({', '.join(sets)}), whole "
            f"process wall time, median of {REPEATS} alternating runs: `granflow run` {r:.2f} s "
            f"(build, flow, {30} frames gathered by id, checkpoints, netCDF written) against raw "
            f"`lmp -in` on the recorded input {w:.2f} s: **{r / w:.3f}x** (goal <= 1.10x).")


def speedup() -> str:
    restart, runner = settled_restart("inclined_chute")
    lines = [*runner.flow_input(restart), "run 100", "run 1500"]
    configs = {
        "1 core": ([], [], 1),
        "2 OpenMP threads": ([], ["-sf", "omp", "-pk", "omp", "2"], 2),
        "2 MPI ranks (processors * * 1)": ([mpiexec_executable(), "-n", "2"], [], 1),
    }
    times = {k: [] for k in configs}
    for _ in range(REPEATS):
        for label, (launcher, extra, threads) in configs.items():
            times[label].append(loop_time(lines, launcher, extra, threads))
    base = statistics.median(times["1 core"])
    rows = ["| configuration | loop time (s), median of 3 | speed-up |", "|---|---:|---:|"]
    for label in configs:
        t = statistics.median(times[label])
        rows.append(f"| {label} | {t:.2f} | {base / t:.2f}x |")
    return ("2-core speed-up on the quick inclined chute (10,964 particles, 1500 steps; goal "
            ">= 1.5x):\n\n" + "\n".join(rows))


def run() -> str:
    load = os.getloadavg()
    return "\n\n".join([
        "## DEM (LAMMPS) throughput, runner overhead, parallel speed-up",
        f"Load average when this section started: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
        "(other processes share the 2 cores; ratios are measured side by side).",
        throughput(), overhead(), speedup(),
    ])
