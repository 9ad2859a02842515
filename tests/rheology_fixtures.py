"""Synthetic planar field Datasets for the rheology and calibration tests.

Each synthetic run is a steady planar shear profile ``v_x(z)`` whose stresses are built with Eq. 5
from planted parameter functions, so every calibration step has a known answer.  I and Theta vary
independently between runs (a run's Theta sits on its own curve of I), which is what lets the
exponent p be told apart from the shape of f.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.rheology.model import second_order_stress
from granflow.rheology.parameters import ParameterFunctions, PowerSum

#: Planted parameter functions: the paper's exponents, round coefficients, p1 != p2.
PLANTED = ParameterFunctions(
    f1=PowerSum((0.15, 0.12, 0.3, -0.05), (0.21, 0.4, 0.8, 1.6)),
    f2=PowerSum((0.1, 0.2, -0.04), (0.29, 1.2, 2.0)),
    f3=PowerSum((-0.05,), (1.0,)),
    p1=0.17, p2=0.15, name="synthetic_planted",
)

#: Geometry and (log10 I range, Theta prefactor) of the synthetic runs.
RUN_LAYOUT = (
    ("simple_shear", (-3.8, -0.5), 1.0),
    ("shear_gravity", (-4.0, -1.0), 3.0),
    ("vertical_chute", (-3.7, -1.5), 0.3),
    ("tilted_chute", (-3.9, -1.2), 6.0),
    ("concave", (-3.6, -0.8), 0.1),
)


def synthetic_run(geometry: str, log_I: tuple, theta_scale: float, params=PLANTED, n_z: int = 60,
                  noise: float = 0.0, rng=None, P0: float = 2.0) -> xr.Dataset:
    """A synthetic planar run (docs/DATA_MODEL.md section 2) built from ``params`` with Eq. 5.

    ``I`` is log-spaced over ``log_I`` along z; ``Theta = theta_scale I^0.8`` (the near-linear rise of
    Theta with I); relative Gaussian noise of size ``noise`` is added to the stresses.  Cut masks as
    :func:`granflow.coarse.time_average` writes them (``mask_*`` true = cut, ``valid`` true = keep):
    the lowest and highest three points are near a wall, no point fails the shear cut.
    """
    z = np.linspace(0.5, 0.5 * n_z, n_z)
    I = np.logspace(*log_I, n_z)
    P = P0 + 0.05 * z
    theta = theta_scale * I**0.8
    gdot = I * np.sqrt(P)
    L = np.zeros((n_z, 3, 3))
    L[:, 0, 2] = gdot
    mu1, mu2, mu3 = params.mu(I, theta)
    sigma = second_order_stress(L, P, mu1, mu2, mu3)
    if noise:
        sigma = sigma * (1.0 + noise * rng.standard_normal(sigma.shape))
        sigma = 0.5 * (sigma + np.swapaxes(sigma, -1, -2))
    P_meas = -np.trace(sigma, axis1=-2, axis2=-1) / 3.0
    comp = {c: sigma[:, "xyz".index(c[0]), "xyz".index(c[1])] for c in
            ("xx", "yy", "zz", "xy", "xz", "yz")}
    dtheta = 0.5 * theta  # Theta_xx - Theta_yy
    near_wall = np.ones(n_z, bool)
    near_wall[3:-3] = False
    data = {f"sigma_{c}": ("z", v) for c, v in comp.items()}
    data.update(
        P=("z", P_meas), I=("z", I), Theta=("z", theta), gdot=("z", gdot), L_xz=("z", gdot),
        d_bar=("z", np.ones(n_z)), Theta_xx=("z", theta + dtheta / 2),
        Theta_yy=("z", theta - dtheta / 2), Theta_zz=("z", theta + 0.1 * theta),
        mask_shear=("z", np.zeros(n_z, bool)), mask_wall=("z", near_wall), valid=("z", ~near_wall),
    )
    return xr.Dataset(data, coords={"z": z}, attrs={"scene": geometry})


def synthetic_runs(params=PLANTED, copies: int = 2, noise: float = 0.0, seed: int = 0,
                   n_z: int = 60) -> dict[str, xr.Dataset]:
    """Runs of every geometry of :data:`RUN_LAYOUT`, ``copies`` of each with shifted Theta."""
    rng = np.random.default_rng(seed)
    runs = {}
    for geometry, log_I, scale in RUN_LAYOUT:
        for c in range(copies):
            runs[f"synthetic_{geometry}_{c}"] = synthetic_run(
                geometry, log_I, scale * 1.7**c, params, n_z=n_z, noise=noise, rng=rng)
    return runs
