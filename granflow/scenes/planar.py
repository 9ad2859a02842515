"""Planar shear flows of Fig. 2: rough frozen-particle walls, periodic in x and y.

The top wall moves in z to hold ``P_wall`` and in x at constant ``V_wall``; the bottom wall is
frozen.  Gravity, when present, is ``G (sin(theta) x_hat - cos(theta) z_hat)`` with ``theta`` the
wall inclination: 0 for shear under gravity (Fig. 2B), 90 deg for the vertical chute and 60 deg
for the tilted chute (Fig. 2C).  The concave flow (Fig. 2D) adds the body force
``F_z = (m_i G_c / d)(z - z0)`` with ``z0`` midway between the walls.

Construction (our choice; the paper's supplement is not available): spheres are inserted at
random with an overlap check, settled onto a flat floor under a settling gravity that gives the
bottom a pressure of order ``p_max_estimate``, then the bottom ``wall_thickness`` of the pile
becomes the frozen bottom wall (type 2) and the top ``wall_thickness`` the rigid top wall
(type 3).  Both walls are therefore as rough as a random packing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granflow.scenes.base import Scene, SceneError, pile_top

#: Wall inclination theta (deg) of each planar geometry; None: no gravity.
GEOMETRIES = {
    "simple_shear": None,
    "shear_gravity": 0.0,
    "vertical_chute": 90.0,
    "tilted_chute": 60.0,
    "concave": None,
}

MOBILE, BOTTOM, TOP = 1, 2, 3
#: Largest inertial number of the wall's shear: dense flows (the paper's span I <= 0.5).
MAX_INERTIAL_NUMBER = 1.0
#: Most times the top wall may cross the periodic x boundary: LAMMPS counts crossings in 10-bit
#: image flags (-512 ... 511, unless built with -DLAMMPS_BIGBIG), and the wall's ``fix rigid``
#: loses an atom when its count wraps around.
MAX_WALL_CROSSINGS = 511


@dataclass(frozen=True)
class PlanarShear(Scene):
    """A planar shear flow between two rough walls (Fig. 2).

    Parameters
    ----------
    geometry : str
        One of ``simple_shear``, ``shear_gravity``, ``vertical_chute``, ``tilted_chute``,
        ``concave``.
    H : float
        Gap between the two walls' inner surfaces, in d (set at construction; the top wall then
        moves to hold ``P_wall``).
    wall_thickness : float
        Thickness of each frozen-particle wall.
    P_wall : float
        Pressure the top wall holds.
    V_wall : float
        Top-wall velocity in x.
    G : float
        Gravity magnitude (0 for none).
    theta_deg : float
        Wall inclination that sets gravity's direction.
    G_concave : float
        Strength of the concave body force (``concave`` only).
    phi_guess : float
        Packing fraction used to size the particle count.
    """

    family = "planar"
    n_types = 3
    #: Steady-state tolerances ``(rtol, atol)`` of the ``mon_*`` monitors.
    monitor_tolerances = {"ke": (0.10, 0.0), "wall_z": (0.0, 0.1)}
    #: Kinetic energy per particle (m G d) below which a gravity chute with walls at rest
    #: counts as jammed (a jammed layer passes the plateau test): the catalog's flowing ones
    #: hold 2.9-69 m G d, the jammed paper-box tilted chute held 3.6e-4.
    jam_ke = 1e-2

    geometry: str = "simple_shear"
    H: float = 20.0
    wall_thickness: float = 2.0
    P_wall: float = 1.0
    V_wall: float = 1.0
    G: float = 0.0
    theta_deg: float = 0.0
    G_concave: float = 0.0
    phi_guess: float = 0.6

    @property
    def name(self) -> str:  # type: ignore[override]
        return self.geometry

    @property
    def area(self) -> float:
        return self.Lx * self.Ly

    @property
    def gravity_vector(self) -> tuple[float, float, float]:
        th = math.radians(self.theta_deg)
        return (math.sin(th), 0.0, -math.cos(th))

    def p_max_estimate(self) -> float:
        g_normal = self.G * max(0.0, math.cos(math.radians(self.theta_deg)))
        return self.P_wall + self.phi_guess * g_normal * self.H

    def wall_inertial_number(self) -> float:
        """Inertial number of the wall's shear, ``(V_wall / H) d / sqrt(P / rho_s)``, at the
        smallest pressure expected between the walls."""
        p_min = self.p_mid_estimate() if self.geometry == "concave" else self.P_wall
        mat = self.material
        return self.V_wall / self.H * mat.d_mean / math.sqrt(p_min / mat.rho_s)

    def p_mid_estimate(self) -> float:
        """Pressure at mid-gap of the concave flow: ``P_wall - phi G_c (H/2)^2 / 2``."""
        return self.P_wall - self.phi_guess * self.G_concave * (0.5 * self.H) ** 2 / 2.0

    def n_particles(self) -> int:
        height = self.H + 2.0 * self.wall_thickness
        return int(round(self.phi_guess * self.area * height / self.mean_particle_volume))

    def validate(self) -> "PlanarShear":
        super().validate()
        if self.geometry not in GEOMETRIES:
            raise SceneError(f"unknown planar geometry {self.geometry!r}; choose from {sorted(GEOMETRIES)}")
        for key in ("H", "wall_thickness", "P_wall", "phi_guess"):
            if not getattr(self, key) > 0:
                raise SceneError(f"{self.name}: {key} must be positive, got {getattr(self, key)!r}")
        for key in ("G", "G_concave", "V_wall"):
            if not getattr(self, key) >= 0:
                raise SceneError(f"{self.name}: {key} must be non-negative, got {getattr(self, key)!r}")
        if self.wall_thickness < self.material.d_max:
            raise SceneError(
                f"{self.name}: wall_thickness = {self.wall_thickness} is thinner than the largest "
                f"particle ({self.material.d_max}); the wall would have holes")
        if self.H < 4.0 * self.material.d_max:
            raise SceneError(
                f"{self.name}: H = {self.H} leaves no room between the walls "
                f"(need at least {4.0 * self.material.d_max} d)")
        if not 0.0 <= self.theta_deg <= 90.0:
            raise SceneError(f"{self.name}: theta_deg must lie in [0, 90], got {self.theta_deg}")
        if self.geometry == "concave" and self.p_mid_estimate() <= 0.2 * self.P_wall:
            raise SceneError(
                f"concave: G_concave = {self.G_concave} pulls the mid-gap pressure down to "
                f"{self.p_mid_estimate():.3g} (P_wall = {self.P_wall}); lower G_concave or raise P_wall")
        if self.wall_inertial_number() > MAX_INERTIAL_NUMBER:
            raise SceneError(
                f"{self.name}: V_wall = {self.V_wall:g} shears the layer at an inertial number "
                f"(V_wall/H) d / sqrt(P/rho_s) = {self.wall_inertial_number():.3g}, above "
                f"{MAX_INERTIAL_NUMBER:g}: a granular gas, not the dense flow these scenes and "
                "their contact stiffness (set at P_wall) are made for")
        if self.wall_crossings_max() > MAX_WALL_CROSSINGS:
            raise SceneError(
                f"{self.name}: V_wall = {self.V_wall:g} moves the top wall across the periodic "
                f"box (Lx = {self.Lx:g}) up to {self.wall_crossings_max():.0f} times over the "
                f"flow (t_steady_max + (n_frames + 1) frame_dt = {self.flow_time_max():g}); "
                f"LAMMPS's image flags count at most {MAX_WALL_CROSSINGS} before the wall loses "
                "atoms: lower n_frames, frame_dt or t_steady_max")
        return self

    def flow_time_max(self) -> float:
        """Longest flow phase plus sampling: the steady-state limit, the wait for the next frame
        time and the frames."""
        return self.t_steady_max + (self.n_frames + 1) * self.frame_dt

    def wall_crossings_max(self) -> float:
        """Most crossings of the periodic x boundary by a top-wall atom over the run (one that
        starts just inside ``x = Lx`` crosses at once)."""
        return self.V_wall * self.flow_time_max() / self.Lx + 1.0

    # ---- phases (see granflow.dem.runner for the order) ---------------------------------
    def jam_threshold(self) -> float | None:
        """``jam_ke`` x m G d for the gravity chutes (walls at rest); None with a moving wall."""
        if self.V_wall != 0.0 or self.G <= 0.0:
            return None
        return self.jam_ke * self.material.mass * self.G * self.material.d_mean

    def settle_gravity(self) -> float:
        """Settling gravity that gives the pile's bottom a pressure of ``p_max_estimate``."""
        return self.p_max_estimate() / (self.phi_guess * self.pile_height())

    def pile_height(self) -> float:
        return self.H + 2.0 * self.wall_thickness

    def commands_after_settle(self, z, radius) -> list[str]:
        """Freeze the settled pile's bottom and top layers into the two walls; the box top
        comes down to the flow's (:meth:`commands_flow_box`).

        The pile's top surface is :func:`~granflow.scenes.base.pile_top`.
        """
        z_top = pile_top(z, radius)
        wt = self.wall_thickness
        return [
            *self.commands_end_settle(),
            f"region bot_band block INF INF INF INF INF {wt:.10g} units box",
            f"region top_band block INF INF INF INF {z_top - wt:.10g} INF units box",
            f"set region bot_band type {BOTTOM}",
            f"set region top_band type {TOP}",
            "region bot_band delete",
            "region top_band delete",
            "velocity all set 0.0 0.0 0.0 units box",
            "set group all omega 0.0 0.0 0.0",
            *self.commands_flow_box(z, radius),
        ]

    def flow_headroom(self) -> float:
        """Half the gap: room for the top wall to rise as the sheared layer dilates."""
        return 0.5 * self.H

    def commands_flow(self) -> list[str]:
        """Groups, driving and monitors of the flow phase (re-issued after a restart).

        The top wall is one rigid body (``fix rigid``) free to translate in z only, pushed down
        with ``P_wall A`` in total (``fix addforce``, whose global vector is the contact force
        on the wall before the push is added); its x velocity stays at ``V_wall``
        (:meth:`commands_start_flow`).  Monitors (``mon_*``) are read for the steady-state test;
        frame globals (``frm_*``) are stored with every frame.
        """
        gx, gy, gz = self.gravity_vector
        fs = self.frame_steps
        cmds = [
            f"group mobile type {MOBILE}",
            f"group bottom type {BOTTOM}",
            f"group top type {TOP}",
            f"neigh_modify exclude type {BOTTOM} {BOTTOM} exclude type {TOP} {TOP} "
            f"exclude type {BOTTOM} {TOP}",
            "fix integ mobile nve/sphere",
            f"variable top_fz equal {-self.P_wall * self.area:.10g}/count(top)",
            "fix top_force top addforce 0.0 0.0 v_top_fz",
            "fix top_rigid top rigid single force * off off on torque * off off off",
            "compute ke mobile ke",
            "variable mon_ke equal c_ke/count(mobile)",
            "variable mon_wall_z equal xcm(top,z)",
            f"fix wall_p all ave/time 1 {fs} {fs} f_top_force[3]",
            f"variable frm_wall_pressure equal f_wall_p/{self.area:.10g}",
            "variable frm_wall_top_z equal xcm(top,z)",
        ]
        if self.G > 0:
            cmds.append(f"fix grav mobile gravity {self.G:.10g} vector {gx:.10g} {gy:.10g} {gz:.10g}")
        if self.geometry == "concave" and self.G_concave > 0:
            cmds += [
                "variable z_mid equal 0.5*(xcm(bottom,z)+xcm(top,z))",
                f"variable f_concave atom mass*{self.G_concave:.10g}*(z-v_z_mid)",
                "fix concave mobile addforce 0.0 0.0 v_f_concave",
            ]
        return cmds

    def commands_start_flow(self) -> list[str]:
        """The top wall starts at ``V_wall`` (its rigid body keeps that x velocity)."""
        return [f"velocity top set {self.V_wall:.10g} 0.0 NULL units box"]
