"""How long a DEM run must average to reach a target standard error, and what it costs.

The estimate rests on measurements of :func:`granflow.convergence.error_against_time` on stored
runs (``granflow/data/error_scaling.json``, written by ``python -m benchmarks convergence``):
for each run its time step, atoms, recorded throughput and warm-up (the steps before sampling),
and for each quantity at a few points its inertial number ``I`` and the fitted law
``SE = A (t / t_ref)^(-1/2)``.  For a target ``SE(q) <= s`` at ``I = I*`` in a scene:

* the measured point of that scene (any run of it) nearest ``I*`` in ``log I`` is the basis;
* averaging time ``t = t_ref (A / s)^2 (a_ref / a)``: the law, with the error of an average over
  a plane (a line, for the chute) falling as the square root of its area ``a = L_x L_y``
  (``L_x``) at the same local state, an assumption where the box differs from the basis run's
  (REPORT.md's box-size section measures it where the catalog has one driving in two boxes);
* steps: the basis run's warm-up time plus ``t``, over the scene's time step;
* core-hours: particles times steps over the basis run's atom-steps per CPU second; on ``N``
  cores the wall time assumes ideal speed-up (measured: 1.94x on 2 MPI ranks, README).

Where the law failed at the basis point (an unresolved window, or a window off the fit by more
than 1.5x), the estimate is printed with that warning: the recorded error is then unreliable,
most often too small, so the time is a lower bound.  Also reported: a free slope more than
:data:`SLOPE_TOLERANCE` from -1/2 (where the error falls slower, the time is too short), a
basis point more than :data:`FAR_DECADES` from the target in ``log10 I``, another scale, another
box.

A target on a Theta exponent of Eqs. 16-17, ``p2_se<VALUE`` (or ``p1``), plans a campaign rather
than a run: it rests on the panel fit refitted as the catalog's planar campaign grew
(``granflow/data/exponent_scaling.json``, written by ``python -m benchmarks p2_campaign``), with
``SE = A C^(-1/2)`` in the campaign's core-hours ``C`` fitted where every panel the campaign
fills is filled.  It asks ``C = (A / s)^2`` core-hours of runs of the catalog's mix, on the
bootstrap-over-runs error (the one that carries the correlation within a run; the least-squares
error, a lower bound, is printed beside it).  Where the law's held-back check missed (the
campaign without its last quarter of core-hours predicting the whole campaign's error), the
planner refuses and names the measured steps instead.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from granflow.convergence import QUANTITIES
from granflow.scenes import planar

#: The committed measurements the planner reads by default.
MEASUREMENTS = Path(__file__).resolve().parent / "data" / "error_scaling.json"
#: The committed campaign measurements of the Theta exponents a p1, p2 target reads.
EXPONENT_MEASUREMENTS = MEASUREMENTS.with_name("exponent_scaling.json")
#: The Theta exponents a target may name, and the coefficient each is the exponent of.
EXPONENTS = {"p1": "mu1", "p2": "mu2"}
#: A free log-log slope this far from -1/2 at the basis point is reported.
SLOPE_TOLERANCE = 0.2
#: A basis point farther than this from the target in log10 I is reported as far.
FAR_DECADES = 0.5

_TARGET = re.compile(r"^\s*(?P<q>\w+?)_se\s*<=?\s*(?P<se>[^@\s]+)\s*@\s*I\s*=\s*(?P<i>\S+)\s*$")
_EXPONENT_TARGET = re.compile(r"^\s*(?P<q>p\d)_se\s*<=?\s*(?P<se>[^@\s]+)\s*$")


@dataclass(frozen=True)
class Target:
    """A target standard error ``se`` of ``quantity`` at inertial number ``inertial``, or of a
    Theta exponent (:data:`EXPONENTS`, then ``inertial`` is None)."""

    quantity: str
    se: float
    inertial: float | None = None

    @property
    def exponent(self) -> bool:
        """Whether the target is a Theta exponent's, planned as a campaign."""
        return self.quantity in EXPONENTS


def _positive(value: str, what: str, text: str) -> float:
    try:
        number = float(value)
    except ValueError:
        raise ValueError(f"--target: {text!r} has a value that is not a number") from None
    if not (number > 0 and math.isfinite(number)):
        raise ValueError(f"--target: {what} must be positive and finite, got {number}")
    return number


def parse_target(text: str) -> Target:
    """``QUANTITY_se<VALUE@I=VALUE`` (``<=`` too), QUANTITY one of ``v_x``, ``P``, ``mu``,
    ``Theta``, e.g. ``mu_se<0.005@I=1e-3``; or ``p2_se<VALUE`` (``p1`` too), a Theta exponent's
    error after a campaign, e.g. ``p2_se<0.04``.

    Raises
    ------
    ValueError
        Naming ``--target`` and what is wrong.
    """
    m = _EXPONENT_TARGET.match(text)
    if m is not None:
        if m["q"] not in EXPONENTS:
            raise ValueError(f"--target: unknown exponent {m['q']!r}; choose from "
                             f"{', '.join(EXPONENTS)}")
        return Target(m["q"], _positive(m["se"], "the standard error", text))
    m = _TARGET.match(text)
    if m is None:
        raise ValueError(f"--target: expected QUANTITY_se<VALUE@I=VALUE (e.g. mu_se<0.005@I=1e-3)"
                         f" or p2_se<VALUE (e.g. p2_se<0.04), got {text!r}")
    if m["q"] not in QUANTITIES:
        raise ValueError(f"--target: unknown quantity {m['q']!r}; choose from "
                         f"{', '.join(QUANTITIES)}")
    return Target(m["q"], _positive(m["se"], "the standard error", text),
                  _positive(m["i"], "I", text))


def load_measurements(path=None) -> list[dict]:
    """The measured runs (default :data:`MEASUREMENTS`).

    Raises
    ------
    ValueError
        If the file holds no ``runs`` list.
    """
    return _load(MEASUREMENTS if path is None else path, "runs", list,
                 "measured runs (a 'runs' list)")


def _load(path, key: str, kind: type, what: str):
    """The non-empty ``key`` of the JSON file ``path``, of type ``kind``; else ValueError
    saying the file holds no ``what``."""
    value = json.loads(Path(path).read_text()).get(key)
    if not isinstance(value, kind) or not value:
        raise ValueError(f"{path}: no {what} in the file")
    return value


def measurement_record(label: str, result, attrs: dict) -> dict:
    """One run's entry of the measurements file from its
    :func:`granflow.convergence.error_against_time` ``result`` and trajectory ``attrs``."""
    scene = str(attrs.get("scene", ""))
    area = averaging_area(float(attrs["Lx"]), float(attrs.get("Ly", "nan")),
                          chute=scene not in planar.GEOMETRIES)
    full = result.isel(window=-1)
    quantities = {}
    for q in QUANTITIES:
        r = full.sel(quantity=q)
        quantities[q] = [
            {"z": float(r.z[k]), **({"y": float(r.y[k])} if "y" in r.coords else {}),
             "I": float(r.I[k]), "se": float(r.se[k]), "resolved": bool(r.se_resolved[k]),
             "amplitude": float(r.se_fit_amplitude[k]), "exponent": float(r.se_fit_exponent[k]),
             "residual": float(r.se_fit_residual[k]), "ok": bool(r.se_fit_ok[k])}
            for k in range(r.sizes["point"])]
    return {"label": label, "scene": scene, "scale": str(attrs.get("scale", "")), "area": area,
            "t_ref": float(full.averaging_time), "n_frames": int(full.n_frames),
            "warmup_time": float(attrs.get("sample_start_step", 0)) * result.attrs["dt"],
            "dt": result.attrs["dt"], "atoms": result.attrs["atoms"],
            "atom_steps_per_cpu_s": result.attrs["atom_steps_per_cpu_s"],
            "throughput_source": result.attrs["throughput_source"], "quantities": quantities}


def basis_point(runs: list[dict], scene: str, target: Target) -> tuple[dict, dict]:
    """The run and point of ``scene`` whose ``I`` is nearest the target's in ``log I``.

    Raises
    ------
    ValueError
        If no run of ``scene`` was measured (naming the measured scenes).
    """
    candidates = [(run, p) for run in runs if run["scene"] == scene
                  for p in run["quantities"][target.quantity]]
    if not candidates:
        measured = sorted({run["scene"] for run in runs})
        raise ValueError(f"scene {scene!r}: no measured run to plan from; measured: "
                         f"{', '.join(measured)}")
    return min(candidates, key=lambda rp: abs(math.log(rp[1]["I"] / target.inertial)))


def averaging_area(Lx: float, Ly: float, chute: bool) -> float:
    """The area an average covers: ``L_x L_y`` of a plane, ``L_x`` of the chute's line."""
    return Lx if chute else Lx * Ly


@dataclass(frozen=True)
class Plan:
    """An estimate and what it rests on (:func:`plan`): the basis run and its point's I, and
    the basis and warnings as sentences."""

    basis_run: str
    basis_inertial: float
    averaging_time: float
    steps: int
    particles: int
    core_hours: float
    n_cores: int
    basis: list[str]
    warnings: list[str]

    def lines(self) -> list[str]:
        """The estimate as printed by ``granflow plan``."""
        out = [f"averaging time   {self.averaging_time:.4g} (simulated time units)",
               f"steps            {self.steps:.4g} (warm-up and averaging)",
               f"particles        {self.particles}",
               f"core-hours       {self.core_hours:.4g} (wall time on 1 core: "
               f"{self.core_hours:.4g} h)"]
        if self.n_cores > 1:
            out.append(f"wall time        {self.core_hours / self.n_cores:.3g} h on "
                       f"{self.n_cores} cores")
        out += [
               "rests on:"]
        out += [f"  - {b}" for b in self.basis]
        out += [f"warning: {w}" for w in self.warnings]
        return out


def predicted_se(point: dict, t_ref: float, time: float, area_ratio: float = 1.0) -> float:
    """The law's error after averaging ``time`` over ``area_ratio`` times the basis area."""
    return point["amplitude"] * math.sqrt(t_ref / (time * area_ratio))


def plan(scene, target: Target, runs: list[dict], n_cores: int = 1) -> Plan:
    """Estimate averaging time, steps, particles and core-hours for ``target`` in ``scene``
    (a :class:`granflow.scenes.Scene`) from the measured ``runs`` (module docstring).

    Raises
    ------
    ValueError
        For ``n_cores < 1``, no measured run of the scene, or a basis point without a fitted
        amplitude (no resolved window at all).
    """
    if n_cores < 1:
        raise ValueError(f"--cores: need at least one core, got {n_cores}")
    run, point = basis_point(runs, scene.name, target)
    if not (point["amplitude"] > 0):
        raise ValueError(f"scene {scene.name!r}: the nearest measured point to I = "
                         f"{target.inertial:g} ({run['label']}, I = {point['I']:.3g}) resolved "
                         f"no window of {target.quantity}: nothing to extrapolate")
    area_ratio = averaging_area(scene.Lx, scene.Ly, scene.family == "chute") / run["area"]
    t = run["t_ref"] * (point["amplitude"] / target.se) ** 2 / area_ratio
    steps = int(math.ceil((run["warmup_time"] + t) / scene.dt))
    particles = scene.n_particles()
    core_hours = particles * steps / run["atom_steps_per_cpu_s"] / 3600.0
    decades = abs(math.log10(point["I"] / target.inertial))
    basis = [f"{target.quantity} at I = {point['I']:.3g} (z = {point['z']:g}) of run "
             f"{run['label']}: SE {point['se']:.3g} over its {run['t_ref']:.4g}-unit window, "
             f"law SE = {point['amplitude']:.3g} (t / {run['t_ref']:.4g})^-1/2, free slope "
             f"{point['exponent']:.2f}, largest window off the law {point['residual']:.2f}x",
             f"throughput {run['atom_steps_per_cpu_s']:.3g} atom-steps per CPU s of "
             f"{run['label']} ({run['throughput_source']})",
             f"warm-up {run['warmup_time']:.4g} time units (settle and flow to steady) of "
             f"{run['label']}; time step {scene.dt:.4g} and {particles} particles of the scene",
             f"{n_cores} cores: ideal speed-up assumed (measured 1.94x on 2 MPI ranks)"]
    if scene.family == "chute":
        basis.append("the chute's error without the y -> -y mirror average (the catalog's "
                     "mirrored fields average twice the material)")
    warnings = []
    if not point["ok"]:
        warnings.append("the law fails at the basis point (unresolved or off the fit): the "
                        "time is unreliable, most likely a lower bound")
    if abs(point["exponent"] + 0.5) > SLOPE_TOLERANCE:
        warnings.append(f"the error fell as t^{point['exponent']:.2f} over the basis run's "
                        f"windows, not t^-0.5: where it falls slower the time is too short")
    if decades > FAR_DECADES:
        warnings.append(f"the basis point is {decades:.1f} decades of I from the target")
    if run.get("scale") and run["scale"] != scene.scale:
        warnings.append(f"the basis run is at scale {run['scale']!r}, the scene at "
                        f"{scene.scale!r}: its stiffness and time step differ, its throughput "
                        f"and warm-up are assumed to carry over")
    if not math.isclose(area_ratio, 1.0):
        warnings.append(f"the box's averaging area is {area_ratio:.3g}x the basis run's: "
                        f"SE ~ area^-1/2 assumed (measured only where REPORT.md's box-size "
                        f"section has runs in two boxes)")
    return Plan(run["label"], point["I"], t, steps, particles, core_hours, n_cores, basis,
                warnings)


def load_exponent_measurements(path=None) -> dict:
    """The campaign measurements of the Theta exponents (default :data:`EXPONENT_MEASUREMENTS`),
    by exponent.

    Raises
    ------
    ValueError
        If the file holds no ``exponents`` mapping.
    """
    return _load(EXPONENT_MEASUREMENTS if path is None else path, "exponents", dict,
                 "measured exponents (an 'exponents' mapping)")


@dataclass(frozen=True)
class CampaignPlan:
    """The core-hours a campaign of the catalog's mix needs for an exponent's target
    (:func:`plan_exponent`), and what the estimate rests on."""

    exponent: str
    core_hours: float
    measured_core_hours: float
    n_cores: int
    basis: list[str]
    warnings: list[str]

    def lines(self) -> list[str]:
        """The estimate as printed by ``granflow plan``."""
        more = self.core_hours - self.measured_core_hours
        out = [f"core-hours       {self.core_hours:.4g} (the whole campaign, runs of the "
               "catalog's mix)",
               f"more core-hours  {max(more, 0.0):.4g} beyond the catalog's "
               f"{self.measured_core_hours:.4g}"]
        if self.n_cores > 1:
            out.append(f"wall time        {max(more, 0.0) / self.n_cores:.3g} h more on "
                       f"{self.n_cores} cores")
        out += ["rests on:"] + [f"  - {b}" for b in self.basis]
        return out + [f"warning: {w}" for w in self.warnings]


def _steps(measured: dict) -> str:
    """The rows where the campaign filled a panel, as a sentence's list."""
    rows, last = [], 0
    for row in measured["steps"]:
        if row["filled"] > last:
            rows.append(f"SE {row['boot_se']:.2g} (OLS {row['se']:.2g}) at {row['runs']} runs, "
                        f"{row['core_hours']:.3g} core-hours, {row['filled']} panels filled")
            last = row["filled"]
    return "; ".join(rows)


def plan_exponent(target: Target, exponents: dict, n_cores: int = 1) -> CampaignPlan:
    """Estimate the core-hours of runs of the catalog's mix for ``target`` on a Theta exponent
    from the measured campaign ``exponents`` (module docstring).

    Raises
    ------
    ValueError
        For ``n_cores < 1``, an exponent not measured, or a law whose held-back check missed
        (naming the ratios and the measured steps).
    """
    if n_cores < 1:
        raise ValueError(f"--cores: need at least one core, got {n_cores}")
    if target.quantity not in exponents:
        raise ValueError(f"exponent {target.quantity!r} was not measured; measured: "
                         f"{', '.join(sorted(exponents))}")
    m = exponents[target.quantity]
    boot, ols = m["boot"], m["ols"]
    missed = [e["held_back"]["reason"] if "reason" in e["held_back"] else
              f"{name} predicted {e['held_back']['ratio']:.2f}x the measured {e['se']:.3g}"
              for name, e in (("bootstrap", boot), ("OLS", ols)) if not e["held_back"]["ok"]]
    if missed:
        raise ValueError(
            f"{target.quantity}_se: no estimate: SE = A C^-1/2 failed its held-back check (from the "
            f"campaign without its last {m['held_back_fraction']:.0%} of core-hours: "
            f"{'; '.join(missed)}, tolerance {m['tolerance']:g}x); the error falls in steps as "
            f"panels fill, measured: {_steps(m)}")
    hours = (boot["amplitude"] / target.se) ** 2
    held = boot["held_back"]
    basis = [f"{target.quantity} = {m['p']:.3g} +- {boot['se']:.3g} (bootstrap over runs; OLS "
             f"+- {ols['se']:.3g}) from the catalog's {m['runs']} planar runs, "
             f"{m['core_hours']:.4g} core-hours, in the order they were made",
             f"law SE = {boot['amplitude']:.3g} C^-1/2 (C in core-hours), fitted from run "
             f"{m['fit_from_runs']} ({m['fit_from_core_hours']:.3g} core-hours) on, where the "
             f"{m['filled']} panels the campaign fills are filled; free slope "
             f"{boot['free_slope']:.2f}, largest row off the law {boot['worst']:.2f}x",
             f"held-back: the first {held['runs_held']} runs ({held['core_hours_held']:.3g} "
             f"core-hours) predicted {held['predicted']:.3g}, measured {held['measured']:.3g} "
             f"({held['ratio']:.2f}x; OLS {ols['held_back']['ratio']:.2f}x)",
             f"with the OLS error (a lower bound) the law asks {(ols['amplitude'] / target.se) ** 2:.4g}"
             " core-hours",
             f"{n_cores} cores: ideal speed-up assumed"]
    warnings = []
    if hours <= m["core_hours"]:
        warnings.append(f"the catalog's campaign already reaches it: SE {boot['se']:.3g} after "
                        f"{m['core_hours']:.4g} core-hours")
    for name, e in (("bootstrap", boot), ("OLS", ols)):
        if abs(e["free_slope"] + 0.5) > SLOPE_TOLERANCE and e["se"] > target.se:
            at_slope = (m["core_hours"] * (target.se / e["se"]) ** (1.0 / e["free_slope"])
                        if e["free_slope"] < 0 else math.inf)
            warnings.append(f"the {name} error fell as C^{e['free_slope']:.2f}, not C^-0.5: "
                            f"at that slope it asks {at_slope:.4g} core-hours")
    flat = held["span"] ** -0.5
    if flat >= 1.0 / m["tolerance"]:
        warnings.append(f"the held-back check extrapolates only {held['span']:.2f}x in "
                        f"core-hours: an error that did not fall at all would have passed it "
                        f"too ({flat:.2f}x)")
    orders = m.get("other_orders")
    if orders:
        slope = orders["free_slope_percentiles"]
        warnings.append(f"in {orders['orders']} random orders of the same runs the held-back "
                        f"check was possible in {orders['checked']}, passed in "
                        f"{orders['passed']}, and an error that did not fall at all would have "
                        f"passed in {orders['flat_would_pass']}; the OLS free slope spread "
                        f"{slope['10']:.2f} to {slope['90']:.2f} (10 to 90 %)")
    unfilled = [f"{i:g}" for i, n in zip(m["I_star"], m["count"]) if n < 3]
    if unfilled:
        warnings.append(f"panels I* = {', '.join(unfilled)} hold fewer than 3 points: runs "
                        "that fill one step the error rather than follow the law")
    return CampaignPlan(target.quantity, hours, m["core_hours"], n_cores, basis, warnings)
