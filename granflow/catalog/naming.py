"""Entry names: :func:`entry_name` makes every DEM entry's name, :func:`name_key` tells which
names differ only in how their numbers are written (``simple_shear_V1`` and
``simple_shear_V1.0``), which the catalog refuses as two entries."""

from __future__ import annotations

import re

from granflow.catalog.index import CatalogError

#: The run parameters in the names of each geometry's entries: (parameter, tag, fewest decimals).
NAME_PARAMS = {
    "inclined_chute": (("tan_theta", "t", 2),),
    "simple_shear": (("V_wall", "V", 1),),
    "shear_gravity": (("V_wall", "V", 1),),
    "vertical_chute": (("P_wall", "P", 0),),
    "tilted_chute": (("P_wall", "P", 0),),
    "concave": (("G_concave", "G", 3),),
}
#: Box lengths and stiffness (k_n/(P d)) in the name of a run that sets them otherwise than its
#: scale (they are then run parameters).
SCALE_TAGS = (("Lx", "Lx", 0), ("Ly", "Ly", 0), ("stiffness_number", "kn", 0))
#: Seed of a scene's default realisation (:class:`granflow.scenes.base.Scene`); other seeds are
#: named, so that independent realisations of one run are separate entries.
DEFAULT_SEED = 12345
#: Entry names are also file names and DataTree groups: no separators, no leading dot.
VALID_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
_NUMBER = re.compile(r"\d+(?:\.\d+)?")


def number_text(value: float, decimals: int) -> str:
    """``value`` with at least ``decimals`` decimals and as many more as it needs to read back
    exactly (at 1: ``1 -> 1.0``, ``0.25 -> 0.25``), so that different values never share a name."""
    value = float(value)
    for d in range(decimals, 18):
        text = f"{value:.{d}f}"
        if float(text) == value:
            return text
    return repr(value)


def entry_name(geometry: str, params: dict, kind: str = "dem_fields") -> str:
    """``<geometry>_<tag><value>...`` from the run parameters that name runs of ``geometry``
    (:data:`NAME_PARAMS`), then the box lengths and stiffness among ``params``
    (:data:`SCALE_TAGS`), then
    ``_seed<N>`` for a realisation other than the default seed, and ``_snapshot`` for a
    snapshot of the run.

    Examples: ``inclined_chute_t0.60``, ``simple_shear_V1.0``, ``concave_G0.010``,
    ``vertical_chute_P8``, ``shear_gravity_V1.0_seed2``, ``tilted_chute_P6_Lx20_Ly16_seed3``,
    ``inclined_chute_t0.60_kn50000_seed2``.
    """
    parts = [geometry or "entry"]
    parts += [f"{tag}{number_text(params[key], decimals)}"
              for key, tag, decimals in (*NAME_PARAMS.get(geometry, ()), *SCALE_TAGS)
              if key in params]
    if int(params.get("seed", DEFAULT_SEED)) != DEFAULT_SEED:
        parts.append(f"seed{int(params['seed'])}")
    return "_".join(parts) + ("_snapshot" if kind == "dem_snapshot" else "")


def name_key(name: str) -> str:
    """``name`` with every number written one way: names with the same key are the same name."""
    return _NUMBER.sub(lambda m: repr(float(m.group())), name)


def check_name(name: str) -> str:
    """``name`` if it can name an entry, else :class:`CatalogError` saying why."""
    if not VALID_NAME.fullmatch(name):
        raise CatalogError(f"entry name {name!r}: use letters, digits and _ . + - only, "
                           "starting with a letter or digit")
    return name
