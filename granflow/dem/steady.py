"""Steady-state detection from monitored global quantities (kinetic energy, wall height, ...)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SteadyStateDetector:
    """Judge a plateau of several monitored quantities in a moving time window.

    The flow is steady at time ``t`` when, for every monitored quantity, the means of the two
    halves of the window ``[t - window, t]`` differ by less than
    ``max(rtol |mean|, atol, 3 s sqrt(2/n))`` with ``s`` the standard deviation of the values
    in the window and ``n`` the samples per half (a difference of means within three of its
    standard errors, if samples were independent, is taken as noise).

    Parameters
    ----------
    window : float
        Length of the window in simulated time.
    tolerances : dict
        ``name -> (rtol, atol)`` for every monitored quantity.
    """

    window: float
    tolerances: dict
    times: list = field(default_factory=list)
    values: dict = field(default_factory=dict)

    def add(self, t: float, sample: dict) -> None:
        self.times.append(float(t))
        for name in self.tolerances:
            self.values.setdefault(name, []).append(float(sample[name]))

    def check(self) -> tuple[bool, dict]:
        """Return ``(steady, diagnostics)`` for the window ending at the latest sample."""
        t = np.asarray(self.times)
        if t.size < 4 or t[-1] - t[0] < self.window:
            return False, {"reason": "window not yet full"}
        sel = t >= t[-1] - self.window
        diag = {}
        steady = True
        for name, (rtol, atol) in self.tolerances.items():
            v = np.asarray(self.values[name])[sel]
            half = v.size // 2
            a, b = v[:half], v[-half:]
            diff = abs(b.mean() - a.mean())
            noise = 3.0 * v.std(ddof=1) * np.sqrt(2.0 / half) if half > 1 else np.inf
            tol = max(rtol * abs(v.mean()), atol, noise)
            diag[name] = {"mean": float(v.mean()), "half_difference": float(diff), "tolerance": float(tol)}
            steady &= bool(diff <= tol)
        return steady, diag

    def to_dict(self) -> dict:
        return {"window": self.window, "tolerances": self.tolerances, "times": self.times,
                "values": self.values}

    @classmethod
    def from_dict(cls, d: dict) -> "SteadyStateDetector":
        tol = {k: tuple(v) for k, v in d["tolerances"].items()}
        return cls(window=d["window"], tolerances=tol, times=list(d["times"]),
                   values={k: list(v) for k, v in d["values"].items()})
