"""The rough-walled inclined chute of Section 3.1 (Fig. 10).

Periodic in x and y, ``L_y = 40 d``; particles whose centre lies below ``z = 3 d`` are frozen and
form the rough base; the top is a free surface.  Gravity is
``G (sin(theta) x_hat - cos(theta) z_hat)`` in the middle zone ``|y| < 10 d`` and
``G (-sin(theta) x_hat - cos(theta) z_hat)`` outside, so ``v_x`` and ``v_y`` vanish at
``y = +-10 d`` without side walls.

The flow is invariant in x, so a shorter periodic ``L_x`` is legitimate at a smaller scale; the
amount of material per unit area (``particles_per_area``; the paper's 131,566 particles over
120 d x 40 d is 27.4 per d^2) sets the depth and is kept at ``quick`` scale.  The base is frozen
from a randomly inserted, settled pile: a nearly ordered base lets the flow slip and accelerate
without bound (PHYSICS.md section 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granflow.scenes.base import Scene, SceneError

MOBILE, BASE = 1, 2
PAPER_PARTICLES_PER_AREA = 131566 / (120.0 * 40.0)
ANGLES_TAN = (0.47, 0.50, 0.55, 0.60)
#: Steepest slope accepted: dense flows of frictional spheres keep sigma_xz/P below about 0.7.
MAX_TAN_THETA = 1.0


@dataclass(frozen=True)
class InclinedChute(Scene):
    """Rough-walled inclined chute with +x / -x gravity zones.

    Parameters
    ----------
    tan_theta : float
        Tangent of the inclination; the paper's are 0.47, 0.50, 0.55, 0.60.
    G : float
        Gravity magnitude (the unit of acceleration).
    particles_per_area : float
        Particles (frozen base included) per d^2 of the x-y plane.
    base_height : float
        Particles with centre below this height are frozen.
    zone_half_width : float
        Half-width of the +x gravity zone.
    phi_guess : float
        Packing fraction used to estimate the depth and the largest pressure.
    """

    name = "inclined_chute"
    family = "chute"
    #: Steady-state tolerances ``(rtol, atol)`` of the ``mon_*`` monitors.
    monitor_tolerances = {"ke": (0.10, 0.0), "vx_middle": (0.05, 0.005)}
    #: Kinetic energy per particle (m G d) below which the chute counts as jammed: the
    #: catalog's slowest flowing chute (tan 0.47, mostly creeping) holds 3.3e-3, a tiny chute
    #: at tan 0.1 at rest 3e-7.
    jam_ke = 1e-4

    Ly: float = 40.0
    tan_theta: float = 0.60
    G: float = 1.0
    particles_per_area: float = PAPER_PARTICLES_PER_AREA
    base_height: float = 3.0
    zone_half_width: float = 10.0
    phi_guess: float = 0.6

    @property
    def theta(self) -> float:
        return math.atan(self.tan_theta)

    @property
    def depth_estimate(self) -> float:
        return self.particles_per_area * self.mean_particle_volume / self.phi_guess

    def p_max_estimate(self) -> float:
        return self.phi_guess * self.G * math.cos(self.theta) * self.depth_estimate

    def n_particles(self) -> int:
        return int(round(self.particles_per_area * self.Lx * self.Ly))

    def validate(self) -> "InclinedChute":
        super().validate()
        if not self.tan_theta > 0 or not math.isfinite(self.tan_theta):
            raise SceneError(
                f"inclined_chute: tan_theta = {self.tan_theta} gives an angle outside (0, 90) deg")
        if self.tan_theta >= MAX_TAN_THETA:
            raise SceneError(
                f"inclined_chute: tan_theta = {self.tan_theta} is steeper than any steady flow: "
                "a dense granular layer cannot mobilise an effective friction sigma_xz/P near "
                f"{MAX_TAN_THETA:g}, so it accelerates without bound and never reaches a steady "
                "state (the paper's flows are 0.47-0.60)")
        for key in ("G", "particles_per_area", "base_height", "zone_half_width", "phi_guess"):
            if not getattr(self, key) > 0:
                raise SceneError(f"inclined_chute: {key} must be positive, got {getattr(self, key)!r}")
        if not self.zone_half_width < 0.5 * self.Ly:
            raise SceneError(
                f"inclined_chute: zone_half_width = {self.zone_half_width} leaves no outer zone "
                f"in Ly = {self.Ly}")
        if self.depth_estimate < self.base_height + 4.0 * self.material.d_max:
            raise SceneError(
                f"inclined_chute: particles_per_area = {self.particles_per_area} gives a pile of "
                f"about {self.depth_estimate:.1f} d, too shallow above the {self.base_height} d base")
        return self

    @property
    def ylo(self) -> float:
        return -0.5 * self.Ly

    def jam_threshold(self) -> float:
        """``jam_ke`` x m G d: only gravity drives the chute."""
        return self.jam_ke * self.material.mass * self.G * self.material.d_mean

    def settle_gravity(self) -> float:
        return self.G

    def pile_height(self) -> float:
        return self.depth_estimate

    def commands_after_settle(self, z, radius) -> list[str]:
        """Freeze every particle with centre below ``base_height``; the box top comes down to
        the flow's (:meth:`commands_flow_box`)."""
        return [
            *self.commands_end_settle(),
            f"region base_band block INF INF INF INF INF {self.base_height:.10g} units box",
            f"set region base_band type {BASE}",
            "region base_band delete",
            "velocity all set 0.0 0.0 0.0 units box",
            "set group all omega 0.0 0.0 0.0",
            *self.commands_flow_box(z, radius),
        ]

    def commands_gravity(self) -> list[str]:
        """Zone gravity on the mobile particles: ``fix gravity`` per zone on dynamic groups.

        The groups are re-evaluated at every step from the positions the forces are computed at
        (``fix group`` in ``post_integrate``), and the middle zone's region is bounded by the
        doubles next to ``-w`` and ``w``, so that it holds exactly ``|y| < w``; the outer zone is
        its complement.  Each force component then gets one product ``m * (+-g)``, the same
        force to the last bit as :meth:`commands_gravity_variable`.
        """
        gs, gc, w = self._gravity_parts()
        inner = math.nextafter(w, 0.0)
        return [
            f"region zone_middle block INF INF {-inner!r} {inner!r} INF INF units box",
            f"region zone_outer block INF INF {-inner!r} {inner!r} INF INF side out units box",
            "group zone_middle dynamic mobile region zone_middle every 1",
            "group zone_outer dynamic mobile region zone_outer every 1",
            f"fix grav_z mobile gravity {gc:.10g} vector 0 0 -1",
            f"fix grav_middle zone_middle gravity {gs:.10g} vector 1 0 0",
            f"fix grav_outer zone_outer gravity {gs:.10g} vector -1 0 0",
        ]

    def commands_gravity_variable(self) -> list[str]:
        """The zone gravity of :meth:`commands_gravity` as atom-style variables, evaluated for
        every atom at every step: the reference of the equivalence test and the slower
        formulation of the DEM benchmark's comparison."""
        gs, gc, w = self._gravity_parts()
        return [
            f"variable g_x atom mass*{gs:.10g}*(2*(abs(y)<{w:.10g})-1)",
            f"variable g_z atom -mass*{gc:.10g}",
            "fix grav mobile addforce v_g_x 0.0 v_g_z",
        ]

    def _gravity_parts(self) -> tuple[float, float, float]:
        return self.G * math.sin(self.theta), self.G * math.cos(self.theta), self.zone_half_width

    def flow_headroom(self) -> float:
        """One depth of the pile: room for grains that leap off the free surface."""
        return self.depth_estimate

    def commands_flow(self) -> list[str]:
        """Gravity zones and monitors (re-issued after a restart)."""
        w = self.zone_half_width
        return [
            f"group mobile type {MOBILE}",
            f"group base type {BASE}",
            f"neigh_modify exclude type {BASE} {BASE}",
            "fix integ mobile nve/sphere",
            *self.commands_gravity(),
            "compute ke mobile ke",
            "variable mon_ke equal c_ke/count(mobile)",
            f"variable vx_middle atom vx*(abs(y)<{w:.10g})",
            "compute vx_middle mobile reduce sum v_vx_middle",
            f"variable mon_vx_middle equal c_vx_middle/count(mobile)*{self.Ly / (2 * w):.10g}",
        ]
