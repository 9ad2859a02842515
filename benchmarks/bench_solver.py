"""Chute solver: run time against error for the steady and projection solvers, cost growth and
the regularisation study; the numerical-stability sweep is ``bench_stability``.

Run: ``python -m benchmarks solver`` (about 75 cpu-minutes on one core, mostly the projection
march: on 40 x 80 and 80 x 160 it runs within a wall-time budget, whose end gives a lower bound
on its time to equal error).  Problem: the SYNTHETIC chute of
``granflow.solver.problems.synthetic_chute`` at tan(theta) = 0.60 (no DEM chute data exist yet).
Errors are relative L2 norms over the cells against the 80 x 160 steady solution at the same
regularisation (discretisation plus iteration error), interpolated bilinearly onto each grid;
``e_v`` uses (v_x, v_y, v_z) together, ``e_t`` the transverse (v_y, v_z) alone; ``e_v,total``
is against the 80 x 160 solution at the smallest regularisation (adds the regularisation error).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from granflow.solver.api import build_problem, initial_state
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.projection import solve_projection
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady

OUT = Path(__file__).resolve().parent / "out"
ANGLE = 0.60
GRIDS = ((10, 20), (20, 40), (40, 80), (80, 160))
REGS = (1e-1, 1e-2, 1e-3)
#: (grid, gdot_reg) -> wall-time budget (s) of the projection march
PROJECTION = {((10, 20), 1e-1): 300.0, ((20, 40), 1e-1): 600.0, ((40, 80), 1e-1): 3000.0,
              ((80, 160), 1e-1): 600.0, ((10, 20), 1e-2): 300.0}
STUDY_REGS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
INPUTS = synthetic_chute(ANGLE)


def _problem(grid, reg):
    return build_problem(INPUTS, ANGLE, SolverSettings(ny=grid[0], nz=grid[1], gdot_reg=reg))


class _Reference:
    """The finest steady solution, interpolated onto any grid's cells."""

    def __init__(self, prob, u):
        g = prob.grid
        # extend by the boundary rows so cell centres of coarse grids are inside
        y = np.concatenate([[0.0], g.y, [g.y_max]])
        z = np.concatenate([[g.z_min], g.z, [g.z_max]])
        ue = np.pad(u, ((0, 0), (1, 1), (1, 1)), mode="edge")
        self.interp = [RegularGridInterpolator((y, z), ue[i]) for i in range(4)]

    def on(self, prob):
        pts = np.stack(prob.grid.points("c"), axis=-1)
        return np.array([f(pts) for f in self.interp])

    @staticmethod
    def errors(u, ref):
        ev = np.sqrt(np.sum((u[:3] - ref[:3]) ** 2) / np.sum(ref[:3] ** 2))
        et = np.sqrt(np.sum((u[1:3] - ref[1:3]) ** 2) / np.sum(ref[1:3] ** 2))
        ep = np.max(np.abs(u[3] - ref[3])) / np.mean(ref[3][:, 0])
        return float(ev), float(et), float(ep)


def _steady_levels(grid, regs):
    """One continuation per grid; the cumulative time to each level is that level's cost."""
    prob = _problem(grid, min(regs))
    levels = {}

    def keep(reg, u, t):  # key by the nominal regularisation (continuation levels are geomspace)
        nominal = min(regs, key=lambda r: abs(np.log(r / reg)))
        levels[nominal] = (u.copy(), t)

    solve_steady(prob, initial_state(prob), reg_start=max(regs), level_callback=keep)
    return prob, levels


def _fit(ns, ts):
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0]) if len(ns) > 1 else float("nan")


def run() -> str:
    OUT.mkdir(exist_ok=True)
    t_start = time.perf_counter()
    steady = {g: _steady_levels(g, REGS) for g in GRIDS}
    fprob, flev = steady[GRIDS[-1]]
    refs = {reg: _Reference(fprob, flev[reg][0]) for reg in REGS}
    best = refs[min(REGS)]
    rows = []
    for g in GRIDS:
        prob, lev = steady[g]
        for reg in REGS:
            u, t = lev[reg]
            rows.append(("steady", g, reg, t, *refs[reg].errors(u, refs[reg].on(prob)),
                         best.errors(u, best.on(prob))[0], "converged (1e-9)"))
    # projection at the largest regularisation: march until its error matches the steady one
    for (g, reg), budget in PROJECTION.items():
        prob = _problem(g, reg)
        ref = refs[reg]
        r = ref.on(prob)
        target = next(x for x in rows if x[0] == "steady" and x[1] == g and x[2] == reg)

        def cb(n, u, t, r=r, target=target, ref=ref):
            ev, et, _ = ref.errors(u, r)
            return ev <= 1.02 * target[4] and et <= 1.02 * target[5]

        try:
            u, info = solve_projection(prob, initial_state(prob), tol=1e-12, callback=cb,
                                       max_wall_time=budget, check_every=200)
            note = f"e_v and e_t within 2% of steady after {info['iterations']} steps"
            t = info["wall_time"]
        except SolverDivergence as exc:
            u, t = exc.state, budget
            note = f"budget reached ({exc.info['iteration']} steps): time is a lower bound"
        rows.append(("projection", g, reg, t, *ref.errors(u, r),
                     best.errors(u, best.on(prob))[0], note))
    table = ["| solver | grid | gdot_reg | time (s) | e_v | e_t | max dP / P_bottom | e_v,total | note |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s, g, reg, t, ev, et, ep, etot, note in rows:
        ref_row = s == "steady" and g == GRIDS[-1]
        errs = "reference | - | -" if ref_row else f"{ev:.2e} | {et:.2e} | {ep:.2e}"
        table.append(f"| {s} | {g[0]}x{g[1]} | {reg:g} | {t:.3g} | {errs} | {etot:.2e} | {note} |")
    speed = []
    for g, reg in PROJECTION:
        tp = next(x for x in rows if x[0] == "projection" and x[1] == g and x[2] == reg)
        ts = next(x for x in rows if x[0] == "steady" and x[1] == g and x[2] == reg)
        speed.append(f"| {g[0]}x{g[1]} | {reg:g} | {ts[3]:.3g} | {tp[3]:.3g} | "
                     f"{tp[3] / ts[3]:.0f}x{' (lower bound)' if 'lower' in tp[8] else ''} | "
                     f"{'reference' if g == GRIDS[-1] else f'{ts[4]:.2e}'} / {tp[4]:.2e} |")
    ns = [g[0] * g[1] for g in GRIDS]
    exp_steady = {reg: _fit(ns, [steady[g][1][reg][1] for g in GRIDS]) for reg in REGS}
    reached = [x for x in rows if x[0] == "projection" and x[2] == REGS[0] and "lower" not in x[8]]
    exp_proj = _fit([x[1][0] * x[1][1] for x in reached], [x[3] for x in reached])
    _plot(rows)
    study = _regularisation_study()
    return "\n".join([
        "## Chute cross-section solver",
        "",
        (f"SYNTHETIC chute inputs (`granflow.solver.problems.synthetic_chute`), tan(theta) = {ANGLE}, "
        "second-order variant with the paper's parameter functions.  Errors against the 80x160 "
        "steady solution at the same gdot_reg: `e_v` relative L2 of (v_x, v_y, v_z), `e_t` of "
        "(v_y, v_z), pressure error over the mean bottom pressure; `e_v,total` against the 80x160 "
        f"solution at gdot_reg = {min(REGS):g} (adds the regularisation error).  Steady times are cumulative "
        "along one continuation (0.1 -> 0.01 -> 0.001), i.e. the cost of solving at that "
        "gdot_reg.  The projection march runs at the largest regularisation on every grid and at "
        "0.01 on the coarsest, each within a wall-time budget: its explicit viscous step scales "
        "like h^2 gdot_reg / P, so finer grids or smaller regularisations take hours; where the "
        "budget ends the march, its time is a lower bound and its error is the one it had then."),
        "",
        *table,
        "",
        ("Speed-up of steady over projection at equal error (same grid and regularisation: both "
        "converge to the same discrete solution; the projection is stopped when its e_v and e_t "
        "are within 2 % of the steady ones):"),
        "",
        "| grid | gdot_reg | steady (s) | projection (s) | speed-up | e_v steady / projection |",
        "|---|---|---|---|---|---|",
        *speed,
        "",
        "Cost growth, time ~ N^p with N = ny nz: steady p = "
        + ", ".join(f"{exp_steady[r]:.2f} (gdot_reg {r:g})" for r in REGS)
        + f"; projection p = {exp_proj:.2f} ({len(reached)} grids that reached equal error, "
        "gdot_reg 0.1; theory 2: dt ~ h^2 and cost per step ~ N).",
        "",
        "Plot: `benchmarks/out/solver_time_vs_error.png`.",
        "",
        "### Regularisation study (20x40, one continuation)",
        "",
        "| gdot_reg | max v_x | max transverse speed | P(y=0, z_min cell) | max change of v vs previous level |",
        "|---|---|---|---|---|",
        *study,
        "",
        f"Total benchmark {time.perf_counter() - t_start:.0f} s.",
    ])


def _regularisation_study():
    _, lev = _steady_levels((20, 40), STUDY_REGS)
    out, prev = [], None
    for reg in STUDY_REGS:
        u, _ = lev[reg]
        change = "" if prev is None else f"{np.max(np.abs(u[:3] - prev[:3])):.2e}"
        out.append(f"| {reg:g} | {np.max(u[0]):.4f} | {np.max(np.hypot(u[1], u[2])):.4f} | "
                   f"{u[3][0, 0]:.4f} | {change} |")
        prev = u
    return out


def _plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for solver, marker in (("steady", "o"), ("projection", "s")):
        for reg in REGS:
            pts = [(x[3], x[4]) for x in rows if x[0] == solver and x[2] == reg and x[4] > 0]
            if pts:
                t, e = zip(*pts)
                ax.loglog(t, e, marker=marker, ls="-", label=f"{solver}, gdot_reg {reg:g}")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("relative L2 error of v vs 80x160 steady (same gdot_reg)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "solver_time_vs_error.png", dpi=120, metadata={"Software": None})
    plt.close(fig)
