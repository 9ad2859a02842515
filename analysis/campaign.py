"""The quick-scale DEM campaign of the catalog: which runs, with which parameters, in which order.

Usage::

    python analysis/campaign.py --list                 # each run: trajectory in runs/? in the catalog?
    python analysis/campaign.py [--only LABEL ...]     # run what is missing, one after another

Each run writes ``runs/<label>.traj.nc`` through ``granflow run`` (checkpoints every 5 minutes;
a killed campaign resumes the unfinished run).  "Missing" means no trajectory in ``runs/``
(gitignored), whatever the catalog holds: on a fresh clone every run is missing and the whole
campaign (hours) reruns unless ``--only`` picks runs.  Cost on one core at about 5e6 atom-steps/s:
simple shear and concave 6-20 minutes each, gravity-driven planar flows about 20 minutes, each
chute angle 50-70 minutes.

Choice of conditions (reduced units, see granflow/scenes): simple shear spans I of about 0.01
to 0.5 through V_wall/H; low I and the Theta spread of the non-local creeping zone come from
shear under gravity and the two gravity chutes, where the pressure grows with depth; the
concave flows add a shear rate that is smallest near the walls.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUNS_DIR = ROOT / "runs"

#: Per-particle fields of the runs that also feed the stress-symmetry check (torques).
TORQUE = "velocity,stress,torque"
#: (label, scene, overrides); times in the scene's reduced units.
RUNS = [
    # rerun on 2026-12-15 with torques (the stress-symmetry check on the chute) and the current
    # settling; the first tan 0.60 run (no torques) is in the catalog's git history
    ("inclined_chute_t0.60", "inclined_chute", {"tan_theta": 0.60, "fields": TORQUE}),
    ("simple_shear_V1.0", "simple_shear", {"V_wall": 1.0, "t_steady_max": 600, "frame_dt": 1.5}),
    ("simple_shear_V0.2", "simple_shear", {"V_wall": 0.2, "t_steady_max": 1500, "frame_dt": 5.0}),
    ("simple_shear_V2.5", "simple_shear", {"V_wall": 2.5, "t_steady_max": 400, "frame_dt": 1.5}),
    ("simple_shear_V6.0", "simple_shear", {"V_wall": 6.0, "t_steady_max": 400, "frame_dt": 1.5}),
    ("simple_shear_V0.5", "simple_shear", {"V_wall": 0.5, "t_steady_max": 800, "frame_dt": 2.5}),
    ("concave_G0.010", "concave", {"G_concave": 0.010, "t_steady_max": 600, "frame_dt": 1.5}),
    ("concave_G0.005", "concave", {"G_concave": 0.005, "t_steady_max": 600, "frame_dt": 1.5}),
    ("concave_G0.020", "concave", {"G_concave": 0.020, "t_steady_max": 600, "frame_dt": 1.5}),
    ("shear_gravity_V2.0", "shear_gravity", {"V_wall": 2.0}),
    ("vertical_chute_P8", "vertical_chute", {"P_wall": 8.0}),
    ("tilted_chute_P5", "tilted_chute", {"P_wall": 5.0}),
    ("inclined_chute_t0.47", "inclined_chute", {"tan_theta": 0.47}),
    # the creeping zone needs a long plateau and window: total shear >= 1 down to I ~ 1e-3
    ("shear_gravity_V1.0", "shear_gravity", {"V_wall": 1.0, "steady_window": 150.0, "frame_dt": 4.0}),
    ("shear_gravity_V4.0", "shear_gravity", {"V_wall": 4.0, "steady_window": 100.0, "frame_dt": 2.5,
                                             "fields": TORQUE}),
    # Started from rest, the wall-driven chutes jam (the walls' friction carries the weight;
    # kinetic energy 1e-16 to 1e-10 m G d) at P_wall = 11 and 15 (vertical) and 7 and 10
    # (tilted), while 8 and 5 flow (plug v_x ~ 13 sqrt(G d)).  Below those the flow runs away:
    # at P_wall = 5 (vertical) and 3 (tilted) the kinetic energy reached 1.4e3 and 3.4e2 m G d
    # (plug ~ 50 and 26 sqrt(G d), I >> 1) and was stopped (runs/runaway/).  The window of
    # steady, dense flow is narrow; the second pressures sit inside it.  Jammed runs stay out of
    # the catalog (runs/jammed/).
    ("vertical_chute_P9", "vertical_chute", {"P_wall": 9.0, "fields": TORQUE}),
    ("tilted_chute_P6", "tilted_chute", {"P_wall": 6.0, "fields": TORQUE}),
    # simple_shear V_wall = 12 (fields TORQUE) failed in the flow phase: LAMMPS "Too many
    # neighbor bins" (the top wall flew off a gas-like layer); V = 6 already reaches I ~ 0.5
    ("inclined_chute_t0.50", "inclined_chute", {"tan_theta": 0.50}),
    ("inclined_chute_t0.55", "inclined_chute", {"tan_theta": 0.55}),
    # Second realisations.  Shear under gravity with a window long enough for total shear >= 1
    # down to I ~ 3e-4 in the creeping zone (the low-I panels of the p2 fit); planned for 400
    # frames, cut to 260 (window 1950) when the first session's time ran short.  Two more seeds
    # of simple shear V1.0 give run-to-run scatter to test the standard errors against.
    ("shear_gravity_V1.0_seed2", "shear_gravity",
     {"V_wall": 1.0, "seed": 2, "steady_window": 150.0, "frame_dt": 7.5, "n_frames": 260}),
    ("simple_shear_V1.0_seed2", "simple_shear",
     {"V_wall": 1.0, "t_steady_max": 600, "frame_dt": 1.5, "seed": 2}),
    ("simple_shear_V1.0_seed3", "simple_shear",
     {"V_wall": 1.0, "t_steady_max": 600, "frame_dt": 1.5, "seed": 3}),
    # chute scale study: second seeds at L_x = 10 d with a 300-time-unit window (the first
    # seeds' 100 fail the stationarity check)
    ("inclined_chute_t0.60_seed2", "inclined_chute",
     {"tan_theta": 0.60, "fields": TORQUE, "seed": 2, "frame_dt": 1.5}),
    ("inclined_chute_t0.47_seed2", "inclined_chute",
     {"tan_theta": 0.47, "fields": TORQUE, "seed": 2, "frame_dt": 1.5}),
    ("inclined_chute_t0.55_seed2", "inclined_chute",
     {"tan_theta": 0.55, "fields": TORQUE, "seed": 2, "frame_dt": 1.5}),
    ("inclined_chute_t0.50_seed2", "inclined_chute",
     {"tan_theta": 0.50, "fields": TORQUE, "seed": 2, "frame_dt": 1.5}),
    # p2's low-I panels: second realisations of the gravity-driven flows whose creeping zones
    # reach I ~ 3e-4, with 1950-unit windows (total local shear >= 1 down to I ~ 2.5e-4 at
    # P ~ 4); each run puts 1-3 points in each panel.  The vertical chute's plug compacts
    # through the window (phi 0.650 -> 0.659, quarter by quarter): excluded, reason in the
    # index.  At V_wall = 4 the top wall may cross the periodic box at most 511 times (LAMMPS's
    # image flags), which caps the flow at 1275 units: 150 frames, and a steady-state limit of
    # 140 (reached at 102).
    ("vertical_chute_P9_seed2", "vertical_chute",
     {"P_wall": 9.0, "seed": 2, "frame_dt": 7.5, "n_frames": 260}),
    ("tilted_chute_P6_seed2", "tilted_chute",
     {"P_wall": 6.0, "seed": 2, "frame_dt": 7.5, "n_frames": 260}),
    ("shear_gravity_V4.0_seed2", "shear_gravity",
     {"V_wall": 4.0, "seed": 2, "steady_window": 100.0, "frame_dt": 7.5, "n_frames": 150,
      "t_steady_max": 140.0}),
    ("shear_gravity_V2.0_seed2", "shear_gravity",
     {"V_wall": 2.0, "seed": 2, "frame_dt": 7.5, "n_frames": 260}),
    # Box size: the paper's planar box (20 d x 16 d, 3.2x the area, about 8,500 particles) at
    # quick scale otherwise, beside the quick box's runs of the same driving (REPORT.md "Box
    # size"); simple shear has three quick seeds for the yardstick.  The tilted chute at
    # P_wall = 6 in this box (seed 3, 600-unit window) jammed: the steady-state test fired at
    # t = 62 on a kinetic energy of 1.9e-4 and v_x stayed 0 over the window (runs/jammed/), where
    # the quick box's seeds 1 and 2 flow (one run: whether the box or the seed moved the narrow
    # window of steady flow is not known).
    ("simple_shear_V1.0_Lx20_Ly16", "simple_shear",
     {"V_wall": 1.0, "t_steady_max": 600, "frame_dt": 1.5, "Lx": 20, "Ly": 16}),
    ("simple_shear_V1.0_Lx20_Ly16_seed2", "simple_shear",
     {"V_wall": 1.0, "t_steady_max": 600, "frame_dt": 1.5, "Lx": 20, "Ly": 16, "seed": 2}),
    # A third tan 0.50 seed: seed 2 fails the stationarity check (v_x), and 0.50 had no
    # stationary run.  Then seed 3 of the tilted chute at P_wall 6 in the quick box, where it
    # flows (dense-region mean v_x 2.34-2.38 over the quarters of its 1725-unit window, steady
    # from t = 140) while seed 3 in the 20 x 16 box jammed: in the quick box three seeds of three
    # flow at P_wall 6, in the paper's box one of one jammed (another packing: box and seed are
    # not separated).
    ("inclined_chute_t0.50_seed3", "inclined_chute",
     {"tan_theta": 0.50, "fields": TORQUE, "seed": 3, "frame_dt": 1.5}),
    ("tilted_chute_P6_seed3", "tilted_chute",
     {"P_wall": 6.0, "seed": 3, "frame_dt": 7.5, "n_frames": 230}),
    ("shear_gravity_V2.0_seed3", "shear_gravity",
     {"V_wall": 2.0, "seed": 3, "frame_dt": 7.5, "n_frames": 260}),
    # Chute scale study: tan 0.60 in a box twice as long (L_x = 20 d, 21,928 particles), seed 2
    # as the quick box's stationary run; a 240-unit window (160 frames) to finish within one
    # session on one core (the L_x = 40 d run of the issue, 4x the particles, did not fit).
    ("inclined_chute_t0.60_Lx20_seed2", "inclined_chute",
     {"tan_theta": 0.60, "fields": TORQUE, "seed": 2, "frame_dt": 1.5, "n_frames": 160,
      "Lx": 20}),
    # Chute scale study: tan 0.60 in the quick box with particles 5x stiffer (k_n/(P d) target
    # 5e4, the ">= 5e4"; the time step falls by sqrt(5)), seed 2 and the 240-unit window
    # of the L_x = 20 d run; 2 MPI ranks, about an hour.
    ("inclined_chute_t0.60_kn50000_seed2", "inclined_chute",
     {"tan_theta": 0.60, "fields": TORQUE, "seed": 2, "frame_dt": 1.5, "n_frames": 160,
      "stiffness_number": 5e4}),
    # Chute scale study: tan 0.60 at L_x = 40 d (43,855 particles), the same window; about 3.4
    # core-hours, about 1.8 h on 2 MPI ranks (it resumes from its checkpoint).
    ("inclined_chute_t0.60_Lx40_seed2", "inclined_chute",
     {"tan_theta": 0.60, "fields": TORQUE, "seed": 2, "frame_dt": 1.5, "n_frames": 160,
      "Lx": 40}),
]


def trajectory(label: str) -> Path:
    return RUNS_DIR / f"{label}.traj.nc"


def command(label: str, scene: str, overrides: dict) -> list[str]:
    out = trajectory(label)
    cmd = [sys.executable, "-m", "granflow", "run", scene, "--scale", "quick", "--out", str(out)]
    for key, value in overrides.items():
        cmd += ["--set", f"{key}={value}"]
    if (out.parent / (out.name + ".work") / "state.json").exists():
        cmd.append("--resume")
    return cmd


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    todo = [r for r in RUNS if args.only is None or r[0] in args.only]
    if args.list:
        from granflow.catalog import load_index

        catalogued = load_index()
        print(f"{'runs/':<7}{'catalog':<9}{'label':<24} scene overrides")
        for label, scene, overrides in todo:
            print(f"{'yes' if trajectory(label).exists() else '--':<7}"
                  f"{'yes' if label in catalogued else '--':<9}{label:<24} {scene} {overrides}")
        return 0
    RUNS_DIR.mkdir(exist_ok=True)
    failed = []
    for label, scene, overrides in todo:
        if trajectory(label).exists():
            continue
        print(f"[campaign] {label}: {' '.join(command(label, scene, overrides))}", flush=True)
        if subprocess.run(command(label, scene, overrides)).returncode != 0:
            failed.append(label)
    if failed:
        print(f"[campaign] failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
