"""Start-up cost: a whole ``granflow coarse-grain`` process on a small trajectory, the coarse
package's import, against importing xarray and dask.array alone (the floor of the stack).

Run: ``python -m benchmarks startup`` (part of ``make bench``).  Cost: about 15 minutes on 2 shared
cores (load average 4-13); the first time also a short LAMMPS run (2 minutes) that makes the
trajectory, cached in ``benchmarks/out/startup/``.

- Trajectory: granflow's own ``simple_shear`` run at quick scale in an 8 d x 8 d x 11 d box
  (1,058 particles), 192 frames 0.1 apart after a 6-unit flow phase, written by the DEM writer.
- First run against cached run: ``granflow coarse-grain`` with ``NUMBA_CACHE_DIR`` set to an
  empty folder (numba compiles and writes its cache), then again on that cache; numba's cache log
  (``NUMBA_DEBUG_CACHE``) says what each run saved and loaded.  A trajectory this small takes the
  plain-numpy path (:mod:`granflow.coarse.plain`), which compiles and loads nothing.
- Whole processes, alternating (the order rotates every round), median of ``REPEATS``, with
  Python's default bytecode cache: the coarse-graining (numba cache where it lives by default,
  warmed first), ``import granflow.coarse``, the coarse-graining API's import, the floor, the
  floor with numba imported and the floor with numba's start-up (one cached kernel's first call:
  numba initialises its compiler's typing and target contexts, which import scipy.linalg, before
  it loads a kernel from the cache), what the plain-numpy path saves a small coarse-graining.
  Wall and CPU (user + system, from the children's resource usage) times: the machine is
  shared, and CPU time is the less load-sensitive of the two.
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.__main__ import machine_facts
from granflow.dem.runner import Runner, work_dir_for
from granflow.scenes import make_scene

OUT = Path(__file__).resolve().parent / "out" / "startup"
TRAJECTORY = OUT / "simple_shear_1058x192.traj.nc"
SCENE = dict(Lx=8.0, Ly=8.0, H=11.0, t_steady_max=6.0, steady_window=3.0, require_steady=False,
             n_frames=192, frame_dt=0.1)
REPEATS = 9
#: Trajectories of one ``granflow coarse-grain`` call in the batch row (copies of the one).
BATCH = 8
FIRST_RUN_REPEATS = 3
#: Goals: the coarse package's import within this factor of the floor; the whole coarse-graining
#: process under this many seconds.
IMPORT_RATIO_GOAL = 1.3
PROCESS_GOAL_S = 2.0
#: The floor and numba's start-up: one kernel of granflow's loaded from numba's cache and run
#: (forced: a series this small would take the plain-numpy path).
NUMBA_START_UP = ("import xarray, dask.array; from granflow import stats; stats.PLAIN_VALUES = -1; "
                  "stats.standard_error([[0.0], [1.0], [2.0]])")


def trajectory() -> Path:
    """The benchmark's trajectory, made (or a killed making continued) when absent."""
    if not TRAJECTORY.exists():
        OUT.mkdir(parents=True, exist_ok=True)
        resume = (work_dir_for(TRAJECTORY) / "state.json").exists()
        Runner(make_scene("simple_shear", "quick", **SCENE), TRAJECTORY, resume=resume).run()
    return TRAJECTORY


def _granflow() -> list[str]:
    script = Path(sys.executable).with_name("granflow")
    return [str(script)] if script.exists() else [sys.executable, "-m", "granflow"]


def _clean_env(**extra) -> dict:
    """This process's environment without numba cache settings and with Python's default
    bytecode caching (a ``PYTHONDONTWRITEBYTECODE`` here would have every process compile
    granflow's modules again), plus ``extra``."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES", "NUMBA_DEBUG_CACHE",
                        "PYTHONDONTWRITEBYTECODE")}
    return dict(env, **extra)


def timed(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float, str]:
    """Wall and CPU seconds of one whole process, and its standard output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu, proc.stdout


def first_and_cached(cg: list[str], tmp: Path) -> dict:
    """Median wall and CPU times of a coarse-graining on an empty numba cache and on the cache it
    wrote, and the numbers of cache entries each saved and loaded."""
    runs = {"first": [], "cached": []}
    for k in range(FIRST_RUN_REPEATS):
        cache = tmp / f"numba_cache_{k}"
        env = _clean_env(NUMBA_CACHE_DIR=str(cache), NUMBA_DEBUG_CACHE="1")
        for label in runs:
            wall, cpu, log = timed(cg, tmp, env)
            runs[label].append((wall, cpu, log.count("[cache] data saved"),
                                log.count("[cache] data loaded")))
        if cache.exists():      # numba makes it only when a kernel is compiled
            shutil.rmtree(cache)
    return {label: [statistics.median(r[i] for r in rows) for i in range(4)]
            for label, rows in runs.items()}


def alternating(commands: dict[str, list[str]], tmp: Path) -> dict[str, tuple[float, float]]:
    """Median wall and CPU times of each command, run in turn, the order rotating each round."""
    env = _clean_env()
    names = list(commands)
    for name in names:       # warm the page cache and numba's default cache
        timed(commands[name], tmp, env)
    times = {name: [] for name in names}
    for k in range(REPEATS):
        for name in names[k % len(names):] + names[:k % len(names)]:
            times[name].append(timed(commands[name], tmp, env)[:2])
    return {name: (statistics.median(t[0] for t in ts), statistics.median(t[1] for t in ts))
            for name, ts in times.items()}


def other_load() -> str:
    """The LAMMPS runs (``granflow run``) and the load average while measuring."""
    runs = 0
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            args = cmdline.read_bytes().split(b"\0")
        except OSError:
            continue
        if any(a.endswith(b"granflow") for a in args) and b"run" in args:
            runs += 1
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"{runs} LAMMPS run(s) (`granflow run`) running; load average {load} on "
            f"{os.cpu_count()} cores")


def _n_particles_frames(path: Path) -> tuple[int, int]:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.sizes["particle"], ds.sizes["frame"]


def _verdict(ok: bool) -> str:
    return "**met**" if ok else "**NOT met**"


def run() -> str:
    traj = trajectory()
    n, frames = _n_particles_frames(traj)
    python = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cg = [*_granflow(), "coarse-grain", str(traj), "--out", str(tmp / "fields.nc")]
        copies = [tmp / f"copy{k}.traj.nc" for k in range(BATCH)]
        for copy in copies:
            copy.symlink_to(traj)
        batch = [*_granflow(), "coarse-grain", *map(str, copies)]
        load_before = other_load()
        first = first_and_cached(cg, tmp)
        commands = {
            "cg": ("`granflow coarse-grain` (phi, v, T, sigma)", cg),
            "batch": (f"`granflow coarse-grain` of {BATCH} trajectories in one call, per file",
                      batch),
            "pkg": ("`python -c \"import granflow.coarse\"`",
                    [python, "-c", "import granflow.coarse"]),
            "api": ("`python -c \"from granflow.coarse import coarse_grain_file\"`",
                    [python, "-c", "from granflow.coarse import coarse_grain_file"]),
            "floor": ("`python -c \"import xarray, dask.array\"` (floor)",
                      [python, "-c", "import xarray, dask.array"]),
            "numba": ("floor and `import numba`",
                      [python, "-c", "import xarray, dask.array, numba"]),
            "kernel": ("floor and numba's start-up (a cached kernel's first call, "
                       "`granflow.stats.standard_error`)", [python, "-c", NUMBA_START_UP]),
        }
        times = alternating({key: cmd for key, (_, cmd) in commands.items()}, tmp)
        times["batch"] = tuple(t / BATCH for t in times["batch"])
        load_after = other_load()
    floor_wall, floor_cpu = times["floor"]
    rows = ["| command | wall (s) | CPU (s) | wall / floor | CPU / floor |",
            "|---|---:|---:|---:|---:|"]
    for key, (label, _) in commands.items():
        wall, cpu = times[key]
        rows.append(f"| {label} | {wall:.2f} | {cpu:.2f} | {wall / floor_wall:.2f}x | "
                    f"{cpu / floor_cpu:.2f}x |")
    (cg_wall, cg_cpu), (pkg_wall, _), (api_wall, api_cpu) = (times[k] for k in ("cg", "pkg", "api"))
    f_wall, f_cpu, f_saved, f_loaded = first["first"]
    c_wall, c_cpu, c_saved, c_loaded = first["cached"]
    # nothing compiled on the second run; with kernels in use, they came from the cache
    cache_ok = c_saved == 0 and (c_loaded > 0 or f_saved == 0)
    kernels_used = ("" if f_saved or f_loaded else
                    " (no compiled kernel is used: the sums and errors take the plain-numpy path)")
    return (
        "## startup: whole-process start-up cost\n\n"
        "Machine of this section:\n\n" + machine_facts() + "\n"
        f"Trajectory: `simple_shear` quick, {n:,} particles x {frames} frames, made by granflow's "
        f"LAMMPS runner ({', '.join(f'{k}={v}' for k, v in SCENE.items())}); coarse-grained on "
        "the default planar grid (planes every 0.25 d).  Load while measuring: at the start "
        f"{load_before}; at the end {load_after}.  Under this load wall times are up to several "
        "times the CPU times; the commands alternate, so their ratios see the same load.\n\n"
        f"First run against cached run (`NUMBA_CACHE_DIR` on an empty folder, median of "
        f"{FIRST_RUN_REPEATS} pairs): first {f_wall:.2f} s wall / {f_cpu:.2f} s CPU "
        f"({f_saved:.0f} cache entries saved, {f_loaded:.0f} loaded), cached {c_wall:.2f} s wall "
        f"/ {c_cpu:.2f} s CPU ({c_saved:.0f} saved, {c_loaded:.0f} loaded){kernels_used}: "
        f"nothing compiled after the first run {_verdict(cache_ok)}.\n\n"
        f"Whole processes, numba cache warm, Python's bytecode cache on, median of {REPEATS} "
        "alternating rounds:\n\n"
        + "\n".join(rows) + "\n\n"
        f"Goals: import within {IMPORT_RATIO_GOAL}x of the floor: `import granflow.coarse` "
        f"{pkg_wall / floor_wall:.2f}x wall {_verdict(pkg_wall / floor_wall <= IMPORT_RATIO_GOAL)} "
        "(the package's names are imported on first use, so this loads almost nothing); the "
        f"coarse-graining API it exports {api_wall / floor_wall:.2f}x wall "
        f"{_verdict(api_wall / floor_wall <= IMPORT_RATIO_GOAL)}, {api_cpu / floor_cpu:.2f}x CPU "
        f"{_verdict(api_cpu / floor_cpu <= IMPORT_RATIO_GOAL)}.  Whole-process coarse-graining "
        f"under {PROCESS_GOAL_S} s: {cg_wall:.2f} s wall {_verdict(cg_wall < PROCESS_GOAL_S)}, "
        f"{cg_cpu:.2f} s CPU {_verdict(cg_cpu < PROCESS_GOAL_S)} (the floor alone: "
        f"{floor_wall:.2f} s wall, {floor_cpu:.2f} s CPU, which leaves "
        f"{cg_cpu - floor_cpu:.2f} s CPU of the coarse-graining to granflow's modules, netCDF4, "
        "the read, the sums, the averages and the write; numba's start-up, which the plain-numpy "
        f"path does without, would add {times['kernel'][1] - floor_cpu:.2f} s CPU).  Many files "
        f"in one call: {times['batch'][0]:.2f} s wall, {times['batch'][1]:.2f} s CPU per file "
        f"({cg_cpu / times['batch'][1]:.1f}x less CPU than a process each), under "
        f"{PROCESS_GOAL_S} s {_verdict(times['batch'][1] < PROCESS_GOAL_S)}; the goal itself is "
        "for one file in one process.\n"
    )
