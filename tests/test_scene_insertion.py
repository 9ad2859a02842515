"""Placing the spheres before settling: the lattice insertion of the paper-scale scenes gives
exactly the scene's particle count, inside the insertion region, with no two centres closer than
the largest diameter (checked with scipy's periodic k-d tree on LAMMPS's own positions)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from granflow._lammps import lammps_module
from granflow.scenes import make_scene
from granflow.scenes.base import insertion_lattice


def inserted_positions(scene) -> tuple[np.ndarray, dict]:
    b = scene.build_geometry()
    lmp = lammps_module().lammps(cmdargs=["-log", "none", "-screen", "none"])
    try:
        for line in [*scene.commands_box(0.0, b["z_ins"] + 2.0, ylo=scene.ylo),
                     *scene.commands_insert(b["n"], 0.6, b["z_ins"], ylo=scene.ylo)]:
            lmp.command(line)
        x = np.array(lmp.numpy.extract_atom("x")[: lmp.get_natoms()], dtype=float)
    finally:
        lmp.close()
    return x, b


@pytest.mark.parametrize("name", ["inclined_chute", "simple_shear"])
def test_lattice_insertion_places_every_sphere_without_overlap(name):
    scene = make_scene(name, "paper")
    assert scene.insertion == "lattice"
    x, b = inserted_positions(scene)
    assert len(x) == b["n"] == scene.n_particles()
    y = x[:, 1] - scene.ylo
    assert np.all((x[:, 0] >= 0) & (x[:, 0] <= scene.Lx) & (y >= 0) & (y <= scene.Ly))
    assert np.all((x[:, 2] >= 0.6) & (x[:, 2] <= b["z_ins"]))
    tree = cKDTree(np.c_[x[:, 0] % scene.Lx, y % scene.Ly, x[:, 2]],
                   boxsize=[scene.Lx, scene.Ly, 1e9])
    nearest = tree.query(tree.data, k=2)[0][:, 1]
    assert nearest.min() >= scene.material.d_max
    # a random subset: the points are not all of the lattice's, and the seed changes them
    lat = insertion_lattice(b["n"], scene.Lx, scene.Ly, b["z_ins"] - 0.6, scene.material.d_max)
    assert np.prod(lat["counts"]) > b["n"]
    other, _ = inserted_positions(make_scene(name, "paper", seed=scene.seed + 1))
    assert not np.array_equal(np.sort(x[:, 2]), np.sort(other[:, 2]))
