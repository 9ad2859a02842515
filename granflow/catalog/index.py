"""The catalog's index: one JSON file, rewritten atomically under a lock, listing every entry."""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from granflow.io import new_file_mode

CATALOG_DIR = Path(__file__).resolve().parent.parent.parent / "catalog"
INDEX_NAME = "index.json"
#: Prefix of every temporary file the catalog writes (git ignores ``.tmp*``).
TEMP_PREFIX = ".tmp-"


class CatalogError(ValueError):
    """A catalog operation that cannot be done; the message names the entry or file."""


@dataclass(frozen=True)
class Entry:
    """One catalog entry.

    Parameters
    ----------
    name : str
        Unique key (also the group name in :func:`granflow.catalog.open_tree`).
    kind : str
        One of :data:`granflow.catalog.kinds.KINDS`.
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
    size : int or None
        Size of the file in bytes, checked whenever the entry is opened (``None`` in an index
        written before sizes were recorded: then only the checksum checks the file).
    excluded : str
        Why the entry is left out of every view (so of the calibration, the solver and the
        figures), ``""`` if it is not; an excluded entry stays in the catalog with its file
        (:func:`granflow.catalog.exclude`).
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
    size: int | None = None
    excluded: str = ""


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
    """Rewrite the index atomically (temporary file, then rename), entries sorted by name.

    Callers that read, change and rewrite the index hold :func:`locked` around all three.
    """
    root = Path(root)
    doc = {"format": "granflow-catalog-1",
           "entries": [dataclasses.asdict(entries[k]) for k in sorted(entries)]}
    fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{INDEX_NAME}.", dir=root)
    os.fchmod(fd, new_file_mode())  # the umask's mode, not mkstemp's private 0600
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(doc, fh, indent=1, sort_keys=True, default=float)
            fh.write("\n")
        os.replace(tmp, root / INDEX_NAME)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@contextmanager
def locked(root: Path = CATALOG_DIR) -> Iterator[None]:
    """Hold the catalog at ``root`` exclusively: an ``fcntl.flock`` on its folder, so that
    concurrent writers (other processes included) take turns and no index update is lost.

    The lock is on the folder, not on a lock file, so it leaves nothing in the catalog; the
    kernel releases it when the holder exits, however it exits.
    """
    fd = os.open(root, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
