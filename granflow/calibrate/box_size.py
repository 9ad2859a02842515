"""The box-size effect: mu1, mu2 and Theta of runs that differ only in their periodic box, in
bins of I, per box and per run (issue: a run in the paper's 20 d x 16 d planar box beside the
same conditions in the quick box).

The points are those of the calibration (after the cuts, with mu1 and mu2 of Eq. 15 from
:func:`granflow.calibrate.pipeline.derived_fields`).  A bin's standard error is the points'
spread over the square root of their count (:func:`granflow.calibrate.master.binned`); points of
one run are correlated along z, so it is a lower bound, and the per-run bin means give the
seed-to-seed spread in each box, the yardstick against which a difference between boxes is read.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from granflow.calibrate.master import binned

#: Quantities compared between boxes.
BOX_VARIABLES = ("mu1", "mu2", "Theta")


def box_label(Lx: float, Ly: float) -> str:
    """``"20 d x 16 d"``: the label of a periodic box."""
    return f"{float(Lx):g} d x {float(Ly):g} d"


def run_box(scene: str, scale: str, params: Mapping) -> tuple[float, float]:
    """``(Lx, Ly)`` of a run: those among ``params``, else the default box of ``scene`` at
    ``scale`` (entry parameters leave a default box out)."""
    from granflow.scenes import make_scene

    default = make_scene(scene, scale)
    return float(params.get("Lx", default.Lx)), float(params.get("Ly", default.Ly))


def box_comparison(pts: xr.Dataset, boxes: Mapping[str, str], edges,
                   variables=BOX_VARIABLES) -> xr.Dataset:
    """Bin ``variables`` against I per box and per run, for the runs of ``boxes``.

    Parameters
    ----------
    pts : xarray.Dataset
        Points along ``point`` with coordinate ``run`` and the fields ``I`` and ``variables``.
    boxes : mapping of str to str
        Run name to the label of its box (:func:`box_label`); other runs are left out.
    edges : array_like
        Edges of the bins of I.

    Returns
    -------
    xarray.Dataset
        ``<v>``, ``<v>_se``, ``<v>_count`` along ``(box, I_bin)`` (``box`` ends with ``"all"``),
        and ``run_<v>``, ``run_<v>_se``, ``run_<v>_count`` along ``(run, I_bin)``, with the
        coordinate ``run_box`` (the box of each run).

    Raises
    ------
    ValueError
        If fewer than two boxes have points, naming the runs found.
    """
    runs = pts["run"].values.astype(str)
    keep = np.flatnonzero(np.isin(runs, list(boxes)))
    sub = pts.isel(point=keep)
    sub = sub.assign_coords(box=("point", np.array([boxes[r] for r in runs[keep]], dtype=object)))
    found = sorted(set(sub["box"].values))
    if len(found) < 2:
        raise ValueError(f"a box comparison needs points of two boxes; the runs {sorted(boxes)} "
                         f"give {found or 'none'}")
    edges = np.asarray(edges, dtype=float)
    per_box = binned(sub, variables, "I", edges, "I_bin", group="box")
    per_run = binned(sub, variables, "I", edges, "I_bin", prefix="run_", group="run")
    per_run = per_run.drop_sel(run="all")
    run_box = [boxes[str(r)] for r in per_run["run"].values]
    return xr.merge([per_box, per_run.assign_coords(run_box=("run", run_box))])
