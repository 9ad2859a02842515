"""netCDF output: CF global attributes, encodings and atomic writes.

Every file granflow writes goes through :func:`write_netcdf`: it is written to a temporary file in
the target folder and renamed into place, so a killed process never leaves a truncated file that
looks complete.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import dask
import numpy as np
import xarray as xr
from xarray.backends import NetCDF4DataStore
from xarray.backends.netCDF4_ import NETCDF4_PYTHON_LOCK

PAPER_DOI = "doi:10.3389/fphy.2023.1092233"
REFERENCES = (
    "Kim, S. & Kamrin, K. (2023). A second-order non-local model for granular flows. "
    f"Front. Phys. 11:1092233, {PAPER_DOI}"
)
#: The CF version granflow's files declare and meet.
CF_CONVENTIONS = "CF-1.11"
#: Values per stored chunk of a trajectory's per-particle variables (whole frames of all
#: particles, 1 MiB of float32): the unit in which coarse-graining decompresses, small enough
#: that reading the next chunk overlaps the kernels of this one, large enough that the reads of
#: a small system are not many small calls.
TRAJECTORY_CHUNK_VALUES = 2**18
#: Bytes of netCDF-C's chunk cache per variable of a trajectory opened for reading: one stored
#: chunk (a pass reads each chunk once).  netCDF-C's default, 64 MiB per variable, kept every
#: chunk read: coarse-graining a paper-scale run grew by one frame (6 MB) per frame read.
READ_CHUNK_CACHE_BYTES = 4 * TRAJECTORY_CHUNK_VALUES


@contextmanager
def chunk_cache(nbytes: int = READ_CHUNK_CACHE_BYTES) -> Iterator[None]:
    """netCDF-C's per-variable chunk cache for the files opened inside (it is fixed when a file
    is opened), netCDF4's process-wide default restored after."""
    import netCDF4

    old = netCDF4.get_chunk_cache()
    with NETCDF4_PYTHON_LOCK:
        netCDF4.set_chunk_cache(int(nbytes))
    try:
        yield
    finally:
        with NETCDF4_PYTHON_LOCK:
            netCDF4.set_chunk_cache(*old)


def trajectory_chunk_frames(n_particles: int) -> int:
    """Frames per stored chunk for ``n_particles`` (at least one)."""
    return max(1, TRAJECTORY_CHUNK_VALUES // max(n_particles, 1))


def git_commit(default: str = "unknown") -> str:
    """The current git commit of the granflow checkout (with ``-dirty`` when modified)."""
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "granflow"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return default


def cf_global_attrs(title: str, source: str, history: str) -> dict:
    """CF global attributes shared by every granflow file.

    The files meet CF-1.11 (the IOOS compliance checker's ``cf:1.11`` suite finds no issue).
    """
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return {
        "Conventions": CF_CONVENTIONS,
        "title": title,
        "institution": "granflow",
        "source": source,
        "history": f"{stamp} {history}",
        "references": REFERENCES,
        "granflow_git_commit": git_commit(),
    }


def json_attr(obj) -> str:
    """Serialise a parameter mapping for a netCDF attribute."""
    return json.dumps(obj, sort_keys=True, default=float)


def _fits_int32(data) -> bool:
    """Whether every value of an integer array lies in the int32 range (an empty one does)."""
    if data.size == 0:
        return True
    lo, hi = dask.compute(data.min(), data.max())
    info = np.iinfo(np.int32)
    return info.min <= int(lo) and int(hi) <= info.max


def default_encoding(ds: xr.Dataset, float32: bool = False, zlib: bool = True,
                     chunks: dict | None = None) -> dict:
    """Encoding for :func:`write_netcdf`: no fill value on coordinates, 64-bit integers stored as
    int32 where every value fits (CF admits 64-bit types only from 1.9 on, so older readers and
    checkers refuse them), optional float32 and compression on data variables, optional chunk
    sizes by dimension name."""
    enc = {}
    for name, var in ds.variables.items():
        e = {}
        if var.dtype.kind in "OU":
            e["dtype"] = "S1"  # char arrays: CF checkers reject netCDF-4 variable-length strings
        if var.dtype.kind in "iu" and var.dtype.itemsize == 8 and _fits_int32(var.data):
            e["dtype"] = "int32"
        if name in ds.coords or name in ds.dims:
            e["_FillValue"] = None
        elif np.issubdtype(var.dtype, np.floating):
            if float32:
                e["dtype"] = "float32"
            if zlib:
                e.update(zlib=True, complevel=1)
            if chunks and var.dims:
                e["chunksizes"] = tuple(min(chunks.get(d, var.sizes[d]), var.sizes[d]) for d in var.dims)
        enc[name] = e
    return enc


def with_cf_flags(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with CF ``flag_values``/``flag_meanings`` on every boolean variable.

    xarray stores a boolean as int8 with the attribute ``dtype: bool`` (and reads it back as
    bool); the flag attributes say the same to CF readers.  Returns a shallow copy.
    """
    out = ds.copy()
    for var in out.variables.values():
        if var.dtype == bool:
            var.attrs.update(flag_values=np.array([0, 1], dtype=np.int8),
                             flag_meanings="false true")
    return out


class _DeferredWrites:
    """Array writer for :meth:`xarray.Dataset.dump_to_store` that holds the (in-memory) arrays
    until :meth:`flush`: netCDF-4 leaves define mode at each write, which is slow when
    definitions and writes alternate, so every variable is defined first."""

    def __init__(self):
        self.pending = []

    def add(self, source, target, region=None):
        self.pending.append((source, target, region or Ellipsis))

    def flush(self):
        for source, target, region in self.pending:
            target[region] = source
        self.pending = []


def _write_defined_first(ds: xr.Dataset, path, encoding: dict) -> None:
    """What ``ds.to_netcdf(path, encoding=encoding, engine="netcdf4")`` writes, for in-memory
    data, with every variable defined before any is written.

    The store gets the netCDF library's lock alone: xarray's default adds a per-file lock for
    dask's scheduler, whose lookup imports dask.distributed, but the arrays here are written by
    this thread only."""
    store = NetCDF4DataStore.open(path, mode="w", format="NETCDF4", lock=NETCDF4_PYTHON_LOCK)
    writes = _DeferredWrites()
    try:
        ds.dump_to_store(store, writer=writes, encoding=encoding,
                         unlimited_dims=ds.encoding.get("unlimited_dims"))
        writes.flush()
    finally:
        store.close()


def new_file_mode() -> int:
    """The mode ``open()`` gives a new file: 0o666 less the process umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def output_tempfile(path, suffix: str = "") -> tuple[int, str]:
    """A temporary file beside ``path`` to be renamed onto it, as ``(fd, name)``.

    Unlike :func:`tempfile.mkstemp`'s private 0600 the file gets :func:`new_file_mode`, so the
    output it becomes has the permissions any other program's new file would have.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.fchmod(fd, new_file_mode())
    return fd, tmp


@contextmanager
def replaced_atomically(path, suffix: str | None = None) -> Iterator[Path]:
    """A temporary path beside ``path`` (:func:`output_tempfile`; ``suffix`` defaults to
    ``path``'s, so that writers that infer the format from it work) for the caller to write;
    renamed onto ``path`` when the block ends, removed if it raises."""
    path = Path(path)
    fd, tmp = output_tempfile(path, suffix=path.suffix if suffix is None else suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`replaced_atomically`), making its folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replaced_atomically(path) as tmp:
        tmp.write_text(text)
    return path


def write_netcdf(ds: xr.Dataset, path, encoding: dict | None = None) -> Path:
    """Write ``ds`` to ``path`` atomically (temporary file in the same folder, then rename), with
    CF flag attributes on its boolean variables (:func:`with_cf_flags`)."""
    path = Path(path)
    ds = with_cf_flags(ds)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not os.access(path.parent, os.W_OK):
        raise PermissionError(f"output folder is not writable: {path.parent}")
    encoding = encoding if encoding is not None else default_encoding(ds)
    with replaced_atomically(path, suffix=".tmp") as tmp:
        if any(dask.is_dask_collection(v.data) for v in ds.variables.values()):
            ds.to_netcdf(tmp, encoding=encoding, engine="netcdf4")  # chunk by chunk, via dask
        else:
            _write_defined_first(ds, tmp, encoding)
    return path


def check_writable(path, inputs=()) -> Path:
    """Refuse an output path that cannot be written, before any work starts.

    Probes the nearest existing folder on the way to ``path`` with a temporary file, which is
    removed again; nothing is left behind.  ``path`` must not be one of ``inputs`` either (the
    same file, also through a symbolic or hard link): the atomic write would replace the input.
    """
    path = Path(path)
    if path.exists() and path.is_dir():
        raise IsADirectoryError(f"output path is a directory: {path}")
    if path.exists():
        for source in inputs:
            if os.path.exists(source) and os.path.samefile(path, source):
                raise ValueError(f"output {path} is the input {source}; writing it would "
                                 "replace the input: choose another output path")
    probe = path.parent
    while not probe.exists():
        probe = probe.parent
    try:
        fd, tmp = tempfile.mkstemp(prefix=".granflow-probe.", dir=probe)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise PermissionError(f"output path is not writable: {path} ({exc.strerror})") from None
    return path
