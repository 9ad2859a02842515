"""A head-on binary collision in LAMMPS, to check the contact model against its formulas.

Two mean grains approach each other at relative speed ``v0`` with no gravity; the coefficient
of restitution is the ratio of separation to approach speed, and the contact time the span in
which the surfaces overlap (zero crossings of the overlap interpolated linearly between steps).
For the linear spring-dashpot these must equal ``epsilon`` and ``tau_c`` of
:class:`granflow.material.Material` as the time step goes to zero.

At the production step ``dt = 0.06 tau_c`` LAMMPS's velocity Verlet, whose force uses the
half-step velocity in the dashpot, gives ``epsilon = 0.223`` and a contact time of
``0.962 tau_c`` (measured; both converge to the formulas at first order in ``dt``, and a plain
numpy integration of the same scheme reproduces them).  The paper's runs, with the same model
and step, share this discretisation effect; we keep the paper's formulas for ``gamma_n`` and
``dt`` rather than tune ``gamma_n`` to the integrator.
"""

from __future__ import annotations

import numpy as np

from granflow._lammps import new_lammps
from granflow.material import Material


def binary_collision(material: Material, v0: float = 0.1, d: float | None = None) -> dict:
    """Collide two spheres of diameter ``d`` (default: the mean) head-on.

    Returns
    -------
    dict
        ``restitution``, ``contact_time``, ``steps_in_contact`` and the inputs.
    """
    d = material.d_mean if d is None else d
    lmp = new_lammps()
    gap = 0.5 * v0 * 10 * material.tau_c  # meet after about 5 contact times
    cmds = [
        "units lj", "atom_style sphere", "atom_modify map array", "boundary f f f",
        "newton off", "comm_modify vel yes",
        f"region box block {-2 * d - gap} {2 * d + gap} -2 2 -2 2 units box",
        "create_box 1 box",
        f"create_atoms 1 single {-0.5 * d - 0.5 * gap} 0 0 units box",
        f"create_atoms 1 single {0.5 * d + 0.5 * gap} 0 0 units box",
        f"set group all diameter {d}",
        f"set group all density {material.rho_s}",
        *material.lammps_pair_commands(),
        f"timestep {material.dt:.12g}",
        "neighbor 0.3 bin",
        "fix integ all nve/sphere",
        "velocity all set 0 0 0 units box",
        f"set atom 1 vx {0.5 * v0}",
        f"set atom 2 vx {-0.5 * v0}",
    ]
    try:
        for c in cmds:
            lmp.command(c)
        n_steps = int(np.ceil((gap / v0 + 3.0 * material.tau_c) / material.dt))
        overlap = np.empty(n_steps + 1)
        for k in range(n_steps + 1):
            if k:
                lmp.command("run 1 pre no post no" if k > 1 else "run 1")
            x = np.ctypeslib.as_array(lmp.gather("x", 1, 3)).reshape(-1, 3)
            overlap[k] = d - abs(x[1, 0] - x[0, 0])
        v = np.ctypeslib.as_array(lmp.gather("v", 1, 3)).reshape(-1, 3)
    finally:
        lmp.close()
    inside = np.flatnonzero(overlap > 0)
    if inside.size == 0 or inside[-1] == n_steps:
        raise RuntimeError("binary_collision: the spheres never separated; raise the run length")
    i0, i1 = inside[0], inside[-1]

    def crossing(a):  # fractional step where the overlap changes sign between steps a and a+1
        return a + overlap[a] / (overlap[a] - overlap[a + 1])

    t_in, t_out = crossing(i0 - 1), crossing(i1)
    return {
        "restitution": float((v[1, 0] - v[0, 0]) / v0),
        "contact_time": float((t_out - t_in) * material.dt),
        "steps_in_contact": int(inside.size),
        "v0": v0,
        "d": d,
    }
