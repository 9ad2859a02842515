"""The stiffness number a run reached, from particle stresses placed by hand."""

import math

import numpy as np
import pytest

from granflow.dem.measure import bottom_pressure, stiffness_number_reached
from granflow.scenes import make_scene
from tests.datasets import hand_trajectory

CHUTE_BOX = {"xlo": 0.0, "xhi": 2.0, "ylo": -1.0, "yhi": 1.0, "zlo": 0.0, "zhi": 10.0}


def two_spheres(stress_zz: float):
    """A frozen sphere at z = 0.5 and a mobile one 1 d above it, with ``stress_zz`` (a per-particle
    stress times volume, LAMMPS's convention) on the mobile one."""
    ds = hand_trajectory([[1.0, 0.0, 0.5], [1.0, 0.0, 1.5]], [0.5, 0.5], np.zeros((2, 3)),
                         box=CHUTE_BOX, stress=[[0.0] * 6, [0.0, 0.0, stress_zz, 0.0, 0.0, 0.0]],
                         scene="inclined_chute")
    ds["kind"][0] = 1
    return ds.assign_attrs(Lx=2.0, Ly=2.0)


def test_stiffness_number_from_the_bottom_pressure_by_hand():
    scene = make_scene("inclined_chute", "tiny")
    volume = 4.0 / 3.0 * math.pi * 0.5**3
    # P = -tr(sigma)/3 summed over the 2 d slab above the base's top, per unit volume
    ds = two_spheres(-3.0 / volume)
    p = 1.0 / (2.0 * 2.0 * 2.0)
    assert bottom_pressure(ds) == pytest.approx(p, rel=1e-12)
    k_n = scene.resolved_material.k_n
    assert stiffness_number_reached(ds, scene) == pytest.approx(k_n / p, rel=1e-12)


def test_a_packing_without_pressure_is_infinitely_stiff_not_a_crash():
    """A run cut short while its spheres still fall (the paper-scale smoke run) has no contact
    stress: the ratio k_n / (P d) is infinite, where it divided by zero before."""
    assert stiffness_number_reached(two_spheres(0.0), make_scene("inclined_chute", "tiny")) == math.inf
