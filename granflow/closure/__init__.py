"""Closures that predict Theta (and phi) from the flow, fitted on planar runs (issue #18).

:func:`planar_profile` turns a planar run into the measured terms; candidates:
:func:`fit_energy` / :func:`solve_energy` (a fluctuation-energy balance, with or without a
flux), :func:`fit_fluidity` / :func:`fluidity_theta` (non-local granular fluidity with Zhang &
Kamrin's link to the velocity fluctuation); :func:`fit_packing` gives phi(I[, Theta]);
:func:`evaluate` and :func:`packing_scores` score them in-sample and leave-one-geometry-out;
:func:`wall_samples` / :func:`fit_wall` give a Theta condition at a rough wall (a
:class:`WallLaw`), :func:`wall_scores` scores it likewise.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.closure.energy": ("EnergyClosure", "fit_energy", "local_temperature",
                                "solve_energy"),
    "granflow.closure.scoring": ("CANDIDATES", "evaluate", "packing_scores", "theta_scores"),
    "granflow.closure.fluidity": ("FluidityClosure", "fit_fluidity", "fluidity_theta",
                                  "solve_fluidity"),
    "granflow.closure.packing": ("LAWS", "PackingLaw", "fit_packing"),
    "granflow.closure.terms": ("Profile", "flux_divergence", "planar_profile"),
    "granflow.closure.wall": ("WallLaw", "WallSample", "fit_wall", "wall_samples", "wall_scores"),
}

if TYPE_CHECKING:
    from granflow.closure.energy import EnergyClosure, fit_energy, local_temperature, solve_energy
    from granflow.closure.fluidity import (
        FluidityClosure,
        fit_fluidity,
        fluidity_theta,
        solve_fluidity,
    )
    from granflow.closure.packing import LAWS, PackingLaw, fit_packing
    from granflow.closure.scoring import CANDIDATES, evaluate, packing_scores, theta_scores
    from granflow.closure.terms import Profile, flux_divergence, planar_profile
    from granflow.closure.wall import WallLaw, WallSample, fit_wall, wall_samples, wall_scores

__all__ = [
    "CANDIDATES", "LAWS", "EnergyClosure", "FluidityClosure", "PackingLaw", "Profile",
    "WallLaw", "WallSample", "evaluate", "fit_energy", "fit_fluidity", "fit_packing",
    "fit_wall", "fluidity_theta", "flux_divergence", "local_temperature", "packing_scores",
    "planar_profile", "solve_energy", "solve_fluidity", "theta_scores", "wall_samples",
    "wall_scores",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
