"""Normal stress differences and normal stress ratios of planar shear flows (Section 2.3.1, 2.4).

Axes: x the flow, y the vorticity, z the velocity-gradient direction.  With Eq. 14,
``N1 = 4 mu3 P`` and ``N2 = -(mu2 + 2 mu3) P``.
"""

from __future__ import annotations

import numpy as np


def normal_stress_differences(sigma_xx, sigma_yy, sigma_zz):
    """``N1 = sigma_xx - sigma_zz`` and ``N2 = sigma_zz - sigma_yy``, with their sum and difference.

    Returns
    -------
    N1, N2, N1_plus_N2, N1_minus_N2 : ndarray
        ``N1 + N2 = sigma_xx - sigma_yy`` and ``N1 - N2 = sigma_xx + sigma_yy - 2 sigma_zz``.
    """
    sxx, syy, szz = (np.asarray(a, dtype=float) for a in (sigma_xx, sigma_yy, sigma_zz))
    N1, N2 = sxx - szz, szz - syy
    return N1, N2, N1 + N2, N1 - N2


def normal_stress_ratios(sigma_xx, sigma_yy, sigma_zz):
    """``sigma_xx / sigma_zz`` and ``sigma_yy / sigma_zz`` (Figure 3)."""
    sxx, syy, szz = (np.asarray(a, dtype=float) for a in (sigma_xx, sigma_yy, sigma_zz))
    return sxx / szz, syy / szz
