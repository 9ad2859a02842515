"""Numerical-stability sweep of the chute solver: the cases of
:func:`granflow.solver.sweep.full_sweep_cases` (the slow test's), plus a projection time step far
above its stable limit.  Every case must end converged (residual re-checked independently) or
stopped with a diagnostic naming the residual, the place and the iteration.

Run: ``python -m benchmarks stability`` (about 50 cpu-minutes; the cases run on a process pool
of one worker per core, or ``GRANFLOW_BENCH_WORKERS`` workers).  Inputs: the SYNTHETIC chute of
``granflow.solver.problems.synthetic_chute``, with multiplicative noise where ``noise`` > 0.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

from granflow.solver.sweep import full_sweep_cases, projection_dt_cases, steady_case


def _case(args):
    return steady_case(*args)


def summary(rows) -> str:
    out = ["| solver | tan(theta) | grid | gdot_reg | noise | initial | outcome | iterations | "
           "time (s) | detail |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['solver']} | {r['angle_tan']:.2f} | {r['grid']} | {r['gdot_reg']:g} | "
                   f"{r['noise']:g} | {r['initial']} | {r['outcome']} | {r.get('iterations', '')} | "
                   f"{r.get('time_s', float('nan')):.3g} | {r['detail']} |")
    counts = {}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    head = ("Outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) +
            " (GARBAGE would be a returned field that is not finite or fails the re-checked "
            "residual; none is allowed).")
    return "\n".join([head, "", *out])


def run() -> str:
    t0 = time.perf_counter()
    cases = full_sweep_cases()
    workers = int(os.environ.get("GRANFLOW_BENCH_WORKERS", os.cpu_count() or 1))
    # largest first, so that the pool does not end on one long case
    order = sorted(range(len(cases)), key=lambda k: -cases[k][1][0])
    with ProcessPoolExecutor(workers) as pool:
        done = dict(zip(order, pool.map(_case, [cases[k] for k in order])))
    rows = [done[k] for k in range(len(cases))] + projection_dt_cases()
    return "\n".join([
        "## Chute solver: numerical-stability sweep", "",
        (f"{len(cases)} steady cases (`granflow.solver.sweep.full_sweep_cases`, the slow test's; "
         "each continuation runs down to gdot_reg = 1e-6 and so passes 1e-2 and 1e-4), SYNTHETIC "
         "chute inputs, paper's parameter functions; then the projection solver given a time "
         "step 100 times its stable limit (refused under dt_policy='refuse', reduced otherwise)."),
        "", summary(rows), "",
        f"Wall time {time.perf_counter() - t0:.0f} s on {workers} worker processes "
        "(per-case times include the other worker's load).",
    ])
