"""The kinds of catalog entry (a module of its own, so that the command line can offer them
without loading xarray)."""

#: Entry kinds, each a folder of the catalog.
KINDS = ("dem_fields", "dem_snapshot", "calibration", "solver")
