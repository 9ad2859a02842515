"""DEM stage: LAMMPS throughput per scene against LAMMPS's own granular chute benchmark, the
zone-gravity formulations of the chute, the runner's overhead, and the 2-core speed-up.

Run: ``python -m benchmarks dem`` (part of ``make bench``).  Cost: most of it building the
quick-scale packings and the reference's data file once (cached in ``benchmarks/out/dem/``; the
quick chute's more than 8 cpu-minutes, the data file about 14), then the measurements.

- Throughput: every scene at ``quick`` scale, continued from its settled packing for a short
  window with the flow phase's fixes, one core; each measurement followed by one of LAMMPS's
  chute benchmark (``benchmarks/lammps_chute/``), so that each ratio is of two runs side by side;
  medians of 3.  Throughput per CPU second of the run (LAMMPS's loop time times its CPU share),
  which other processes on the machine leave nearly unchanged; atoms counted as LAMMPS counts
  them, frozen walls and base included (a column also gives the ratio of mobile atom-steps).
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

import numpy as np
import xarray as xr

from benchmarks.lammps_chute.build_data import N_ATOMS, N_BASE, build
from granflow._lammps import lmp_executable, load_libmpi, mpiexec_executable, new_lammps
from granflow.dem.runner import Runner
from granflow.dem.timing import SECTIONS, RunTiming, parse_runs
from granflow.scenes import SCENE_NAMES, make_scene

CACHE = Path(__file__).resolve().parent / "out" / "dem"
REFERENCE = Path(__file__).resolve().parent / "lammps_chute"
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
    # overwrite: a killed build's work folder is cleared rather than refused
    runner = Runner(make_scene(name, "quick"), CACHE / f"{name}.traj.nc", checkpoint_every=1e9,
                    overwrite=True)
    if not restart.exists():
        built = runner.build_checkpoint()
        shutil.move(built, restart)
        shutil.rmtree(runner.work, ignore_errors=True)
    return restart, runner


#: Printed at the end of an input by :func:`contacts_run`: the mean number of contacts per atom
#: (overlapping pairs, ``compute contact/atom``; frozen atoms included).
_CONTACTS = re.compile(r"^MEAN_CONTACTS (\S+)$", re.M)


def _lmp_log(lines: list[str], launcher: list[str], extra: list[str], threads: int = 1,
             data: Path | None = None) -> str:
    """The log of an input run with ``lmp`` (``data`` linked into its folder)."""
    with tempfile.TemporaryDirectory() as tmp:
        inp, log = Path(tmp) / "in.lmp", Path(tmp) / "log.lammps"
        inp.write_text("\n".join(lines) + "\n")
        if data is not None:
            (Path(tmp) / data.name).symlink_to(data)
        subprocess.run([*launcher, lmp_executable(), *extra, "-in", str(inp), "-log", str(log),
                        "-screen", "none", "-nocite"], check=True, env=_env(threads), cwd=tmp)
        return log.read_text()


def last_run(lines: list[str], launcher: list[str], extra: list[str], threads: int = 1,
             data: Path | None = None) -> RunTiming:
    """LAMMPS's timing of the last run of an input (:func:`_lmp_log`)."""
    return parse_runs(_lmp_log(lines, launcher, extra, threads, data))[-1]


def contacts_run(lines: list[str], data: Path | None = None) -> tuple[RunTiming, float]:
    """LAMMPS's timing of the last run of an input on one core, and the mean contacts per atom
    after it (a ``run 0`` after the timed run): the pair loop's work grows with them."""
    text = _lmp_log([*lines, "compute bench_contacts all contact/atom",
                     "compute bench_contacts_sum all reduce sum c_bench_contacts",
                     "variable bench_mean_contacts equal c_bench_contacts_sum/atoms",
                     "thermo_style custom step v_bench_mean_contacts", "run 0 post no",
                     'print "MEAN_CONTACTS ${bench_mean_contacts}"'], [], [], data=data)
    return [r for r in parse_runs(text) if r.steps][-1], float(_CONTACTS.findall(text)[-1])


def reference_run() -> tuple[RunTiming, float]:
    """LAMMPS's granular chute benchmark (``bench/in.chute``) on one core."""
    data = CACHE / "data.chute"
    if not data.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        build(data)
    return contacts_run((REFERENCE / "in.chute").read_text().splitlines(), data)


def with_variable_gravity(runner: Runner, lines: list[str]) -> list[str]:
    """The chute's flow input with the zone gravity as atom-style variables."""
    ours = runner.scene.commands_gravity()
    at = lines.index(ours[0])
    return lines[:at] + runner.scene.commands_gravity_variable() + lines[at + len(ours):]


def throughput() -> str:
    cases = [(name, name, False) for name in SCENE_NAMES]
    cases.append(("inclined_chute, zone gravity as atom-style variables", "inclined_chute", True))
    # per label: ((scene timing, contacts), (reference timing, contacts)) of runs side by side
    pairs = {label: [] for label, _, _ in cases}
    for _ in range(REPEATS):
        for label, name, variable in cases:
            restart, runner = settled_restart(name)
            steps = 3000 if runner.scene.family == "planar" else 2000
            lines = [*runner.flow_input(restart), "run 100", f"run {steps}"]
            if variable:
                lines = with_variable_gravity(runner, lines)
            pairs[label].append((contacts_run(lines), reference_run()))
    refs = [ref for label in pairs for _, ref in pairs[label]]
    rows = ["| run (1 core) | atoms | frozen | steps | contacts per atom | atom-steps per CPU s "
            "| ratio to the reference | ratio, mobile atoms only | ratio per contact | "
            "atom-steps/s (wall) | CPU share | " + " | ".join(f"{k} %" for k in SECTIONS) + " |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|" + "---:|" * len(SECTIONS),
            _row(f"LAMMPS bench/in.chute (reference, median of {len(refs)})", refs, N_BASE,
                 ["1", "1", "1"])]
    ref_mobile = (N_ATOMS - N_BASE) / N_ATOMS
    below = []
    for label, name, variable in cases:
        runs = [run for run, _ in pairs[label]]
        frozen = _frozen_atoms(name)
        ratio = statistics.median(t.atom_steps_per_cpu_s / r.atom_steps_per_cpu_s
                                  for (t, _), (r, _) in pairs[label])
        per_contact = statistics.median(t.atom_steps_per_cpu_s * z / (r.atom_steps_per_cpu_s * zr)
                                        for (t, z), (r, zr) in pairs[label])
        mobile = ratio * (runs[0][0].atoms - frozen) / runs[0][0].atoms / ref_mobile
        rows.append(_row(label, runs, frozen, [f"**{ratio:.2f}**", f"{mobile:.2f}",
                                                f"{per_contact:.2f}"]))
        if ratio < 0.8 and not variable:
            below.append(f"{name} ({ratio:.2f})")
    goal = ("met by every scene" if not below else "not met by " + ", ".join(below))
    return ("\n".join(rows) + "\n\nRatio per contact: of contact-steps (atom-steps times contacts "
            "per atom) per CPU second, the pair loop's work.\n\n"
            f"Goal >= 0.8x the reference per core (all atoms): {goal}.")


def _row(label: str, runs: list[tuple[RunTiming, float]], frozen: int, ratios: list[str]) -> str:
    """A table row of medians over ``runs`` (timing, contacts per atom)."""
    med = statistics.median
    timings = [t for t, _ in runs]
    shares = [med(100.0 * t.sections[k] / t.loop_s for t in timings) for k in SECTIONS]
    return (f"| {label} | {timings[0].atoms} | {frozen} | {timings[0].steps} | "
            f"{med(z for _, z in runs):.2f} | "
            f"{med(t.atom_steps_per_cpu_s for t in timings):.3g} | {' | '.join(ratios)} | "
            f"{med(t.steps * t.atoms / t.loop_s for t in timings):.3g} | "
            f"{med(t.cpu_percent for t in timings):.0f} % | "
            + " | ".join(f"{x:.1f}" for x in shares) + " |")


def _frozen_atoms(name: str) -> int:
    """Atoms of the wall or base types in a scene's settled packing."""
    restart, _ = settled_restart(name)
    lmp = new_lammps()
    try:
        lmp.command(f"read_restart {restart}")
        return int((np.ctypeslib.as_array(lmp.gather("type", 0, 1)) != 1).sum())
    finally:
        lmp.close()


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
    runs = {k: [] for k in configs}
    for _ in range(REPEATS):
        for label, (launcher, extra, threads) in configs.items():
            runs[label].append(last_run(lines, launcher, extra, threads))
    base = statistics.median(t.loop_s for t in runs["1 core"])
    rows = ["| configuration | loop time (s), median of 3 | speed-up | CPU use per rank (LAMMPS) |",
            "|---|---:|---:|---:|"]
    for label, (_, _, threads) in configs.items():
        t = statistics.median(r.loop_s for r in runs[label])
        cpu = statistics.median(r.cpu_percent or float("nan") for r in runs[label])
        rows.append(f"| {label} | {t:.2f} | {base / t:.2f}x | {cpu:.0f} % of {100 * threads} % |")
    return ("2-core speed-up on the quick inclined chute (10,964 particles, 1500 steps; goal "
            ">= 1.5x); a CPU use below what the configuration can take means that other processes "
            "held the cores, and the speed-up then measures them:\n\n" + "\n".join(rows))


def run() -> str:
    load = os.getloadavg()
    return "\n\n".join([
        "## DEM (LAMMPS) throughput, runner overhead, parallel speed-up",
        f"Load average when this section started: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
        "(other processes share the 2 cores; ratios are measured side by side).",
        throughput(), overhead(), speedup(),
    ])
