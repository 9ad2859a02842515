"""The catalog: committed netCDF data (coarse-grained DEM fields, calibrations, solver outputs)
and their plain-text index ``catalog/index.json``.

- :func:`open_tree` the whole catalog as an ``xarray.DataTree``, :func:`open_entry` one entry
  (lazy, dask-backed, labelled so that plain xarray stacks them; see
  :mod:`granflow.catalog.labels`);
- :func:`planar_fields` and :func:`chute_fields` give what the calibration, the solver and the
  figures read, choosing entries by scale and run parameters and refusing two entries for one
  slot (:func:`planar_entries`, :func:`chute_entries`);
- :func:`add` registers a file atomically under the catalog's lock, named by
  :func:`entry_name`; :func:`remove` takes an entry out; :func:`exclude` leaves entries out
  of every view with a recorded reason; :func:`verify` checks sizes, checksums, schemas and
  unlisted files.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.catalog.index": ("CATALOG_DIR", "CatalogError", "Entry", "load_index"),
    "granflow.catalog.kinds": ("KINDS",),
    "granflow.catalog.naming": ("entry_name",),
    "granflow.catalog.store": ("add", "exclude", "remove", "verify"),
    "granflow.catalog.views": ("chute_entries", "chute_fields", "open_entry", "open_tree",
                               "planar_entries", "planar_fields"),
}

if TYPE_CHECKING:
    from granflow.catalog.index import CATALOG_DIR, CatalogError, Entry, load_index
    from granflow.catalog.kinds import KINDS
    from granflow.catalog.naming import entry_name
    from granflow.catalog.store import add, exclude, remove, verify
    from granflow.catalog.views import (
        chute_entries,
        chute_fields,
        open_entry,
        open_tree,
        planar_entries,
        planar_fields,
    )

__all__ = ["CATALOG_DIR", "CatalogError", "Entry", "KINDS", "add", "chute_entries",
           "chute_fields", "entry_name", "exclude", "load_index", "open_entry", "open_tree",
           "planar_entries", "planar_fields", "remove", "verify"]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
