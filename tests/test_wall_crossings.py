"""The top wall's crossings of the periodic box: LAMMPS's own image flags are what limits them
(a ``fix rigid`` body that wraps once more than 511 times loses its atoms), and the planar scenes
refuse a run that could cross that often."""

import pytest

from granflow._lammps import lammps_module
from granflow.scenes import SceneError, make_scene
from granflow.scenes.planar import MAX_WALL_CROSSINGS


def crossings_survived(n_crossings: int) -> bool:
    """Move a two-atom rigid body at speed 100 through a periodic box of length 2 for
    ``n_crossings`` crossings of its leading atom; False when LAMMPS loses atoms."""
    lmp = lammps_module().lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        for line in ["units lj", "atom_style sphere", "boundary p p f",
                     "region box block 0 2 0 2 0 2", "create_box 1 box",
                     "create_atoms 1 single 1.95 1.0 1.0", "create_atoms 1 single 1.45 1.0 1.0",
                     "set group all diameter 0.4", "pair_style zero 0.5", "pair_coeff * *",
                     "fix body all rigid single force * off off off torque * off off off",
                     "velocity all set 100.0 0.0 0.0 units box", "timestep 0.001",
                     "thermo_style custom step atoms",
                     "compute_modify thermo_temp extra/dof 0", "thermo_modify lost error", "neighbor 0.1 bin", "neigh_modify every 1"]:
            lmp.command(line)
        # the leading atom starts 0.05 inside x = 2 and crosses every 2 / 100 time units
        lmp.command(f"run {int(round((n_crossings - 0.5) * 20))}")
        return True
    except Exception as exc:  # LAMMPS raises a plain Exception
        if "Lost atoms" not in str(exc):
            raise
        return False
    finally:
        lmp.close()


def test_a_rigid_wall_survives_511_crossings_and_not_512():
    assert crossings_survived(MAX_WALL_CROSSINGS)
    assert not crossings_survived(MAX_WALL_CROSSINGS + 1)


def test_a_run_whose_wall_could_cross_too_often_is_refused():
    long_fast = dict(V_wall=4.0, steady_window=100.0, frame_dt=7.5, n_frames=260)
    with pytest.raises(SceneError, match=r"V_wall = 4 .* up to 944 times .* at most 511"):
        make_scene("shear_gravity", "quick", **long_fast)
    ok = make_scene("shear_gravity", "quick", **{**long_fast, "n_frames": 150,
                                                 "t_steady_max": 140.0})
    assert ok.wall_crossings_max() == pytest.approx(510.0)
