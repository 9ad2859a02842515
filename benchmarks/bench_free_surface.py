"""Free-surface mode of the steady solver: run time against error of the surface h(y).

Run: ``python -m benchmarks free_surface`` (about a cpu-minute).  Problem: the
constant-coefficient second-order fluid in the open channel of
``granflow.solver.problems.second_order_fluid`` (10 d x 10 d half channel, no-slip wall at
y = 10 d, tan(theta) = 0.5, eta = 5, rho = 0.6) with ``k = alpha2 + 2 alpha3 = +-0.125``,
alpha3 = 0.  ``e_theory``: the part of ``h - mean(h)`` odd in k against the first-order theory
``delta h = -k (a^2/2 - s w) / (rho G cos theta) + c`` (relative to its peak-to-peak), rms and
max over the columns; ``e_fine``: the k = +0.125 surface against the 64 x 64 one, interpolated
linearly onto each grid's columns (rms over the peak-to-peak).  Times are medians of three solves
(one on 64 x 64) from the flat hydrostatic state, beside the flat-top solve of the same fluid.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np

from granflow.solver import surface
from granflow.solver.api import initial_state
from granflow.solver.problems import second_order_fluid
from granflow.solver.steady import solve_steady

K = 0.125
GRIDS = (8, 16, 32, 64)


def _timed(repeats, fn, *args):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def _surface(n, k):
    prob = replace(second_order_fluid.problem(n, n, alpha2=k, alpha3=0.0), free_surface=True)
    x, info = solve_steady(prob, surface.initial_state(prob, initial_state(prob)))
    h = surface.split(x)[1]
    return prob, h - h.mean(), info


def _odd_part_error(prob, h_plus, h_minus) -> np.ndarray:
    """The part of the surface odd in k less the first-order theory, over the theory's
    peak-to-peak, at the columns."""
    theory = second_order_fluid.first_order_surface(prob)
    return (0.5 * (h_plus - h_minus) - theory) / np.ptp(theory)


def _odd_part_rms(n, k):
    """e_theory rms of the surfaces at +-k on an n x n grid."""
    prob, h_plus, _ = _surface(n, k)
    _, h_minus, _ = _surface(n, -k)
    return float(np.sqrt(np.mean(_odd_part_error(prob, h_plus, h_minus) ** 2)))


def run() -> str:
    load = os.getloadavg()[0]
    rows = {}
    for n in GRIDS:
        repeats = 1 if n == GRIDS[-1] else 3
        t_free, (prob, h_plus, info) = _timed(repeats, _surface, n, K)
        _, h_minus, _ = _surface(n, -K)
        flat = second_order_fluid.problem(n, n, alpha2=K, alpha3=0.0)
        t_flat, _ = _timed(repeats, solve_steady, flat, initial_state(flat))
        odd = _odd_part_error(prob, h_plus, h_minus)
        rows[n] = {"y": prob.grid.y, "h": h_plus, "t_free": t_free, "t_flat": t_flat,
                   "iterations": info["iterations"], "rms": np.sqrt(np.mean(odd**2)),
                   "max": np.max(np.abs(odd))}
    fine = rows[GRIDS[-1]]
    lines = [
        "## Chute solver: free surface, run time against error",
        "",
        __doc__.split("\n\n", 1)[1].replace("\n", " ").strip(),
        f"Load average at the start: {load:.1f} on {os.cpu_count()} cores (shared with other jobs).",
        "",
        "| grid | free-surface solve (s) | Newton steps | flat-top solve (s) | e_theory rms | "
        "e_theory max | e_fine rms |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, r in rows.items():
        e_fine = (np.sqrt(np.mean((np.interp(r["y"], fine["y"], fine["h"]) - r["h"]) ** 2))
                  / np.ptp(fine["h"]) if n != GRIDS[-1] else None)
        lines.append(f"| {n}x{n} | {r['t_free']:.3g} | {r['iterations']} | {r['t_flat']:.3g} | "
                     f"{r['rms']:.2e} | {r['max']:.2e} | "
                     + (f"{e_fine:.2e} |" if e_fine is not None else "reference |"))
    e = np.array([rows[n]["rms"] for n in GRIDS])
    orders = ", ".join(f"{o:.2f}" for o in np.log2(e[:-1] / e[1:]))
    half = {n: _odd_part_rms(n, K / 2) for n in GRIDS[-2:]}
    lines += ["", f"Observed order of e_theory rms between successive grids: {orders}.  The odd "
              f"part still holds the theory's O(k^3) remainder: with k halved, e_theory rms is "
              + ", ".join(f"{v:.2e} on {n}x{n}" for n, v in half.items())
              + f" (order {np.log2(half[GRIDS[-2]] / half[GRIDS[-1]]):.2f})."]
    return "\n".join(lines) + "\n"
