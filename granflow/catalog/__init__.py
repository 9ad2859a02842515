"""The catalog: committed netCDF data (coarse-grained DEM fields, calibrations, solver outputs)
and their plain-text index ``catalog/index.json``.

- :func:`open` the whole catalog as an ``xarray.DataTree`` (lazy, dask-backed);
- :func:`planar_fields`, :func:`pooled_planar` and :func:`chute_fields` give what the
  calibration, the solver and the figures read;
- :func:`add` registers a file atomically; :func:`verify` checks checksums and schemas.
"""

from granflow.catalog.index import CATALOG_DIR, CatalogError, Entry, load_index
from granflow.catalog.store import add, verify
from granflow.catalog.views import chute_fields, open, planar_fields, pooled_planar

__all__ = ["CATALOG_DIR", "CatalogError", "Entry", "add", "chute_fields", "load_index", "open",
           "planar_fields", "pooled_planar", "verify"]
