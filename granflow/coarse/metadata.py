"""CF metadata of the coarse-grained fields (``docs/DATA_MODEL.md`` section 2).

Everything is in reduced units (``granflow/material.py``): ``units`` is ``"1"`` and ``comment``
says what a quantity is scaled by.
"""

from __future__ import annotations

import re

_TIME = "reduced time unit sqrt(d/G) with gravity, d sqrt(rho_s/P_wall) without"
_STRESS = ("reduced: stress in units of rho_s G d (gravity scenes) or P_wall (no gravity); "
           "negative in compression")
_VEL = f"reduced: velocity in d per {_TIME}"

#: long_name template and comment of each base name ({c} is the component).
_BASE = {
    "v": ("velocity, {c} component (Eq. 7)", _VEL),
    "T": ("granular temperature tensor, {c} component (Eq. 8)",
          f"reduced: velocity squared ({_VEL})"),
    "sigma_c": ("contact stress, {c} component (Eq. 9)", _STRESS),
    "sigma_k": ("kinetic stress -rho_s phi T, {c} component (Eq. 9)", _STRESS),
    "sigma": ("total stress, {c} component (Eq. 9)", _STRESS),
    "sigma_a": ("antisymmetric part (sigma_ab - sigma_ba)/2 of the contact stress, {c} "
                "component, from the particle torques (weighted as Eq. 9)", _STRESS),
    "Theta": ("reduced granular temperature tensor rho_s T_{c} / P", "dimensionless"),
    "L": ("velocity gradient dv_i/dx_j, {c} component", f"reduced: 1 per {_TIME}"),
}
_SCALAR = {
    "phi": ("packing fraction (Eq. 6)", "dimensionless"),
    "d_bar": ("local mean particle diameter", "reduced: length in units of the mean diameter d"),
    "P": ("pressure -tr(sigma)/3", _STRESS),
    "T": ("granular temperature (T_yy + T_zz)/2", f"reduced: velocity squared ({_VEL})"),
    "Theta": ("reduced granular temperature rho_s T / P", "dimensionless"),
    "gdot": ("shear rate sqrt(2 D':D') of the averaged velocity field", f"reduced: 1 per {_TIME}"),
    "I": ("inertial number gdot d_bar / sqrt(P / rho_s)", "dimensionless"),
    "wall_surface_bottom": ("highest point z_i + r_i of the bottom wall or frozen base particles",
                            "reduced: length in units of d"),
    "wall_surface_top": ("lowest point z_i - r_i of the top wall particles",
                         "reduced: length in units of d"),
    "mask_shear": ("cut: total local shear gdot * averaging_time below min_shear (time_averaging "
                   "attribute; Section 2.2.1)",
                   "true = cut"),
    "mask_wall": ("cut: within wall_distance of a wall surface (time_averaging attribute; "
                  "Section 2.2.1)", "true = cut"),
    "valid": ("kept by the cuts of Section 2.2.1 and reached by particles", "true = keep"),
    "y": ("transverse coordinate of the coarse-graining lines", "reduced: length in units of d"),
    "z": ("height of the coarse-graining planes or lines", "reduced: length in units of d"),
    "sim_time": ("simulated time of the frame", f"reduced: {_TIME}"),
    "frame": ("frame index", "dimensionless"),
}
_COMPONENT = re.compile(r"^(.*)_([xyz]{1,2})$")


def describe(name: str) -> dict:
    """``long_name``, ``units`` and ``comment`` of a field name, standard errors included.

    Raises
    ------
    KeyError
        For a name granflow does not define.
    """
    if name.endswith("_se_resolved"):
        base = describe(name[:-len("_se_resolved")])["long_name"]
        return {"long_name": f"whether the standard error of the time average of the {base} "
                             "resolves its correlation time", "units": "1",
                "comment": "true = at least se_min_independent (time_averaging attribute) "
                           "independent samples of the slowest correlation in the window; false: "
                           "the run is too short to measure its correlation time here, the error "
                           "is unreliable (granflow.stats)"}
    if name.endswith("_se"):
        attrs = describe(name[:-3])
        attrs["long_name"] = ("standard error of the time average of the " + attrs["long_name"]
                              + " (integrated autocorrelation time of block means)")
        return attrs
    if name in _SCALAR:
        long_name, comment = _SCALAR[name]
    else:
        m = _COMPONENT.match(name)
        if not m or m.group(1) not in _BASE:
            raise KeyError(f"no metadata for coarse-grained field {name!r}")
        template, comment = _BASE[m.group(1)]
        long_name = template.format(c=m.group(2))
    return {"long_name": long_name, "units": "1", "comment": comment}
