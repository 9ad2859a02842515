"""Compare the Theta closures on planar runs: in-sample and leave-one-geometry-out (LOGO).

A candidate is a pair of functions, ``fit(profiles) -> model`` and
``theta(model, profile) -> Theta`` on the profile's planes (:data:`CANDIDATES`).  A prediction
is scored on every plane of a run with a finite DEM Theta and SE by the residual of ln Theta in
units of its standard error ``Theta_se / Theta``: the rms of that z-score, the fractions of
planes within 1 and 2 SE, and the plain rms of the ln Theta residual; on all planes of a
geometry and on its creeping planes alone (DEM Theta below :data:`CREEPING`), where the
held-out chute's closure errs most.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from granflow.closure.energy import fit_energy, solve_energy
from granflow.closure.fluidity import fit_fluidity, fluidity_theta
from granflow.closure.packing import LAWS, fit_packing, packing_residual
from granflow.closure.terms import Profile

#: Score names, in table order.
SCORES = ("planes", "rms_z", "within_1se", "within_2se", "rms_log")
#: Planes with a DEM Theta below this are the creeping ones (the held-out chute's creeping
#: zone has DEM Theta 4e-8 ... 5e-6).
CREEPING = 1e-5


def _energy(diffusion: bool, phi_law: str | None = None, objective: str = "balance"):
    def fit(profiles):
        law = fit_packing(profiles, phi_law) if phi_law else None
        return fit_energy(profiles, diffusion=diffusion, objective=objective), law

    def theta(model, p: Profile):
        closure, law = model
        if law is not None:
            p = dataclasses.replace(p, phi=law(I=p.I, Theta=p.Theta))
        return solve_energy(closure, p) / p.P
    return fit, theta


#: Candidate closures by name: ``(fit, theta)``.
CANDIDATES: dict[str, tuple[Callable, Callable]] = {
    "energy": _energy(True),
    "energy, profile fit": _energy(True, objective="profile"),
    "energy, phi(I)": _energy(True, "I"),
    "energy, local (k = 0)": _energy(False),
    "fluidity (NGF + ZK)": (fit_fluidity, fluidity_theta),
}


def theta_scores(theta, p: Profile) -> dict[str, float]:
    """Scores (module doc) of a predicted ``theta`` on the planes of ``p``."""
    return _summary(*_residuals(theta, p))


def _summary(r, zs) -> dict[str, float]:
    if r.size == 0:
        return dict.fromkeys(SCORES, np.nan) | {"planes": 0}
    return {"planes": int(r.size), "rms_z": float(np.sqrt(np.mean(zs**2))),
            "within_1se": float(np.mean(np.abs(zs) <= 1)),
            "within_2se": float(np.mean(np.abs(zs) <= 2)),
            "rms_log": float(np.sqrt(np.mean(r**2)))}


def _pooled(parts: Sequence[tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    return _summary(np.concatenate([a for a, _ in parts]), np.concatenate([b for _, b in parts]))


def _residuals(theta, p: Profile, planes=None):
    """ln Theta residuals and z-scores on the planes of ``p`` (those of the mask ``planes``)
    with a finite z-score."""
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.log(theta) - np.log(p.Theta)
        zs = r / (p.Theta_se / p.Theta)
    ok = np.isfinite(zs) & (True if planes is None else planes)
    return r[ok], zs[ok]


def geometries(profiles: Sequence[Profile]) -> list[str]:
    """The profiles' geometries in first-seen order."""
    return list(dict.fromkeys(p.geometry for p in profiles))


def evaluate(profiles: Sequence[Profile], candidates=None) -> list[dict]:
    """Score each candidate per run and per geometry, in-sample and LOGO.

    Parameters
    ----------
    profiles : sequence of Profile
        The planar runs (at least two geometries for LOGO).
    candidates : mapping, optional
        Name to ``(fit, theta)``; :data:`CANDIDATES` by default.

    Returns
    -------
    list of dict
        One record per (candidate, mode, geometry, run): keys ``candidate``, ``mode``
        (``"fit"``: trained on all runs; ``"logo"``: trained without the run's geometry),
        ``geometry``, ``run`` (``"all"`` for the geometry's pooled planes, ``"creeping"`` for
        its pooled planes with DEM Theta below :data:`CREEPING`, ``planes`` 0 where it has
        none) and :data:`SCORES`.
    """
    candidates = CANDIDATES if candidates is None else candidates
    geos = geometries(profiles)
    if len(geos) < 2:
        raise ValueError(f"leave-one-geometry-out needs two geometries or more, got {geos}")
    records = []
    for name, (fit, theta) in candidates.items():
        models = {"fit": dict.fromkeys(geos, fit(profiles))}
        models["logo"] = {g: fit([p for p in profiles if p.geometry != g]) for g in geos}
        for mode, by_geo in models.items():
            for g in geos:
                runs = [p for p in profiles if p.geometry == g]
                thetas = [theta(by_geo[g], p) for p in runs]
                parts = [_residuals(t, p) for t, p in zip(thetas, runs)]
                base = {"candidate": name, "mode": mode, "geometry": g}
                records += [base | {"run": p.name} | _summary(*part)
                            for p, part in zip(runs, parts)]
                records.append(base | {"run": "all"} | _pooled(parts))
                creeping = [_residuals(t, p, p.Theta < CREEPING) for t, p in zip(thetas, runs)]
                records.append(base | {"run": "creeping"} | _pooled(creeping))
    return records


def packing_scores(profiles: Sequence[Profile]) -> list[dict]:
    """Each phi law of :data:`~granflow.closure.packing.LAWS` per geometry, in-sample and LOGO:
    rms of ``phi_law - phi`` on the valid planes, absolute and in units of phi_se."""
    geos = geometries(profiles)
    out = []
    for name in LAWS:
        laws = {"fit": dict.fromkeys(geos, fit_packing(profiles, name))}
        laws["logo"] = {g: fit_packing([p for p in profiles if p.geometry != g], name)
                        for g in geos}
        for mode, by_geo in laws.items():
            for g in geos:
                runs = [p for p in profiles if p.geometry == g]
                e = np.concatenate([packing_residual(by_geo[g], p) for p in runs])
                se = np.concatenate([p.phi_se[p.valid] for p in runs])
                out.append({"law": name, "mode": mode, "geometry": g, "planes": int(e.size),
                            "rms": float(np.sqrt(np.mean(e**2))),
                            "rms_z": float(np.sqrt(np.mean((e / se) ** 2))),
                            "bias": float(np.mean(e))})
    return out
