"""The catalog's index: one JSON file, rewritten atomically, listing every entry."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from granflow.io import output_tempfile

CATALOG_DIR = Path(__file__).resolve().parent.parent.parent / "catalog"
INDEX_NAME = "index.json"
KINDS = ("dem_fields", "dem_snapshot", "calibration", "solver")


class CatalogError(ValueError):
    """A catalog operation that cannot be done; the message names the entry or file."""


@dataclass(frozen=True)
class Entry:
    """One catalog entry.

    Parameters
    ----------
    name : str
        Unique key (also the group name in :func:`granflow.catalog.open`).
    kind : str
        ``dem_fields``, ``calibration`` or ``solver``.
    file : str
        Path relative to the catalog folder.
    sha256 : str
        Checksum of the file.
    geometry : str
        Flow geometry (``simple_shear`` ... ``inclined_chute``), or ``""``.
    params : dict
        Run parameters that tell entries of one geometry apart (angle, V_wall, P_wall, ...).
    scene, scale, lammps_version, git_commit : str
        Provenance of DEM data (``git_commit`` of the code that made the file).
    wall_time_s : float
        Wall time of the run that made it.
    summary : dict
        The run's log summary: steps, steady-state time, averaging window, atom-steps/s.
    """

    name: str
    kind: str
    file: str
    sha256: str
    geometry: str = ""
    params: dict = field(default_factory=dict)
    scene: str = ""
    scale: str = ""
    lammps_version: str = ""
    git_commit: str = ""
    wall_time_s: float = 0.0
    summary: dict = field(default_factory=dict)


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load_index(root: Path = CATALOG_DIR) -> dict[str, Entry]:
    """Entries of the catalog at ``root`` by name (empty if it has no index yet)."""
    path = Path(root) / INDEX_NAME
    if not path.exists():
        return {}
    raw = json.loads(path.read_text())
    return {e["name"]: Entry(**e) for e in raw["entries"]}


def save_index(entries: dict[str, Entry], root: Path = CATALOG_DIR) -> None:
    """Rewrite the index atomically (temporary file, then rename), entries sorted by name."""
    root = Path(root)
    doc = {"format": "granflow-catalog-1",
           "entries": [dataclasses.asdict(entries[k]) for k in sorted(entries)]}
    fd, tmp = output_tempfile(root / INDEX_NAME)
    with os.fdopen(fd, "w") as fh:
        json.dump(doc, fh, indent=1, sort_keys=True, default=float)
        fh.write("\n")
    os.replace(tmp, root / INDEX_NAME)
