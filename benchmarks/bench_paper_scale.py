"""The paper-scale chute on this machine: a bounded run of 131,566 spheres on two MPI ranks, its
memory, throughput and bytes per frame, and the coarse-graining of its trajectory on the paper's
97 x 97 grid (time and peak memory for two numbers of frames, to show the reading streams).

Run: ``python -m benchmarks paper_scale`` (part of ``make bench``; about 10 minutes on 2 cores).
The spheres are still falling from the insertion lattice in so short a run, so its throughput is
that of a dilute packing, not of the flowing layer: the README's campaign cost takes the flowing
quick chute's atom-steps per second instead (LAMMPS's cost per atom-step is nearly independent of
the box length).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

from granflow.dem.timing import SECTIONS
from granflow.scenes import make_scene
from granflow.scenes.base import FIELDS

#: A settling segment, a flow segment and ``n_frames`` frames 11 steps apart.
BUDGET = ["t_settle=0.05", "settle_ke=1e6", "t_steady_max=0.05", "steady_window=0.05",
          "require_steady=false", "monitor_dt=0.05", "frame_dt=0.001"]
N_FRAMES = 36
COARSE_FRAMES = (12, 36)


#: Runs a command and prints the largest resident set (KiB) of any process of its tree.
_PEAK = ("import resource, subprocess, sys; rc = subprocess.run(sys.argv[1:]).returncode; "
         "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); "
         "sys.exit(rc)")


def timed(cmd: list[str]) -> tuple[float, float]:
    """Wall seconds and the largest resident set (MiB) of any process of ``cmd``."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _PEAK, *cmd], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    return wall, int(proc.stderr.split()[-1]) / 1024.0


def dem_run(out: Path, n_frames: int) -> tuple[float, float]:
    sets = [a for s in [*BUDGET, f"n_frames={n_frames}", "fields=" + ",".join(FIELDS)]
            for a in ("--set", s)]
    # a checkpoint, so a block of frames, after every segment: as in a real run, where 300 s
    # hold one or two frames, the frames in memory are those of one block
    return timed([sys.executable, "-m", "granflow", "run", "inclined_chute", "--scale", "paper",
                  "--np", "2", *sets, "--out", str(out), "--checkpoint-every", "0"])


def bytes_per_frame(ds: xr.Dataset) -> dict[str, float]:
    """Uncompressed bytes per frame of each field set (positions always), from the variables'
    sizes."""
    per_particle = {"velocity": ("vx", "vy", "vz"),
                    "stress": tuple(v for v in ds if v.startswith("stress_")
                                    and not v.startswith("stress_antisym_")),
                    "torque": tuple(v for v in ds if v.startswith("stress_antisym_"))}
    base = sum(ds[v].nbytes for v in ("x", "y", "z")) / ds.sizes["frame"]
    out = {"positions": base}
    for k, names in per_particle.items():
        out[k] = sum(ds[v].nbytes for v in names) / ds.sizes["frame"]
    return out


def run() -> str:
    scene = make_scene("inclined_chute", "paper")
    coarse = []  # (frames, grid, wall s, peak MiB)
    with tempfile.TemporaryDirectory() as tmp:
        traj = Path(tmp) / "paper.traj.nc"
        wall, peak = dem_run(traj, N_FRAMES)
        with xr.open_dataset(traj) as ds:
            timing = json.loads(ds.attrs["lammps_timing"])
            sizes = bytes_per_frame(ds)
        on_disk = traj.stat().st_size / N_FRAMES
        for n_frames in COARSE_FRAMES:
            fields = Path(tmp) / f"paper_{n_frames}.fields.nc"
            cg_wall, cg_peak = timed([sys.executable, "-m", "granflow", "coarse-grain",
                                      str(traj), "--out", str(fields), "--n-blocks", "4",
                                      "--frames", f"0:{n_frames}"])
            with xr.open_dataset(fields) as f:
                grid = "x".join(str(f.sizes[d]) for d in ("y", "z") if d in f.sizes)
            coarse.append((n_frames, grid, cg_wall, cg_peak))
    mib = {k: v / 2**20 for k, v in sizes.items()}
    sets = {"velocity": mib["positions"] + mib["velocity"],
            "velocity, stress (default)": mib["positions"] + mib["velocity"] + mib["stress"],
            "velocity, stress, torque": sum(mib.values())}
    (f0, _, t0, m0), (f1, _, t1, m1) = coarse[0], coarse[-1]
    return "\n\n".join([
        "## paper_scale: the paper's chute on 2 MPI ranks, and its coarse-graining",
        f"Scene: inclined_chute at paper scale, {scene.n_particles():,} spheres in "
        f"{scene.Lx:g} d x {scene.Ly:g} d, k_n/(P d) target {scene.stiffness_number:g}, "
        f"time step {scene.dt:.3g} ({1 / scene.dt:,.0f} steps per time unit); a bounded "
        f"budget ({', '.join(BUDGET)}, n_frames={N_FRAMES}, all particle fields): the spheres "
        "are still falling from the insertion lattice, so the throughput is that of a dilute "
        "packing.",
        f"`granflow run --np 2 --checkpoint-every 0`: {wall:.0f} s wall, largest process {peak:.0f} MiB, "
        f"{timing['atom_steps_per_cpu_s']:.3g} atom-steps per CPU second (LAMMPS's time: "
        + ", ".join(f"{k} {timing['percent'][k]:.0f} %" for k in SECTIONS)
        + f"), {on_disk / 2**20:.2f} MiB per frame on disk (zlib).",
        "Uncompressed MiB per frame by field set (float32, positions always): "
        + ", ".join(f"{k} {v:.1f}" for k, v in sets.items()) + ".",
        "Coarse-graining the first frames of that trajectory (`granflow coarse-grain --frames`, "
        "default fields phi, v, T, sigma, the chute's default grid, 4 blocks), a process of "
        "its own each:\n\n"
        "| frames | grid (y x z) | wall (s) | peak memory (MiB) |\n"
        "|---:|---|---:|---:|\n"
        + "\n".join(f"| {n} | {g} | {t:.1f} | {m:.0f} |" for n, g, t, m in coarse),
        f"Marginal cost {(t1 - t0) / (f1 - f0):.2f} s per frame (the difference of the two "
        f"rows over their frames); peak memory {round(m1 - m0):+d} MiB from {f0} to {f1} frames.",
    ])
