"""Declarative DEM scenes: the five planar shear flows of Fig. 2 and the inclined chute of Fig. 10.

``make_scene(name, scale, **overrides)`` returns a validated frozen dataclass; the defaults of
each scale live in :data:`SCALE_PRESETS` and :data:`GEOMETRY_PRESETS`, nowhere else.

Scales (see ``granflow scenes`` for particle counts and step budgets):

- ``tiny``: tests; a few hundred (planar) to 1,440 (chute) particles, seconds on 2 cores, short
  runs that need not reach steady state.
- ``quick``: calibration-quality data on one 2-core machine: planar boxes 10 d x 10 d with a
  20 d gap (about 2,600 particles), chute 10 d x 40 d with the paper's 27.4 particles per d^2
  (about 11,000 particles); stiffness number 1e4 at the largest pressure.  Planar runs take
  about 10-20 minutes on one core, a chute angle about 40-60 minutes.
- ``paper``: the paper's boxes (planar 20 d x 16 d, chute 120 d x 40 d with 131,566 particles)
  and stiffness number 1e5; for a cluster (``--np``).
"""

from __future__ import annotations

import dataclasses
import typing

from granflow.material import Material
from granflow.scenes.base import SCALES, Scene, SceneError
from granflow.scenes.chute import ANGLES_TAN, InclinedChute
from granflow.scenes.planar import GEOMETRIES, PlanarShear

SCENE_NAMES = (*GEOMETRIES, "inclined_chute")

#: Defaults of each (family, scale).
SCALE_PRESETS = {
    ("planar", "tiny"): dict(Lx=5.0, Ly=5.0, H=8.0, wall_thickness=1.5, t_steady_max=12.0,
                             steady_window=4.0, require_steady=False, n_frames=10, frame_dt=1.0,
                             monitor_dt=0.5),
    ("planar", "quick"): dict(Lx=10.0, Ly=10.0, H=20.0, wall_thickness=2.0, t_steady_max=400.0,
                              steady_window=60.0, n_frames=200, frame_dt=1.5, monitor_dt=1.0),
    ("planar", "paper"): dict(Lx=20.0, Ly=16.0, H=30.0, wall_thickness=2.0, stiffness_number=1e5,
                              insertion="lattice", t_steady_max=800.0, steady_window=100.0, n_frames=400, frame_dt=1.0,
                              monitor_dt=1.0),
    ("chute", "tiny"): dict(Lx=3.0, particles_per_area=12.0, t_steady_max=6.0, steady_window=3.0,
                            require_steady=False, n_frames=8, frame_dt=0.5, monitor_dt=0.5),
    ("chute", "quick"): dict(Lx=10.0, t_steady_max=300.0, steady_window=40.0, n_frames=200,
                             frame_dt=0.5, monitor_dt=1.0),
    ("chute", "paper"): dict(Lx=120.0, stiffness_number=1e5, insertion="lattice", t_steady_max=400.0,
                             steady_window=40.0, n_frames=400, frame_dt=0.5, monitor_dt=1.0),
}

#: Driving of each planar geometry (reduced units: P_wall = 1 without gravity, G = 1 with).
GEOMETRY_PRESETS = {
    "simple_shear": dict(P_wall=1.0, V_wall=1.0, G=0.0),
    "shear_gravity": dict(P_wall=2.0, V_wall=2.0, G=1.0, theta_deg=0.0),
    "vertical_chute": dict(P_wall=8.0, V_wall=0.0, G=1.0, theta_deg=90.0),
    "tilted_chute": dict(P_wall=5.0, V_wall=0.0, G=1.0, theta_deg=60.0),
    "concave": dict(P_wall=1.0, V_wall=1.0, G=0.0, G_concave=0.01),
}

#: The gravity chutes' wall friction mu = (weight per area / 2) / P_wall must stay above the
#: yield value in the tiny box's 8 d gap too, so it holds a lower P_wall (at 2.0 the tilted
#: chute's layer stays jammed in most seeds).
TINY_DRIVING = {"vertical_chute": dict(P_wall=3.0), "tilted_chute": dict(P_wall=1.0)}


def _coerce(cls, key: str, value):
    """Convert a ``--set key=value`` string to the field's type, naming the culprit on failure."""
    if key.startswith("material."):
        sub = key.split(".", 1)[1]
        return _coerce(Material, sub, value)
    names = {f.name: f for f in dataclasses.fields(cls)}
    if key not in names:
        raise SceneError(f"unknown scene key {key!r} for {cls.__name__}; known: {sorted(names)}")
    if not isinstance(value, str):
        return value
    hint = typing.get_type_hints(cls).get(key, str)
    optional = [a for a in typing.get_args(hint) if a is not type(None)]
    if len(optional) == 1 and len(typing.get_args(hint)) == 2:  # ``X | None``
        if value.lower() == "none":
            return None
        hint = optional[0]
    try:
        if hint is bool:
            if value.lower() not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError(value)
            return value.lower() in ("true", "1", "yes")
        if hint is int:
            return int(value)
        if hint is float:
            return float(value)
        if hint is tuple or typing.get_origin(hint) is tuple:
            return tuple(v for v in value.split(",") if v)
        return value
    except ValueError:
        raise SceneError(f"scene key {key!r}: cannot read {value!r} as {getattr(hint, '__name__', hint)}") from None


def make_scene(name: str, scale: str = "quick", **overrides) -> Scene:
    """A validated scene.

    Parameters
    ----------
    name : str
        One of :data:`SCENE_NAMES`.
    scale : str
        ``tiny``, ``quick`` or ``paper``.
    **overrides
        Scene fields (strings are converted to the field's type); ``material.<key>`` sets a
        field of the :class:`~granflow.material.Material`.

    Raises
    ------
    SceneError
        Unknown scene, scale or key, or parameters that cannot give a valid run.
    """
    if name not in SCENE_NAMES:
        raise SceneError(f"unknown scene {name!r}; choose from {', '.join(SCENE_NAMES)}")
    if scale not in SCALES:
        raise SceneError(f"unknown scale {scale!r}; choose from {', '.join(SCALES)}")
    cls = InclinedChute if name == "inclined_chute" else PlanarShear
    params: dict = dict(SCALE_PRESETS[(cls.family, scale)])
    if cls is PlanarShear:
        params.update(GEOMETRY_PRESETS[name], geometry=name)
        if scale == "tiny":
            params.update(TINY_DRIVING.get(name, {}))
    params["scale"] = scale
    material_overrides = {}
    for key, value in overrides.items():
        if key.startswith("material."):
            material_overrides[key.split(".", 1)[1]] = _coerce(cls, key, value)
        else:
            params[key] = _coerce(cls, key, value)
    if material_overrides:
        try:
            params["material"] = dataclasses.replace(Material(), **material_overrides)
        except ValueError as exc:
            raise SceneError(str(exc)) from None
    return cls(**params).validate()


__all__ = [
    "ANGLES_TAN", "GEOMETRIES", "GEOMETRY_PRESETS", "InclinedChute", "PlanarShear",
    "SCALES", "SCALE_PRESETS", "SCENE_NAMES", "Scene", "SceneError", "make_scene",
]


def scene_spec(scene: Scene) -> dict:
    """Every field of ``scene`` as plain JSON-able values (inverse of :func:`scene_from_spec`)."""
    out = {"class": type(scene).__name__}
    for f in dataclasses.fields(scene):
        value = getattr(scene, f.name)
        if f.name == "material":
            value = dataclasses.asdict(value)
        elif isinstance(value, tuple):
            value = list(value)
        out[f.name] = value
    return out


def scene_from_spec(spec: dict) -> Scene:
    """Rebuild and validate the scene that :func:`scene_spec` described."""
    spec = dict(spec)
    cls = {"PlanarShear": PlanarShear, "InclinedChute": InclinedChute}[spec.pop("class")]
    spec["material"] = Material(**spec["material"])
    spec["fields"] = tuple(spec["fields"])
    return cls(**spec).validate()


__all__ += ["scene_from_spec", "scene_spec"]
