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


def test_the_chute_closure_is_the_fit_that_wins_on_the_planar_logo(profiles):
    """CHUTE_OBJECTIVE's rule: the profile fit's LOGO rms ln Theta is lower in most geometries
    and on their mean (session 15: 4 of 5, mean 0.199 against 0.216 for the balance fit)."""
    from granflow.closure.energy import CHUTE_OBJECTIVE
    from granflow.closure.scoring import CANDIDATES, evaluate

    names = {"balance": "energy", "profile": "energy, profile fit"}
    rec = evaluate(profiles, {n: CANDIDATES[n] for n in names.values()})
    logo = {n: {r["geometry"]: r["rms_log"] for r in rec
                if r["candidate"] == n and r["mode"] == "logo" and r["run"] == "all"}
            for n in names.values()}
    chute = names.pop(CHUTE_OBJECTIVE)
    (other,) = names.values()
    wins = sum(logo[chute][g] < logo[other][g] for g in logo[chute])
    assert wins > len(logo[chute]) / 2
    assert np.mean(list(logo[chute].values())) < np.mean(list(logo[other].values()))
