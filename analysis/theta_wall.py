"""What the rough frozen walls of the planar runs do to Theta: the wall laws of issue #18.

Command::

    .venv/bin/python analysis/theta_wall.py --out /tmp/theta_wall.md [--json FILE]
                                            [--distance 1.9 2.5 3.0] [--scale quick]

Fits the energy closure on the catalog's planar runs (as ``analysis/theta_closure.py``), reads
every wall of every planar run at each ``--distance`` from its surface
(:func:`granflow.closure.wall_samples`) and fits the wall laws of
:data:`granflow.closure.wall.FORMS` on all walls and leave-one-geometry-out
(:func:`granflow.closure.wall_scores`).  Writes, atomically, markdown: per distance the scores
per law and geometry and the fitted coefficients, then the walls at the first distance (T,
Theta, I, slip, g = d ln T / dn, the flux q into the wall); ``--json`` the same records.

Cost: about 30 cpu-seconds (the closure fit).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from granflow.catalog.views import planar_fields
from granflow.closure import fit_energy, fit_wall, planar_profile, wall_samples, wall_scores
from granflow.closure.energy import CHUTE_OBJECTIVE
from granflow.closure.wall import BASE_DISTANCE, FORMS, SLIP_MAX
from granflow.io import check_writable, json_attr, write_text


def report(by_distance: dict, laws: dict) -> str:
    """Markdown of the scores ``by_distance`` (distance to :func:`wall_scores` records) and
    the ``laws`` fitted on all walls (distance to form to :class:`WallLaw`)."""
    lines = ["# Theta at the rough walls of the planar runs (issue #18)", "",
             "Residual of each wall law: ln Theta (theta_I, every wall) or g = d ln T / dn in "
             f"1/d (robin, walls slipping less than {SLIP_MAX}); fit: trained on all walls, "
             "logo: without the geometry scored.", ""]
    for distance, records in by_distance.items():
        lines += [f"## {distance:g} d from the wall surface", ""]
        for form, law in laws[distance].items():
            lines.append(f"- {form} ({FORMS[form]}): coefficients "
                         + ", ".join(f"{c:.4g}" for c in law.coefficients))
        lines += ["", "| law | mode | geometry | walls | rms | bias |", "|---|---|---|---|---|---|"]
        lines += [f"| {r['form']} | {r['mode']} | {r['geometry']} | {r['walls']} | "
                  f"{r['rms']:.3f} | {r['bias']:+.3f} |" for r in records]
        for mode in ("fit", "logo"):
            for form in laws[distance]:
                rs = [r for r in records if r["mode"] == mode and r["form"] == form]
                n = sum(r["walls"] for r in rs)
                rms = (sum(r["rms"] ** 2 * r["walls"] for r in rs) / n) ** 0.5
                lines.append(f"\nAll walls, {form}, {mode}: rms {rms:.3f} over {n} walls.")
        lines.append("")
    return "\n".join(lines) + "\n"


def sample_table(samples) -> str:
    """Markdown table of the wall samples."""
    lines = ["| run | wall | T | Theta | I | phi | mu | slip | g (1/d) | q |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {s.run} | {s.side} | {s.T:.3g} | {s.Theta:.3g} | {s.I:.3g} | {s.phi:.3f} | "
              f"{s.mu:.3f} | {s.slip:.3g} | {s.g:+.3f} | {s.q:+.3g} |" for s in samples]
    return "\n".join(lines) + "\n"


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="markdown file to write")
    parser.add_argument("--json", type=Path, default=None, help="JSON records to write")
    parser.add_argument("--distance", type=float, nargs="+", default=[BASE_DISTANCE])
    parser.add_argument("--scale", default=None, help="catalog scale of the planar runs")
    args = parser.parse_args(argv)
    for path in (args.out, args.json):
        if path is not None:
            check_writable(path)
    runs = {n: ds.load() for n, ds in planar_fields(scale=args.scale).items()}
    closure = fit_energy([planar_profile(n, ds) for n, ds in runs.items()],
                         objective=CHUTE_OBJECTIVE)
    samples = {d: [s for n, ds in runs.items() for s in wall_samples(n, ds, closure, d)]
               for d in args.distance}
    scores = {d: wall_scores(s) for d, s in samples.items()}
    laws = {d: {f: fit_wall(s, f) for f in FORMS} for d, s in samples.items()}
    first = args.distance[0]
    text = (report(scores, laws) + f"\n## The walls at {first:g} d\n\n"
            + sample_table(samples[first]))
    write_text(args.out, text)
    if args.json is not None:
        write_text(args.json, json_attr({
            "scores": {str(d): r for d, r in scores.items()},
            "laws": {str(d): {f: w.as_dict() for f, w in ls.items()} for d, ls in laws.items()},
            "samples": {str(d): [dataclasses.asdict(s) for s in ss]
                        for d, ss in samples.items()}}))
    print(text)
    return text


if __name__ == "__main__":
    main()
