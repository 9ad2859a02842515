"""The catalog: committed netCDF data (coarse-grained DEM fields, calibrations, solver outputs)
and their plain-text index ``catalog/index.json``.

- :func:`open` the whole catalog as an ``xarray.DataTree``, :func:`open_entry` one entry (lazy,
  dask-backed, labelled so that plain xarray stacks them; see :mod:`granflow.catalog.labels`);
- :func:`planar_fields`, :func:`pooled_planar` and :func:`chute_fields` give what the
  calibration, the solver and the figures read, choosing entries by scale and run parameters
  and refusing two entries for one slot (:func:`planar_entries`, :func:`chute_entries`);
- :func:`add` registers a file atomically under the catalog's lock, named by
  :func:`entry_name`; :func:`verify` checks sizes, checksums, schemas and unlisted files.
"""

from granflow.catalog.index import CATALOG_DIR, CatalogError, Entry, load_index
from granflow.catalog.naming import entry_name
from granflow.catalog.store import add, verify
from granflow.catalog.views import (
    chute_entries,
    chute_fields,
    open,
    open_entry,
    planar_entries,
    planar_fields,
    pooled_planar,
)

__all__ = ["CATALOG_DIR", "CatalogError", "Entry", "add", "chute_entries", "chute_fields",
           "entry_name", "load_index", "open", "open_entry", "planar_entries", "planar_fields",
           "pooled_planar", "verify"]
