"""A SYNTHETIC chute-like input Dataset, standing in for the coarse-grained DEM chute fields.

No DEM chute run exists yet; this generator gives fields with the names, dims ``(y, z)`` and rough
magnitudes of ``docs/DATA_MODEL.md`` section 2 on the paper's 97 x 97 averaging grid
(y from -12 d to 12 d, z from 3 d to 27 d, step 0.25 d; Section 3.1), so the solver runs end to
end.  It is not DEM data and is labelled ``synthetic`` in its attributes.

- Convex surface ``H(y) = H0 + dH cos(pi y / 10)`` (even about y = 0 and about y = +-10, the
  mirror lines of the paper's periodic chute), packing fraction ``phi = phi0 (1 - tanh((z - H)/w))/2``
  above the frozen base.
- Stress: the weight of the column above, ``sigma_zz = -cos(theta) int_z^inf phi``,
  ``sigma_xz = sin(theta) int_z^inf phi``, normal stress differences of the second-order model's
  sign (``sigma_xx = 1.1 sigma_zz``, ``sigma_yy = 0.9 sigma_zz``, so ``P = -sigma_zz``) and a weak
  ``sigma_yz = 0.02 P sin(pi y / 10)``.
- ``Theta`` decays exponentially with depth below the surface (the non-local creeping zone).
- ``v_x``: a creeping-plus-flowing profile, odd about y = +-10; ``(v_y, v_z)``: one vortex per
  half chute, from a streamfunction.  They only serve the DEM-vs-solver metrics.
- ``noise``: relative amplitude of seeded multiplicative noise ("realistic DEM noise").
"""

from __future__ import annotations

import numpy as np
import xarray as xr

Z_LOWEST_MOBILE = 3.49  # mean height of the lowest mobile particles (frozen base below z = 3 d)


def synthetic_chute(angle_tan: float = 0.60, y=None, z=None, H0: float = 24.0, dH: float = 0.8,
                    width: float = 1.5, phi0: float = 0.58, theta_top: float = 3e-2,
                    decay: float = 2.5, noise: float = 0.0, seed: int = 0) -> xr.Dataset:
    """Synthetic chute-like coarse-grained fields on ``(y, z)`` (module docstring).

    Parameters
    ----------
    angle_tan : float
        tan(theta).
    y, z : array_like, optional
        Grid (default the paper's 97 x 97 points).
    H0, dH, width : float
        Surface height at the side lines, bulge amplitude, surface width (units of d).
    phi0, theta_top, decay : float
        Bulk packing fraction, Theta at the surface, its e-folding depth (d).
    noise : float
        Relative noise amplitude (0 for smooth fields).
    seed : int
        Seed of the noise.
    """
    y = np.arange(-12.0, 12.0 + 1e-9, 0.25) if y is None else np.asarray(y, float)
    z = np.arange(3.0, 27.0 + 1e-9, 0.25) if z is None else np.asarray(z, float)
    Y, Z = np.meshgrid(y, z, indexing="ij")
    c = 1.0 / np.hypot(1.0, angle_tan)
    s = angle_tan * c
    H = H0 + dH * (1.0 + np.cos(np.pi * Y / 10.0)) / 2.0
    phi = phi0 * 0.5 * (1.0 - np.tanh((Z - H) / width))
    # int_z^inf phi dz' in closed form: phi0 w/2 [ln(2 cosh x) - x] evaluated at x = (z - H)/w
    x = (Z - H) / width
    column = phi0 * width * 0.5 * (np.logaddexp(x, -x) - x)
    szz = -c * column
    sxz = s * column
    syz = -0.02 * szz * np.sin(np.pi * Y / 10.0)
    theta = theta_top * np.exp(-np.clip(H - Z, 0.0, None) / decay) + 1e-7
    side = np.cos(np.pi * Y / 20.0)  # +1 at y = 0, 0 at y = +-10, odd about +-10
    depth = np.clip(Z - Z_LOWEST_MOBILE, 0.0, None)
    vx = 2.5 * angle_tan / 0.6 * side * np.expm1(depth / 4.0) / np.expm1((H0 + dH - Z_LOWEST_MOBILE) / 4.0)
    vx = vx * (phi > 0.05)
    psi = 0.03 * np.sin(np.pi * Y / 10.0) * np.sin(np.pi * np.clip((Z - 12.0) / (H - 12.0), 0, 1)) ** 2
    vy = np.gradient(psi, z, axis=1) / np.maximum(phi, 0.05)
    vz = -np.gradient(psi, y, axis=0) / np.maximum(phi, 0.05)
    fields = {"phi": phi, "Theta": theta, "sigma_xx": 1.1 * szz, "sigma_yy": 0.9 * szz, "sigma_zz": szz,
              "sigma_xy": np.zeros_like(szz), "sigma_xz": sxz, "sigma_yz": syz, "P": -szz,
              "v_x": vx, "v_y": vy, "v_z": vz}
    if noise > 0:
        rng = np.random.default_rng(seed)
        for name, a in fields.items():
            typical = np.max(np.abs(a)) if name.startswith(("sigma", "v_")) else 0.0
            fields[name] = a * (1.0 + noise * rng.standard_normal(a.shape)) + \
                0.1 * noise * typical * rng.standard_normal(a.shape)
        fields["Theta"] = np.abs(fields["Theta"])
    units = {"phi": "1", "Theta": "1", "P": "1"}
    ds = xr.Dataset({k: (("y", "z"), v) for k, v in fields.items()},
                    coords={"y": ("y", y, {"units": "1", "long_name": "cross-slope position"}),
                            "z": ("z", z, {"units": "1", "long_name": "height above the base"})})
    for k in ds.data_vars:
        ds[k].attrs["units"] = units.get(k, "1")
        ds[k].attrs["comment"] = "SYNTHETIC field; reduced units (d, rho_s, G = 1)"
    ds.attrs.update(title="SYNTHETIC chute-like fields (not DEM data)", source="synthetic",
                    angle_tan=float(angle_tan), noise=float(noise), seed=int(seed),
                    z_lowest_mobile=Z_LOWEST_MOBILE)
    return ds
