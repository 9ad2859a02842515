"""Convergence records and the error raised instead of returning a garbage field."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Residual rows by field; the fifth is the free surface's (kinematic condition and mass).
FIELDS = ("x-momentum", "y-momentum", "z-momentum", "mass", "surface")


class SolverDivergence(RuntimeError):
    """A solve that cannot reach its tolerance; ``info`` says which residual, where and when."""

    #: Exit status of the ``granflow`` command that ends with this error (bad input gives 2).
    exit_status = 3

    def __init__(self, message: str, info: dict):
        super().__init__(message)
        self.info = info


def worst(r_scaled: np.ndarray, grid) -> dict:
    """Where the scaled residual (4 or 5, ny, nz) is largest (NaN counts as largest)."""
    a = np.where(np.isfinite(r_scaled), np.abs(r_scaled), np.inf)
    f, j, k = np.unravel_index(int(np.argmax(a)), a.shape)
    return {"residual": FIELDS[f], "y": float(grid.y[j]), "z": float(grid.z[k]),
            "value": float(r_scaled[f, j, k])}


@dataclass
class History:
    """Residual history of a solve: one row per iteration (Newton) or check (projection)."""

    rows: list = field(default_factory=list)

    def add(self, **row):
        self.rows.append({k: float(v) for k, v in row.items()})

    def column(self, name: str) -> np.ndarray:
        return np.array([r.get(name, np.nan) for r in self.rows])

    def __len__(self):
        return len(self.rows)
