"""Which per-particle columns a field request needs, and the instantaneous fields from the sums.

Plain arrays only.  Field groups a user can request:

* ``phi``: packing fraction (Eq. 6) and local mean diameter ``d_bar``; always computed, since the
  weight sum is the denominator of every other field;
* ``v``: velocity (Eq. 7);
* ``T``: temperature tensor (Eq. 8), computed in the same pass as
  ``T_ab = <v_a v_b> - <v_a><v_b>`` with the weights of Eq. 7; implies ``v``;
* ``sigma``: contact stress (Eq. 9, second term), kinetic stress ``-rho_s phi T`` and their sum;
  implies ``T``;
* ``sigma_a``: the antisymmetric part ``(sigma_ab - sigma_ba)/2`` of the contact stress, weighted
  as Eq. 9, from the particle torques (``stress_antisym_*``, a trajectory holds them only when its
  scene extracted ``torque``); not part of the default request.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granflow.coarse import kernels

AXES = ("x", "y", "z")
#: Symmetric-tensor components, in the trajectory's order (``stress_xx ... stress_yz``).
TENSOR = ("xx", "yy", "zz", "xy", "xz", "yz")
#: The default request; ``sigma_a`` is asked for by name.
GROUPS = ("phi", "v", "T", "sigma")
ALL_GROUPS = GROUPS + ("sigma_a",)
#: Components of the antisymmetric part, in the trajectory's order (``stress_antisym_*``).
ANTISYMMETRIC = ("xy", "xz", "yz")


@dataclass(frozen=True)
class FieldPlan:
    """The columns, pair products and output fields of a request.

    Parameters
    ----------
    velocity, temperature, stress, antisymmetric : bool
        Whether the ``v``, ``T``, ``sigma`` and ``sigma_a`` groups are computed.
    """

    velocity: bool
    temperature: bool
    stress: bool
    antisymmetric: bool = False

    @classmethod
    def from_request(cls, fields) -> FieldPlan:
        """Resolve a request such as ``("phi", "v")`` or ``"phi,v,T,sigma"`` with its implications.

        Raises
        ------
        ValueError
            For an unknown field group.
        """
        if isinstance(fields, str):
            fields = [f.strip() for f in fields.split(",") if f.strip()]
        unknown = sorted(set(fields) - set(ALL_GROUPS))
        if unknown:
            raise ValueError(f"unknown field(s) {unknown}; choose from {list(ALL_GROUPS)}")
        stress = "sigma" in fields
        temperature = stress or "T" in fields
        return cls(velocity=temperature or "v" in fields, temperature=temperature, stress=stress,
                   antisymmetric="sigma_a" in fields)

    @property
    def groups(self) -> tuple[str, ...]:
        return ("phi",) + (("v",) if self.velocity else ()) + (("T",) if self.temperature else ()) \
            + (("sigma",) if self.stress else ()) + (("sigma_a",) if self.antisymmetric else ())

    @property
    def columns(self) -> tuple[str, ...]:
        """Trajectory variables stacked as kernel columns, in order."""
        cols = tuple(f"v{a}" for a in AXES) if self.velocity else ()
        cols += tuple(f"stress_{c}" for c in TENSOR) if self.stress else ()
        return cols + (tuple(f"stress_antisym_{c}" for c in ANTISYMMETRIC)
                       if self.antisymmetric else ())

    @property
    def pairs(self) -> np.ndarray:
        """Velocity column pairs of the second moments (Eq. 8), in :data:`TENSOR` order."""
        if not self.temperature:
            return np.zeros((0, 2), dtype=np.int64)
        return np.array([(AXES.index(c[0]), AXES.index(c[1])) for c in TENSOR], dtype=np.int64)

    @property
    def outputs(self) -> tuple[str, ...]:
        """Names of the instantaneous fields, in the order of :meth:`finalize`'s last axis."""
        out = ["phi", "d_bar"]
        if self.velocity:
            out += [f"v_{a}" for a in AXES]
        if self.temperature:
            out += [f"T_{c}" for c in TENSOR]
        if self.stress:
            for part in ("sigma_c", "sigma_k", "sigma"):
                out += [f"{part}_{c}" for c in TENSOR]
        if self.antisymmetric:
            out += [f"sigma_a_{c}" for c in ANTISYMMETRIC]
        return tuple(out)

    @property
    def n_sums(self) -> int:
        return kernels.n_sums(len(self.columns), len(self.pairs))

    @property
    def layout(self) -> tuple[int, ...]:
        """Where each group starts in a grid point's kernel sums (weight, diameter, then
        :attr:`columns`, then the :attr:`pairs` products) and in :attr:`outputs`, by the slots
        of :mod:`granflow.coarse.kernels` (``V_SUM ... N_OUT``; -1 for a group not computed)."""
        sums = ("w", "wd") + self.columns + tuple(f"pair_{c}" for c in TENSOR[:len(self.pairs)])

        def start(names, first):
            return names.index(first) if first in names else -1

        slots = {
            kernels.V_SUM: start(sums, "vx"),
            kernels.STRESS_SUM: start(sums, "stress_xx"),
            kernels.ANTI_SUM: start(sums, f"stress_antisym_{ANTISYMMETRIC[0]}"),
            kernels.PAIR_SUM: start(sums, f"pair_{TENSOR[0]}"),
            kernels.V_OUT: start(self.outputs, "v_x"),
            kernels.T_OUT: start(self.outputs, "T_xx"),
            kernels.SIGMA_C_OUT: start(self.outputs, "sigma_c_xx"),
            kernels.SIGMA_K_OUT: start(self.outputs, "sigma_k_xx"),
            kernels.SIGMA_OUT: start(self.outputs, "sigma_xx"),
            kernels.ANTI_OUT: start(self.outputs, f"sigma_a_{ANTISYMMETRIC[0]}"),
            kernels.N_OUT: len(self.outputs),
        }
        return tuple(slots[k] for k in sorted(slots))

    def finalize(self, sums: np.ndarray, norm: float, rho_s: float,
                 out: np.ndarray | None = None) -> np.ndarray:
        """Instantaneous fields (Eqs. 6-9) from the kernel's weighted sums
        (:func:`granflow.coarse.kernels.finalize_fields`).

        Parameters
        ----------
        sums : ndarray, shape (n_sums, ...)
            Output of a deposit kernel for this plan.
        norm : float
            ``A`` of Eq. 6 (the box's horizontal area for planes, ``L_x`` for lines).
        rho_s : float
            Solid density of the kinetic stress ``-rho_s phi T``.
        out : ndarray, optional
            C-contiguous float64 array to write the result into.

        Returns
        -------
        ndarray, shape (len(outputs), ...)
            Where no particle touches a grid point, ``phi`` and the contact stress are 0 and the
            weighted means (``d_bar``, ``v``, ``T``, kinetic and total stress) are NaN.
        """
        if out is None:
            out = np.empty((len(self.outputs),) + sums.shape[1:])
        return kernels.finalize_fields(sums, self.pairs, self.layout, norm, rho_s, out)
