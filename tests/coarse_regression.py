"""The stored coarse-graining regression: one SYNTHETIC chute trajectory coarse-grained, and the
recipe that makes it (run ``.venv/bin/python tests/coarse_regression.py`` to rewrite the stored
file, after a change of the results that is meant).

The trajectory is :func:`datasets.synthetic_chute` (seeded), with antisymmetric stress
columns, coarse-grained on a small symmetric line grid with every field group, the y mirror and
four blocks, so that the stored file covers the line weights with the minimum image, the fused
kernel, the mirror, the derived fields and the standard errors.
"""

from __future__ import annotations

from pathlib import Path

import xarray as xr
from datasets import synthetic_chute, with_antisymmetric_stress

from granflow.coarse import ALL_GROUPS, LineGrid, coarse_grain_file
from granflow.io import default_encoding, write_netcdf

#: The stored result of :func:`synthetic_chute_fields`.
STORED = Path(__file__).parent / "data" / "synthetic_chute.fields.nc"
GRID = LineGrid(y0=-1.5, dy=0.5, ny=7, z0=3.0, dz=0.5, nz=7)


def synthetic_chute_fields(workdir: Path) -> xr.Dataset:
    """Coarse-grain the regression's synthetic chute trajectory (written into ``workdir``)."""
    traj = with_antisymmetric_stress(synthetic_chute(n_particles=400, n_frames=9, seed=11), 11)
    src = Path(workdir) / "synthetic_chute.traj.nc"
    traj.to_netcdf(src)
    out = coarse_grain_file(src, Path(workdir) / "synthetic_chute.fields.nc", grid=GRID,
                            fields=ALL_GROUPS, mirror=True, n_blocks=4, frames_per_chunk=4)
    return xr.load_dataset(out)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        ds = synthetic_chute_fields(Path(tmp))
    # the run-specific provenance left out: the test compares variables and coarse_graining
    ds.attrs = {k: ds.attrs[k] for k in ("coarse_graining", "time_averaging", "scene", "comment")}
    write_netcdf(ds, STORED, default_encoding(ds, zlib=False))
    print(f"{STORED}: {STORED.stat().st_size / 1e3:.0f} kB, {len(ds.data_vars)} variables")
