"""The Theta closures on the catalog's real planar runs (issue #18): the finding that the
report rests on, as a check that later data can overturn.  Skips without planar runs."""

import numpy as np
import pytest

from granflow.catalog.views import planar_fields
from granflow.closure import fit_energy, planar_profile, solve_energy

INHOMOGENEOUS = ("shear_gravity", "vertical_chute", "tilted_chute", "concave")


@pytest.fixture(scope="module")
def profiles():
    found = [planar_profile(n, ds.load()) for n, ds in planar_fields().items()]
    if len({p.geometry for p in found}) < 2:
        pytest.skip("needs planar runs of two geometries")
    return found


def _rms_log(closure, profiles, geometry):
    r = [np.log(solve_energy(closure, p) / p.T) for p in profiles if p.geometry == geometry]
    r = np.concatenate(r)
    return float(np.sqrt(np.mean(r[np.isfinite(r)] ** 2)))


def test_the_flux_term_beats_the_local_balance_in_every_inhomogeneous_geometry(profiles):
    """With the flux, rms ln Theta 0.09-0.29 in these geometries; without it 0.63-1.56 (the
    local closure also fails outright where the measured work is not positive)."""
    with_flux, local = fit_energy(profiles), fit_energy(profiles, diffusion=False)
    for geometry in INHOMOGENEOUS:
        if any(p.geometry == geometry for p in profiles):
            assert (2 * _rms_log(with_flux, profiles, geometry)
                    < _rms_log(local, profiles, geometry)), geometry
