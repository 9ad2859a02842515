"""A stand-in for LAMMPS's ``bench/data.chute``, built with the project's LAMMPS wheel.

The original data file (a flowing state of 32,000 spheres) is not among the stored copies of the
LAMMPS repository this project can reach; ``README.md`` beside this file lists what its
published log fixes and how far this stand-in matches it.  Construction:

1. 32,000 spheres (diameter 1, density 1) placed at random points of a jittered lattice in the
   periodic 40 x 20 box (granflow's insertion of its paper-scale scenes), poured onto a flat
   frictional floor with soft contacts (k_n = 2000, dt = 1e-3, LAMMPS's ``examples/pour``
   values) until at rest;
2. the 912 lowest become the frozen base (type 2, the count of ``bench/in.chute``'s log);
3. the benchmark's own contact model and step (k_n = 2e5, dt = 1e-4): 20,000 steps with a
   viscous damping (the soft pour's overlaps would otherwise launch the pile: without it the
   first stand-in kept 0.03 contacts per atom, a granular gas), then 30,000 steps of the
   benchmark's own driving (gravity at 26 degrees, base frozen) from rest, so that the packing
   is a flow's;
4. every velocity and spin scaled by one factor so that the kinetic energy is the log's step-0
   value.

Run: ``python -m benchmarks.lammps_chute.build_data OUT`` (about 14 cpu-minutes: the pour of
32,000 spheres, then the 50,000 stiff steps); the DEM benchmark builds it once into
``benchmarks/out/dem/``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from granflow._lammps import new_lammps
from granflow.scenes.base import lattice_insertion_commands

N_ATOMS, N_BASE = 32000, 912
LX, LY = 40.0, 20.0
#: Total translational kinetic energy at step 0 of the benchmark's log (``thermo_modify norm no``).
REFERENCE_KE = 784139.13
SOFT = "hooke/history 2000.0 NULL 50.0 NULL 0.5 0"
STIFF = "hooke/history 200000.0 NULL 50.0 NULL 0.5 0"
#: Steps (dt = 1e-4) of damped relaxation under the stiff contacts, then of flow at 26 degrees.
RELAX_STEPS, FLOW_STEPS = 20_000, 30_000
#: Insertion height: a fill of 0.2.
Z_INSERT = N_ATOMS * np.pi / 6.0 / (0.2 * LX * LY)


def build(path, seed: int = 28361, at_rest: float = 1e-5, max_steps: int = 200_000) -> Path:
    """Write the stand-in data file to ``path``; returns it.

    Raises
    ------
    RuntimeError
        If fewer than 32,000 spheres could be inserted or the pour is not at rest (kinetic
        energy per atom below ``at_rest``) within ``max_steps``.
    """
    path = Path(path)
    lmp = new_lammps()
    try:
        for line in [
            "units lj", "atom_style sphere", "boundary p p fm", "newton off",
            "comm_modify vel yes",
            f"region box block 0 {LX} 0 {LY} 0 {Z_INSERT + 1.0:.4f} units box",
            "create_box 2 box",
            f"pair_style gran/{SOFT}", "pair_coeff * *",
            "neighbor 0.2 bin", "neigh_modify delay 0", "timestep 0.001",
            f"region insert block 0 {LX} 0 {LY} 0.5 {Z_INSERT:.4f} units box",
            *lattice_insertion_commands(N_ATOMS, (LX, LY), (0.0, 0.5, Z_INSERT), 1.0, seed),
            f"fix floor all wall/gran {SOFT} zplane 0.0 NULL",
            "fix fall all gravity 1.0 vector 0 0 -1",
            "fix move all nve/sphere",
            "compute ke all ke", "variable ke equal c_ke/atoms",
        ]:
            lmp.command(line)
        if lmp.get_natoms() != N_ATOMS:
            raise RuntimeError(f"only {lmp.get_natoms()} of {N_ATOMS} spheres inserted")
        steps = 0
        lmp.command("run 20000")
        steps += 20000
        while lmp.extract_variable("ke") > at_rest:
            if steps >= max_steps:
                raise RuntimeError(f"pour still moving after {steps} steps "
                                   f"(kinetic energy per atom {lmp.extract_variable('ke'):.3g})")
            lmp.command("run 5000 pre no")
            steps += 5000
        z = np.sort(np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)[:, 2])
        z_cut = 0.5 * (z[N_BASE - 1] + z[N_BASE])
        for line in [
            f"region base block INF INF INF INF INF {z_cut:.10g} units box",
            "set region base type 2", "region base delete",
            "group bottom type 2", "group active subtract all bottom",
            "neigh_modify exclude group bottom bottom",
            "unfix move", "unfix floor",
            f"pair_style gran/{STIFF}", "pair_coeff * *", "neighbor 0.1 bin", "timestep 0.0001",
            "velocity all set 0.0 0.0 0.0 units box", "set group all omega 0.0 0.0 0.0",
            "fix freeze bottom freeze", "fix move active nve/sphere",
            # the soft pour's overlaps would launch the pile under the stiff contacts: damp them
            "fix damp active viscous 2.0", f"run {RELAX_STEPS}", "unfix damp",
            # the benchmark's own driving, from rest: the contact network of a flow
            "unfix fall", "fix fall all gravity 1.0 chute 26.0", f"run {FLOW_STEPS}",
        ]:
            lmp.command(line)
        _scale_to_reference(lmp)
        lmp.command(f"change_box all z final 0.0 {_z_top(lmp):.6f} units box")
        tmp = path.with_name(path.name + ".tmp")
        lmp.command(f"write_data {tmp} nocoeff")
        tmp.replace(path)
    finally:
        lmp.close()
    return path


def _z_top(lmp) -> float:
    return float(np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)[:, 2].max())


def _scale_to_reference(lmp) -> None:
    """Scale every velocity and spin by one factor so that the translational kinetic energy is
    the log's step-0 value (one process: the local arrays hold every atom)."""
    np_lmp = lmp.numpy
    n = lmp.extract_setting("nlocal")
    v, omega = np_lmp.extract_atom("v")[:n], np_lmp.extract_atom("omega")[:n]
    mass = np_lmp.extract_atom("rmass")[:n]
    factor = np.sqrt(2.0 * REFERENCE_KE / np.sum(mass[:, None] * v**2))
    v *= factor
    omega *= factor


if __name__ == "__main__":
    print(build(sys.argv[1]))
