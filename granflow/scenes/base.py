"""What every DEM scene shares: the material, the run schedule and validation.

A scene is a frozen dataclass with defaults in one place; ``resolved()`` gives every parameter,
derived ones included, as they travel into the trajectory's attributes.  ``commands_*`` methods
return the LAMMPS input lines of each phase; the driver in :mod:`granflow.dem` runs them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

from granflow.material import Material, sphere_volume

SCALES = ("tiny", "quick", "paper")
#: Ways of placing the spheres before settling (:attr:`Scene.insertion`).
INSERTIONS = ("random", "lattice")
#: How LAMMPS splits the box across MPI ranks: in x and y only, never along z, where the chute's
#: particles fill only the bottom of a tall box (a z split would leave a rank nearly empty).
DECOMPOSITION = "processors * * 1"
#: Per-particle fields a scene can extract (positions and radii always are); the default leaves
#: out ``torque``, which only the stress-symmetry check needs.
FIELDS = ("velocity", "stress", "torque")
DEFAULT_FIELDS = ("velocity", "stress")


class SceneError(ValueError):
    """A scene parameter that cannot give a valid run; the message names the culprit."""


def mean_sphere_volume(d_min: float, d_max: float) -> float:
    """Mean volume of spheres with diameters uniform in [d_min, d_max]: (pi/6) E[d^3]."""
    if d_max == d_min:
        return sphere_volume(d_min)
    e_d3 = (d_max**4 - d_min**4) / (4.0 * (d_max - d_min))
    return math.pi / 6.0 * e_d3


def pile_top(z, radius) -> float:
    """Top surface of a settled pile: the 99th percentile of ``z + radius``."""
    import numpy as np  # here, not at import: ``granflow --help`` and ``scenes`` need no numpy

    return float(np.percentile(np.asarray(z) + np.asarray(radius), 99.0))



def insertion_lattice(n: int, lx: float, ly: float, height: float, d_max: float) -> dict:
    """Spacings ``(ax, ay, az)``, cell counts and jitter of a lattice with at least ``n`` points
    in an ``lx`` x ``ly`` x ``height`` block (about 1.1 ``n``): whole numbers of cells across the
    periodic ``lx`` and ``ly``, so that no pair is closer across a boundary, and a jitter that
    keeps every two centres at least ``d_max`` apart."""
    a = (lx * ly * height / (1.1 * n)) ** (1.0 / 3.0)
    while True:
        counts = [max(1, math.floor(length / a)) for length in (lx, ly, height)]
        spacing = (lx / counts[0], ly / counts[1], a)
        jitter = 0.5 * (min(spacing) - d_max) * (1.0 - 1e-9)
        if jitter <= 0.0:
            raise SceneError(f"no room to insert {n} spheres of diameter up to {d_max} on a "
                             f"lattice in {lx} x {ly} x {height:.3g}")
        if math.prod(counts) >= n:
            return dict(spacing=spacing, counts=counts, jitter=jitter)
        a *= 0.98


def lattice_insertion_commands(n: int, box: tuple, extent: tuple, d_max: float,
                               seed: int) -> list[str]:
    """LAMMPS commands placing ``n`` spheres on a random subset of the points of a jittered
    lattice (:func:`insertion_lattice`) in the existing region ``insert``.

    LAMMPS's ``create_atoms random ... overlap`` tests every trial position against every atom
    placed so far, a cost that grows as ``n**2`` (hours at the paper's 131,566 particles);
    lattice points apart by more than ``d_max`` plus twice the jitter cannot overlap, at a cost
    linear in ``n``.  Settling from the dilute lattice randomises the packing.

    Parameters
    ----------
    box : (float, float)
        Periodic lengths ``(Lx, Ly)``; the region spans ``[0, Lx]`` in x.
    extent : (float, float, float)
        ``(ylo, zlo, zhi)`` of the region.
    seed : int
        Seeds the subset (``seed``) and the jitter (``seed + 2``).
    """
    (lx, ly), (ylo, zlo, zhi) = box, extent
    lat = insertion_lattice(n, lx, ly, zhi - zlo, d_max)
    (ax, ay, az), j = lat["spacing"], lat["jitter"]
    # cell corners on the region's lower faces, points at the cell centres; in LJ units the
    # scale is a number density, which leaves the cell as given when it is 1/volume
    oy, oz = (ylo / ay) % 1.0, (zlo / az) % 1.0
    return [
        f"lattice custom {1.0 / (ax * ay * az)!r} a1 {ax!r} 0 0 a2 0 {ay!r} 0 a3 0 0 {az!r} "
        f"basis 0.5 0.5 0.5 origin 0 {oy!r} {oz!r}",
        f"create_atoms 1 region insert subset {n} {seed}",
        f"displace_atoms all random {j!r} {j!r} {j!r} {seed + 2} units box",
    ]

@dataclass(frozen=True)
class Scene:
    """Parameters every scene shares.

    Parameters
    ----------
    scale : str
        ``tiny``, ``quick`` or ``paper``; only recorded here, the scale's values are the
        defaults chosen by :func:`granflow.scenes.make_scene`.
    seed : int
        Seed of particle insertion and diameters, 1 to 2**31 - 2 (LAMMPS's Park-Miller
        generators take a positive 32-bit seed; ``seed + 1`` seeds the diameters).
    stiffness_number : float
        Target ``k_n / (P_max d)`` at the largest pressure expected in the box; ``k_n`` follows
        from it.  Refused below 1e4 (the rigid-limit bound).
    Lx, Ly : float
        Periodic box lengths (in d).
    t_settle : float or None
        Shortest settling phase; ``None``: twice the free-fall time from the insertion
        height plus relaxation.  Settling then goes on until the pile is at rest (kinetic
        energy per particle below ``settle_ke`` x m g d).
    t_steady_max : float
        Longest time the flow phase may take to reach steady state.
    steady_window : float
        Length of the moving window in which steady state is judged.
    require_steady : bool
        If true, a run that does not reach steady state stops with a report instead of
        sampling a transient.
    n_frames, frame_dt : int, float
        Frames sampled once steady, and the simulated time between them.
    monitor_dt : float
        Interval at which kinetic energy and wall height are read for the steady-state test.
    insertion : {"random", "lattice"}
        How the spheres are placed before settling: LAMMPS's random insertion with an overlap
        test (cost growing as the square of the particle count), or a random subset of a
        jittered lattice (linear; :func:`lattice_insertion_commands`).
    fields : tuple of str
        Per-particle fields to extract besides position and radius: any of ``velocity``,
        ``stress``, ``torque`` (the antisymmetric part of the contact stress; default
        ``velocity, stress``).
    material : Material
        Contact model; its ``k_n`` is replaced by the one the stiffness number implies.
    """

    name: ClassVar[str] = "scene"
    family: ClassVar[str] = "scene"
    #: LAMMPS atom types: 1 mobile, 2 bottom wall or frozen base, 3 top wall (planar only).
    n_types: ClassVar[int] = 2

    scale: str = "quick"
    seed: int = 12345
    stiffness_number: float = 1.0e4
    Lx: float = 10.0
    Ly: float = 10.0
    t_settle: float | None = None
    t_steady_max: float = 200.0
    steady_window: float = 20.0
    require_steady: bool = True
    settle_ke: float = 1e-4
    n_frames: int = 100
    frame_dt: float = 1.0
    monitor_dt: float = 0.5
    insertion: str = "random"
    fields: tuple = DEFAULT_FIELDS
    material: Material = field(default_factory=Material)

    # ---- derived quantities -------------------------------------------------------------
    def p_max_estimate(self) -> float:
        """Largest pressure expected in the box (reduced units); sets ``k_n``."""
        raise NotImplementedError

    def n_particles(self) -> int:
        """Total number of particles (walls and frozen base included)."""
        raise NotImplementedError

    @property
    def resolved_material(self) -> Material:
        k_n = self.stiffness_number * self.p_max_estimate() * self.material.d_mean
        return dataclasses.replace(self.material, k_n=k_n)

    @property
    def dt(self) -> float:
        return self.resolved_material.dt

    def steps(self, t: float) -> int:
        """Number of time steps covering simulated time ``t`` (at least one)."""
        return max(1, int(round(t / self.dt)))

    @property
    def frame_steps(self) -> int:
        return self.steps(self.frame_dt)

    @property
    def monitor_steps(self) -> int:
        return self.steps(self.monitor_dt)

    @property
    def mean_particle_volume(self) -> float:
        return mean_sphere_volume(self.material.d_min, self.material.d_max)

    def total_steps_max(self) -> int:
        """Upper bound of the run's length in steps (settle + flow + sampling)."""
        return (self.settle_steps() + self.steps(self.t_steady_max)
                + self.n_frames * self.frame_steps)

    # ---- validation ---------------------------------------------------------------------
    def validate(self) -> "Scene":
        """Refuse parameters that cannot give a valid run; returns ``self``."""
        if self.scale not in SCALES:
            raise SceneError(f"{self.name}: scale must be one of {SCALES}, got {self.scale!r}")
        if not (isinstance(self.seed, int) and 1 <= self.seed <= 2**31 - 2):
            raise SceneError(
                f"{self.name}: seed must be a whole number from 1 to 2**31 - 2 (LAMMPS's random "
                f"generators need a positive seed), got {self.seed!r}")
        if self.stiffness_number < 1e4:
            raise SceneError(
                f"{self.name}: stiffness_number = {self.stiffness_number:g} is below 1e4 "
                "(the rigid-particle limit needs k_n/(P d) >= 1e4)")
        if self.t_settle is not None and not self.t_settle > 0:
            raise SceneError(f"{self.name}: t_settle must be positive or None, got {self.t_settle!r}")
        for key in ("Lx", "Ly", "t_steady_max", "steady_window", "frame_dt", "monitor_dt",
                    "settle_ke"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and value > 0 and math.isfinite(value)):
                raise SceneError(f"{self.name}: {key} must be positive, got {value!r}")
        if not (isinstance(self.n_frames, int) and self.n_frames >= 1):
            raise SceneError(f"{self.name}: n_frames must be a positive integer, got {self.n_frames!r}")
        if self.insertion not in INSERTIONS:
            raise SceneError(
                f"{self.name}: insertion must be one of {INSERTIONS}, got {self.insertion!r}")
        bad = set(self.fields) - set(FIELDS)
        if bad:
            raise SceneError(f"{self.name}: unknown field(s) {sorted(bad)}; choose from {FIELDS}")
        min_side = 2.0 * self.material.d_max
        for key in ("Lx", "Ly"):
            if getattr(self, key) < min_side:
                raise SceneError(
                    f"{self.name}: {key} = {getattr(self, key)} is shorter than two largest "
                    f"diameters ({min_side}); periodic images would touch")
        return self

    def resolved(self) -> dict:
        """Every parameter, derived ones included, for the output's provenance."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "material"}
        out["fields"] = list(self.fields)
        out.update(
            scene=self.name,
            family=self.family,
            material=self.resolved_material.to_dict(),
            p_max_estimate=self.p_max_estimate(),
            n_particles=self.n_particles(),
            dt=self.dt,
            frame_steps=self.frame_steps,
            monitor_steps=self.monitor_steps,
            total_steps_max=self.total_steps_max(),
        )
        return out

    # ---- LAMMPS commands common to all scenes ------------------------------------------
    def commands_settings(self) -> list[str]:
        """Settings that a restart file does not keep and every phase needs.

        ``newton off`` is repeated from :meth:`commands_box`: ``read_restart`` keeps the input's
        pair setting (LAMMPS's default is on), not the file's.
        """
        mat = self.resolved_material
        return [
            "newton off",
            f"timestep {mat.dt:.10g}",
            f"neighbor {0.25 * mat.d_max:.6g} bin",
            "neigh_modify delay 0 every 1 check yes",
            "comm_modify vel yes",
        ]

    def commands_box(self, zlo: float, zhi: float, ylo: float = 0.0, n_types: int = 2) -> list[str]:
        """Box, atom style and contact model (the first lines of the input)."""
        mat = self.resolved_material
        return [
            "units lj",
            "atom_style sphere",
            "atom_modify map array",
            "dimension 3",
            "boundary p p fm",
            "newton off",
            DECOMPOSITION,
            f"region box block 0 {self.Lx:.10g} {ylo:.10g} {ylo + self.Ly:.10g} "
            f"{zlo:.10g} {zhi:.10g} units box",
            f"create_box {n_types} box",
            *mat.lammps_pair_commands(),
        ]

    def commands_insert(self, n: int, zlo: float, zhi: float, ylo: float = 0.0) -> list[str]:
        """Insertion of ``n`` non-overlapping spheres with uniform diameters (:attr:`insertion`)."""
        mat = self.resolved_material
        if self.insertion == "random":
            place = [f"create_atoms 1 random {n} {self.seed} insert overlap {mat.d_max:.6g} "
                     "maxtry 1000"]
        else:
            place = lattice_insertion_commands(n, (self.Lx, self.Ly), (ylo, zlo, zhi),
                                               mat.d_max, self.seed)
        return [
            f"region insert block 0 {self.Lx:.10g} {ylo:.10g} {ylo + self.Ly:.10g} "
            f"{zlo:.10g} {zhi:.10g} units box",
            *place,
            f"variable dinit atom {mat.d_min:.10g}+{mat.d_max - mat.d_min:.10g}*random(0,1,{self.seed + 1})",
            "set group all diameter v_dinit",
            f"set group all density {mat.rho_s:.10g}",
            "variable dinit delete",
        ]

    def insertion_height(self, n: int, zlo: float, fill: float = 0.15) -> float:
        """Top of a region that holds ``n`` spheres at packing fraction ``fill``
        (random insertion with an overlap check jams near 0.2)."""
        return zlo + n * self.mean_particle_volume / (fill * self.Lx * self.Ly)

    def settle_threshold(self) -> float:
        """Kinetic energy per particle below which the settling pile counts as at rest."""
        return self.settle_ke * self.material.mass * self.settle_gravity() * self.material.d_mean

    def jam_threshold(self) -> float | None:
        """Kinetic energy per particle below which the steady flow counts as jammed, or None
        where a moving wall drives the flow and it cannot stop (scene-specific)."""
        return None

    def settle_gravity(self) -> float:
        """Gravity of the settling phase (scene-specific)."""
        raise NotImplementedError

    def pile_height(self) -> float:
        """Expected height of the settled pile, walls or base included (scene-specific)."""
        raise NotImplementedError

    @property
    def ylo(self) -> float:
        """Lower y bound of the box."""
        return 0.0

    def build_geometry(self) -> dict:
        """Particle count, insertion height and shortest settling time (twice the free fall
        from the insertion height plus five fall times over the pile's height)."""
        n = self.n_particles()
        z_ins = self.insertion_height(n, 0.6)
        g = self.settle_gravity()
        t_auto = 2.0 * math.sqrt(2.0 * z_ins / g) + 5.0 * math.sqrt(self.pile_height() / g)
        return dict(n=n, z_ins=z_ins, t_settle=self.t_settle or t_auto)

    def settle_steps(self) -> int:
        """Shortest settling phase in steps."""
        return self.steps(self.build_geometry()["t_settle"])

    def commands_build(self) -> list[str]:
        """Create the box, insert the spheres and let them settle onto a floor."""
        b = self.build_geometry()
        return [
            *self.commands_box(0.0, b["z_ins"] + 2.0, ylo=self.ylo, n_types=self.n_types),
            *self.commands_insert(b["n"], 0.6, b["z_ins"], ylo=self.ylo),
            *self.commands_settings(),
            *self.commands_settle(),
        ]

    def commands_settle(self) -> list[str]:
        """Floor, settling gravity, integrator and the at-rest monitor of the build phase."""
        return [
            *self.commands_floor(),
            f"fix settle_g all gravity {self.settle_gravity():.10g} vector 0 0 -1",
            "fix settle_int all nve/sphere",
            "compute settle_ke all ke",
            "variable settle_ke equal c_settle_ke/atoms",
        ]

    def flow_headroom(self) -> float:
        """Height of the flow phase's box above the settled pile (scene-specific)."""
        raise NotImplementedError

    def commands_flow_box(self, z, radius) -> list[str]:
        """Lower the box top from the insertion height to the settled pile's top (99th
        percentile of ``z + radius``) plus :meth:`flow_headroom`.

        The top boundary is ``m``: shrink-wrapped, but never below the top set here, so the box
        stays put unless a grain rises above it.  A shrink-wrapped (``s``) top follows the
        grains with a margin that LAMMPS scales by the box height at its last change, which a
        restart file resets: a resumed run would bin its atoms differently.
        """
        top = pile_top(z, radius) + self.flow_headroom()
        return [f"change_box all z final 0.0 {top:.10g} units box"]

    def commands_start_flow(self) -> list[str]:
        """One-time commands at the flow's start, after :meth:`commands_flow`; a restart file
        keeps their effect, so a resumed run does not repeat them."""
        return []

    def commands_end_settle(self) -> list[str]:
        return ["unfix settle_g", "unfix settle_int", "unfix floor", "variable settle_ke delete",
                "uncompute settle_ke"]

    def commands_floor(self) -> list[str]:
        """A flat frictional floor at z = 0 for the settling phase."""
        mat = self.resolved_material
        return [
            f"fix floor all wall/gran hooke/history {mat.k_n:.10g} {mat.k_t:.10g} "
            f"{mat.gamma_n_per_mass:.10g} 0.0 {mat.mu_p:.10g} 1 zplane 0.0 NULL",
        ]
