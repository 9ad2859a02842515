"""Component-wise kernel of the Eq. 5 stress for the solver's inner loop.

:func:`granflow.rheology.model.second_order_stress` works on ``(..., 3, 3)`` stacks through
``einsum`` and ``@`` and builds 3 x 3 temporaries; the solver evaluates the stress on every face
about a hundred times per Newton Jacobian, on fields whose x-derivatives vanish.  This kernel works
on component arrays (components first, zeros passed as scalars), which is several times faster
on the solver's grids; ``tests/test_solver_kernel.py`` checks it against ``second_order_stress``.

The stress is written as ``sigma = -P 1 + c1 D' - c2 (D^2)' - c3 (D W - W D)`` (Eq. 5 with
``c1 = 2 mu1 P / gdot``, ``c2 = 4 mu2 P / gdot^2``, ``c3 = 4 mu3 P / gdot^2``), so constant
``c_k`` give the classical second-order fluid.
"""

from __future__ import annotations

import numpy as np

#: Order of the six independent components of a symmetric tensor.
SYM = ("xx", "yy", "zz", "xy", "xz", "yz")
_IDX = {"x": 0, "y": 1, "z": 2}


def strain_parts(L, gdot_reg: float = 0.0):
    """Strain rate, its deviator, spin and shear rate from velocity-gradient components.

    Parameters
    ----------
    L : sequence of 3 sequences of 3 arrays or scalars
        ``L[i][j] = dv_i/dx_j``; scalars (e.g. ``0.0``) broadcast.
    gdot_reg : float
        ``gdot = sqrt(2 D':D' + gdot_reg^2)`` as in :func:`granflow.rheology.strain_rate_parts`.

    Returns
    -------
    D, Dp, W : list of 3 lists of arrays
        Strain rate ``(L + L^T)/2``, its deviator ``D'`` and the spin ``(L - L^T)/2``.
    gdot : ndarray
    """
    tr = (L[0][0] + L[1][1] + L[2][2]) / 3.0
    D = [[0.5 * (L[i][j] + L[j][i]) for j in range(3)] for i in range(3)]
    Dp = [[D[i][j] - (tr if i == j else 0.0) for j in range(3)] for i in range(3)]
    W = [[0.5 * (L[i][j] - L[j][i]) for j in range(3)] for i in range(3)]
    dd = sum(Dp[i][j] * Dp[i][j] for i in range(3) for j in range(3))
    gdot = np.sqrt(2.0 * dd + gdot_reg**2)
    return D, Dp, W, gdot


def deviatoric_stress(D, Dp, W, c1, c2, c3) -> dict:
    """``sigma + P 1 = c1 D' - c2 (D^2)' - c3 (D W - W D)`` (Eq. 5), symmetric components.

    ``D`` is the full strain rate (the flow is not isochoric, so ``(D^2)'`` needs it), ``Dp`` its
    deviator; ``c2`` or ``c3`` may be the scalar 0, which skips the term.

    Returns
    -------
    dict
        Component name (``"xx"``, ..., ``"yz"``) to array.
    """
    out = {}
    d2 = {}
    for name in SYM:
        i, j = _IDX[name[0]], _IDX[name[1]]
        d2[name] = sum(D[i][k] * D[k][j] for k in range(3))
    tr2 = (d2["xx"] + d2["yy"] + d2["zz"]) / 3.0
    for name in SYM:
        i, j = _IDX[name[0]], _IDX[name[1]]
        s = c1 * Dp[i][j]
        if not _is_zero(c2):
            s = s - c2 * (d2[name] - (tr2 if i == j else 0.0))
        if not _is_zero(c3):
            corot = sum(D[i][k] * W[k][j] - W[i][k] * D[k][j] for k in range(3))
            s = s - c3 * corot
        out[name] = s
    return out


def _is_zero(c) -> bool:
    return np.isscalar(c) and c == 0.0
