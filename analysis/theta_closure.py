"""Compare the Theta closures of issue #18 on the catalog's planar runs.

Command::

    .venv/bin/python analysis/theta_closure.py [--out out/theta_closure.md]
                                               [--json paper_figures/out/theta_closure.json]
                                               [--scale quick]

Reads the planar DEM fields (simple_shear, shear_gravity, vertical_chute, tilted_chute,
concave; the inclined chute is not planar and takes no part), fits each candidate of
:data:`granflow.closure.CANDIDATES` on all of them and leave-one-geometry-out, and writes the
comparison (per geometry: rms of the ln Theta residual in units of its SE, fractions of planes
within 1 and 2 SE, rms of the ln Theta residual; the same on the creeping planes, DEM Theta
below :data:`granflow.closure.scoring.CREEPING`; per run in a third table; the phi laws) as
markdown, atomically, to ``--out``; the same text goes to stdout.  ``--json`` writes the
per-geometry records (``geometries``; the creeping planes' in ``creeping``), the phi laws'
scores, the coefficients of the energy closure the chute uses (``energy``, with its
``objective``) and of both fits (``energy_fits``), the range of
the planar runs' Theta (``theta_range``, the planes clear of the walls) and the planar
entries read with their sha256 (``inputs``), which ``paper_figures/report_theta_closure.py``
renders in REPORT.md while they are the catalog's current entries.

Cost: about 20 cpu-seconds, under 300 MB.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from granflow.catalog.views import planar_entries, planar_fields
from granflow.closure import evaluate, packing_scores, planar_profile
from granflow.closure.energy import CHUTE_OBJECTIVE, OBJECTIVES, fit_energy
from granflow.closure.fluidity import fit_fluidity
from granflow.closure.scoring import CREEPING
from granflow.io import check_writable, json_attr, write_text


def _table(records, keys, formats) -> list[str]:
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in records:
        lines.append("| " + " | ".join(fmt.format(r[k]) for k, fmt in zip(keys, formats)) + " |")
    return lines


def _values(xs) -> str:
    return "(" + ", ".join(f"{float(x):.4g}" for x in xs) + ")"


def report(profiles, records, fits: dict) -> str:
    """The markdown comparison of the closures on ``profiles`` (module doc), ``records`` their
    scores (:func:`granflow.closure.evaluate`), ``fits`` the energy closure of each objective
    fitted on all of them (:func:`energy_fits`)."""
    score_keys = ["planes", "rms_z", "within_1se", "within_2se", "rms_log"]
    score_fmt = ["{}", "{:.2f}", "{:.2f}", "{:.2f}", "{:.3f}"]
    pooled = [r for r in records if r["run"] == "all"]
    creeping = [r for r in records if r["run"] == "creeping" and r["planes"]]
    lines = ["# Theta closures on the planar runs (issue #18)", "",
             f"Runs: {', '.join(p.name for p in profiles)}.", "",
             "Scores on every plane clear of the walls with a finite DEM Theta and SE: rms_z is "
             "the rms of (ln Theta_model - ln Theta_DEM) / (Theta_se / Theta); within_1se and "
             "within_2se the fractions of planes with |z| <= 1 and 2; rms_log the plain rms of "
             "the ln Theta residual. mode fit: trained on all planar runs; logo: trained "
             "without the geometry it is scored on.", "",
             "## Per geometry", ""]
    lines += _table(pooled, ["candidate", "mode", "geometry"] + score_keys,
                    ["{}", "{}", "{}"] + score_fmt)
    lines += ["", f"## Creeping planes (DEM Theta < {CREEPING:g})", ""]
    lines += _table(creeping, ["candidate", "mode", "geometry"] + score_keys,
                    ["{}", "{}", "{}"] + score_fmt)
    local = fit_energy(profiles, diffusion=False)
    fluid = fit_fluidity(profiles)
    lines += ["", "## Coefficients fitted on all planar runs", ""]
    lines += [f"- energy, {o} fit{' (the chute uses it)' if o == CHUTE_OBJECTIVE else ''}: "
              f"a = {_values(c.a)}, b = {_values(c.b)}" for o, c in fits.items()]
    lines += [
              f"- energy, local: a = {_values(local.a)}",
              f"- fluidity: mu_s = {fluid.mu_s:.4f}, b = {fluid.b:.4f}, A = {fluid.A:.4f}, "
              f"ln F coefficients {_values(fluid.c)}",
              "", "## phi laws (valid planes)", ""]
    lines += _table(packing_scores(profiles),
                    ["law", "mode", "geometry", "planes", "rms", "rms_z", "bias"],
                    ["{}", "{}", "{}", "{}", "{:.4f}", "{:.2f}", "{:+.4f}"])
    lines += ["", "## Per run", ""]
    lines += _table([r for r in records if r["run"] not in ("all", "creeping")],
                    ["candidate", "mode", "run"] + score_keys, ["{}", "{}", "{}"] + score_fmt)
    return "\n".join(lines) + "\n"


def energy_fits(profiles) -> dict:
    """The energy closure fitted on ``profiles`` by each objective of :data:`OBJECTIVES`."""
    return {o: fit_energy(profiles, objective=o) for o in OBJECTIVES}


def table(profiles, records, entries, fits: dict) -> dict:
    """What ``--json`` writes (module doc); ``entries`` the catalog entries of ``profiles``,
    ``fits`` those of :func:`energy_fits`."""
    coefficients = {o: {"a": [float(v) for v in c.a], "b": [float(v) for v in c.b]}
                    for o, c in fits.items()}
    return {"geometries": [r for r in records if r["run"] == "all"],
            "creeping": [r for r in records if r["run"] == "creeping"],
            "packing": packing_scores(profiles),
            "energy": coefficients[CHUTE_OBJECTIVE] | {"objective": CHUTE_OBJECTIVE},
            "energy_fits": coefficients,
            "theta_range": [float(f(np.concatenate([p.Theta[np.isfinite(p.Theta)]
                                                   for p in profiles]))) for f in (np.min, np.max)],
            "inputs": {"planar": {n: {"entry": n, "sha256": e.sha256}
                                  for n, e in entries.items()}}}


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="markdown file to write")
    parser.add_argument("--json", type=Path, default=None, help="JSON table to write")
    parser.add_argument("--scale", default=None, help="catalog scale of the planar runs")
    args = parser.parse_args(argv)
    if args.out is None and args.json is None:
        parser.error("give --out, --json or both")
    for path in (args.out, args.json):
        if path is not None:
            check_writable(path)
    runs = planar_fields(scale=args.scale)
    profiles = [planar_profile(name, ds.load()) for name, ds in runs.items()]
    records = evaluate(profiles)
    fits = energy_fits(profiles)
    text = report(profiles, records, fits)
    if args.out is not None:
        write_text(args.out, text)
    if args.json is not None:
        write_text(args.json, json_attr(table(profiles, records, planar_entries(scale=args.scale),
                                                   fits)))
    print(text)
    return text


if __name__ == "__main__":
    main()
