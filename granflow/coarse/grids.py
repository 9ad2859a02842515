"""Coarse-graining grids of Section 2.2.1 and the simulation box they live in.

Two weightings, as the paper:

* :class:`PlaneGrid`, horizontal planes ``z = z_k`` for the planar scenes (Eq. 6, weight the
  cross-sectional area of a sphere cut by the plane, normalised by the box's horizontal area);
* :class:`LineGrid`, x-parallel lines through ``(y_k, z_k)`` for the rough-walled inclined chute
  (Section 3.1, weight the overlap length of line and sphere, normalised by ``L_x``).

Both grids are uniform, so the deposit kernels find the grid points a particle touches by index
arithmetic.  Defaults are the paper's: planes every 0.25 d (the paper keeps the interval below
0.5 d), lines on 97 x 97 points ``y in [-12, 12] d``, ``z in [3, 27] d`` at 0.25 d.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

#: The paper keeps the plane interval below 0.5 d (Section 2.2.1); every sphere (d >= 0.8 d)
#: is then cut by at least one plane.
MAX_SPACING = 0.5


def _check_spacing(name: str, step: float, count: int) -> None:
    """Refuse a spacing ``d<name>`` outside (0, MAX_SPACING] or a count ``n<name>`` that is not
    a positive whole number."""
    if not 0 < step <= MAX_SPACING:
        raise ValueError(f"grid: d{name} (the {name} spacing) must lie in (0, {MAX_SPACING}] d, "
                         f"got {step}")
    if not isinstance(count, numbers.Integral) or isinstance(count, bool):
        raise ValueError(f"grid: n{name} must be a whole number of points, got {count!r}")
    if count < 1:
        raise ValueError(f"grid: need at least one point along {name} (n{name}), got {count}")


@dataclass(frozen=True)
class Box:
    """The periodic simulation box, read from a trajectory's attributes.

    Parameters
    ----------
    lo, hi : tuple of float
        Box bounds ``(xlo, ylo, zlo)`` and ``(xhi, yhi, zhi)``.
    periodic : tuple of bool
        Periodicity in x, y, z.
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    periodic: tuple[bool, bool, bool] = (True, True, False)

    @property
    def lengths(self) -> tuple[float, float, float]:
        return tuple(h - l for l, h in zip(self.lo, self.hi))

    @classmethod
    def from_attrs(cls, attrs: dict) -> Box:
        """Parse the trajectory's ``box`` JSON attribute (``xlo ... zhi`` and a periodicity).

        Periodicity may be given as ``periodic`` or ``periodicity``: a list of three booleans or
        LAMMPS's boundary string (``"p p f"``).  Without it x and y are periodic and z is not, as
        in every granflow scene.

        Raises
        ------
        ValueError
            If the attribute is missing or lacks a bound.
        """
        if "box" not in attrs:
            raise ValueError("trajectory: global attribute 'box' (JSON of xlo ... zhi) is missing")
        box = json.loads(attrs["box"]) if isinstance(attrs["box"], str) else dict(attrs["box"])
        keys = ("xlo", "ylo", "zlo", "xhi", "yhi", "zhi")
        missing = [k for k in keys if k not in box]
        if missing:
            raise ValueError(f"trajectory: attribute 'box' lacks {', '.join(missing)}")
        per = box.get("periodic", box.get("periodicity", (True, True, False)))
        if isinstance(per, str):
            per = per.split()
        per = tuple(p in (True, 1, "p", "true", "True") for p in per)
        if len(per) != 3:
            raise ValueError(f"trajectory: box periodicity must have three entries, got {per}")
        lo = tuple(float(box[k]) for k in keys[:3])
        hi = tuple(float(box[k]) for k in keys[3:])
        if not all(h > l for l, h in zip(lo, hi)):
            raise ValueError(f"trajectory: box bounds are not increasing: lo={lo}, hi={hi}")
        return cls(lo, hi, per)


@dataclass(frozen=True)
class PlaneGrid:
    """Horizontal planes ``z_k = z0 + k dz``, ``k = 0 ... nz-1`` (Eq. 6).

    Parameters
    ----------
    z0 : float
        Height of the lowest plane.
    dz : float
        Plane interval, at most 0.5 d (the paper's bound).
    nz : int
        Number of planes.
    """

    z0: float
    dz: float
    nz: int

    kind = "planes"
    dims = ("z",)

    def __post_init__(self):
        _check_spacing("z", self.dz, self.nz)

    @classmethod
    def spanning(cls, zmin: float, zmax: float, dz: float = 0.25) -> PlaneGrid:
        """Planes every ``dz`` from ``zmin`` up to at most ``zmax``."""
        return cls(float(zmin), float(dz), math.floor((zmax - zmin) / dz + 1e-9) + 1)

    @classmethod
    def for_box(cls, box: Box, dz: float = 0.25) -> PlaneGrid:
        """Planes every ``dz`` through the whole height of ``box``."""
        return cls.spanning(box.lo[2], box.hi[2], dz)

    @property
    def z(self) -> np.ndarray:
        return self.z0 + self.dz * np.arange(self.nz)

    @property
    def shape(self) -> tuple[int]:
        return (self.nz,)

    def coords(self) -> dict[str, np.ndarray]:
        return {"z": self.z}

    def normalisation(self, box: Box) -> float:
        """The area ``A = L_x L_y`` of Eq. 6."""
        return box.lengths[0] * box.lengths[1]

    def points_inside(self, box: Box) -> int:
        z = self.z
        return int(np.count_nonzero((z >= box.lo[2]) & (z <= box.hi[2])))

    def to_dict(self) -> dict:
        return {"kind": self.kind, **asdict(self)}


@dataclass(frozen=True)
class LineGrid:
    """x-parallel lines through ``(y_j, z_k)``, ``y_j = y0 + j dy``, ``z_k = z0 + k dz``.

    Defaults are the paper's 97 x 97 chute grid (Section 3.1): ``y_j`` from -12 d to 12 d and
    ``z_k`` from 3 d to 27 d at 0.25 d.
    """

    y0: float = -12.0
    dy: float = 0.25
    ny: int = 97
    z0: float = 3.0
    dz: float = 0.25
    nz: int = 97

    kind = "lines"
    dims = ("y", "z")

    def __post_init__(self):
        _check_spacing("y", self.dy, self.ny)
        _check_spacing("z", self.dz, self.nz)

    @property
    def y(self) -> np.ndarray:
        return self.y0 + self.dy * np.arange(self.ny)

    @property
    def z(self) -> np.ndarray:
        return self.z0 + self.dz * np.arange(self.nz)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nz)

    def coords(self) -> dict[str, np.ndarray]:
        return {"y": self.y, "z": self.z}

    def normalisation(self, box: Box) -> float:
        """The line length ``L_x`` that replaces ``A`` of Eq. 6."""
        return box.lengths[0]

    def points_inside(self, box: Box) -> int:
        y, z = self.y, self.z
        ny = np.count_nonzero((y >= box.lo[1]) & (y <= box.hi[1]))
        nz = np.count_nonzero((z >= box.lo[2]) & (z <= box.hi[2]))
        return int(ny * nz)

    def is_symmetric_in_y(self) -> bool:
        """Whether ``y -> -y`` maps the grid onto itself (needed by the mirror option)."""
        return bool(np.allclose(self.y, -self.y[::-1], atol=1e-9))

    def to_dict(self) -> dict:
        return {"kind": self.kind, **asdict(self)}


#: Either grid: what a coarse-graining request takes.
CoarseGrid = PlaneGrid | LineGrid


#: Keys a command-line grid spec may give, by kind.
SPEC_KEYS = {"planes": ("z0", "dz", "nz", "zmax"), "lines": ("y0", "dy", "ny", "z0", "dz", "nz")}
#: Spec keys that count points and must be whole numbers.
COUNT_KEYS = ("ny", "nz")


def _spec_value(spec: str, key: str, text: str) -> float | int:
    """The number ``text`` given for ``key``: finite, and whole for a count."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"grid spec {spec!r}: {key}={text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"grid spec {spec!r}: {key} must be finite, got {text.strip()}")
    if key in COUNT_KEYS:
        if not value.is_integer():
            raise ValueError(f"grid spec {spec!r}: {key} counts points and must be a whole "
                             f"number, got {text.strip()}")
        return int(value)
    return value


def parse_grid(spec: str) -> CoarseGrid:
    """A grid from a command-line spec, ``planes:z0=0,dz=0.25,nz=81`` or ``lines[:y0=-12,...]``.

    ``planes`` needs ``z0`` and one of ``nz`` or ``zmax`` (``dz`` defaults to 0.25); ``lines``
    without options is the paper's chute grid, and its keys override that grid's.

    Raises
    ------
    ValueError
        Naming the spec and the culprit: an unknown kind or key, a repeated key, a value that is
        not a finite number (or not whole for ``nz``, ``ny``), a missing ``z0``, ``nz`` and
        ``zmax`` together or neither, or a grid the spacing bounds refuse.
    """
    kind, _, rest = spec.partition(":")
    if kind not in SPEC_KEYS:
        raise ValueError(f"grid spec {spec!r}: kind must be 'planes' or 'lines', got {kind!r}")
    allowed = SPEC_KEYS[kind]
    opts = {}
    for item in filter(None, rest.split(",")):
        key, eq, val = item.partition("=")
        key = key.strip()
        if not eq:
            raise ValueError(f"grid spec {spec!r}: expected key=value, got {item!r}")
        if key not in allowed:
            raise ValueError(f"grid spec {spec!r}: unknown key {key!r} for {kind}; "
                             f"known: {', '.join(allowed)}")
        if key in opts:
            raise ValueError(f"grid spec {spec!r}: key {key!r} given twice")
        opts[key] = _spec_value(spec, key, val)
    try:
        if kind == "lines":
            return LineGrid(**opts)
        if "z0" not in opts:
            raise ValueError("planes need z0, the height of the lowest plane")
        if ("nz" in opts) == ("zmax" in opts):
            raise ValueError("planes need exactly one of nz (the number of planes) and zmax "
                             "(the highest plane)")
        if "zmax" in opts:
            return PlaneGrid.spanning(opts["z0"], opts["zmax"], opts.get("dz", 0.25))
        return PlaneGrid(opts["z0"], opts.get("dz", 0.25), opts["nz"])
    except ValueError as err:
        raise ValueError(f"grid spec {spec!r}: {str(err).removeprefix('grid: ')}") from None
