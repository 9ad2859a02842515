"""The chute's zone gravity: fix gravity on dynamic zone groups gives, to the last bit, the forces
of the atom-style variable formulation, also while particles cross the zone edges.

Each formulation runs in its own ``lmp`` process: several LAMMPS instances run one after the
other in one process do not repeat each other's granular trajectories bit for bit (seen with this
wheel; separate processes do).
"""

import os
import subprocess

import numpy as np
import pytest

from granflow._lammps import lmp_executable, load_libmpi, new_lammps
from granflow.scenes import make_scene

pytestmark = pytest.mark.lammps

STEPS = 1000


def _configuration(scene, path):
    """A restart of 600 spheres over both zones, those below z = 2 frozen as the base, the others
    with random velocities of a few d per unit time (many cross y = +-w during the run)."""
    lmp = new_lammps()
    try:
        for line in [*scene.commands_box(0.0, 12.0, ylo=scene.ylo),
                     *scene.commands_insert(600, 0.6, 11.4, ylo=scene.ylo),
                     *scene.commands_settings(),
                     "velocity all create 10.0 4321 dist gaussian",
                     "region low block INF INF INF INF INF 2.0 units box",
                     "set region low type 2", "group low region low",
                     "velocity low set 0.0 0.0 0.0 units box",
                     f"write_restart {path}"]:
            lmp.command(line)
    finally:
        lmp.close()


def _run(scene, restart, gravity, tmp):
    """Forces at the start, then positions, velocities and forces after ``STEPS`` (each as
    ``{column: array by atom id}``), with the flow phase's gravity lines replaced by
    ``gravity``; in a fresh ``lmp`` process."""
    flow = scene.commands_flow()
    ours = scene.commands_gravity()
    at = flow.index(ours[0])
    flow[at:at + len(ours)] = gravity
    dump = "write_dump all custom {} id type mass x y z vx vy vz fx fy fz modify format float %.17g"
    tmp.mkdir()
    lines = [f"read_restart {restart}", *scene.commands_settings(), *flow, "run 0",
             dump.format(tmp / "start.txt"), f"run {STEPS}", dump.format(tmp / "end.txt")]
    (tmp / "in.lmp").write_text("\n".join(lines) + "\n")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    libmpi = load_libmpi()
    if libmpi is not None:
        env["LD_LIBRARY_PATH"] = f"{libmpi.parent}:{env.get('LD_LIBRARY_PATH', '')}"
    subprocess.run([lmp_executable(), "-in", "in.lmp", "-log", "none", "-screen", "none",
                    "-nocite"], cwd=tmp, env=env, check=True)
    out = []
    for name in ("start.txt", "end.txt"):
        cols = (tmp / name).read_text().splitlines()[8].split()[2:]
        data = np.loadtxt(tmp / name, skiprows=9)
        data = data[np.argsort(data[:, 0])]
        out.append(dict(zip(cols, data.T)))
    return out


def test_zone_gravity_groups_give_the_variable_formulations_forces_bit_for_bit(tmp_path):
    scene = make_scene("inclined_chute", "tiny")
    restart = tmp_path / "config.restart"
    _configuration(scene, restart)
    ref_start, ref_end = _run(scene, restart, scene.commands_gravity_variable(), tmp_path / "r")
    our_start, our_end = _run(scene, restart, scene.commands_gravity(), tmp_path / "o")
    for col in ("fx", "fy", "fz"):
        np.testing.assert_array_equal(our_start[col], ref_start[col], err_msg=col)
    for col in ("x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz"):
        np.testing.assert_array_equal(our_end[col], ref_end[col], err_msg=col)
    # the reference is the scene's definition: the forces less the contact forces alone are
    # m G (+-sin, 0, -cos) by zone on the mobile particles and nothing on the base
    contact, _ = _run(scene, restart, [], tmp_path / "c")
    w, mobile = scene.zone_half_width, ref_start["type"] == 1
    sign = np.where(np.abs(ref_start["y"]) < w, 1.0, -1.0)
    g = scene.G * ref_start["mass"]
    expected = {"fx": sign * g * np.sin(scene.theta), "fy": 0.0 * g,
                "fz": -g * np.cos(scene.theta)}
    for col, value in expected.items():
        gravity = ref_start[col] - contact[col]
        np.testing.assert_allclose(gravity[mobile], value[mobile], rtol=0, atol=1e-9)
        assert np.all(gravity[~mobile] == 0.0)
    assert (~mobile).sum() > 20
    assert (sign[mobile] > 0).sum() > 100 and (sign[mobile] < 0).sum() > 100
    # and particles changed zone during the run
    crossed = (np.abs(ref_start["y"]) < w) != (np.abs(ref_end["y"]) < w)
    assert crossed[mobile].sum() >= 10, crossed.sum()
