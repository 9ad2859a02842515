"""Loading the PyPI ``lammps`` module.

The PyPI ``lammps`` wheel links against ``libmpi.so.12``, which the ``mpich`` wheel installs into
the environment's ``lib/`` folder.  ``mpiexec -n N lmp`` finds it, the Python module does not, so
we preload it with ``RTLD_GLOBAL`` before the first ``import lammps`` (PHYSICS.md section 6).
"""

from __future__ import annotations

import ctypes
import functools
import sys
from pathlib import Path


def _libmpi_candidates() -> list[Path]:
    roots = [Path(sys.prefix), Path(sys.base_prefix)]
    return [root / "lib" / "libmpi.so.12" for root in roots]


@functools.cache
def load_libmpi() -> Path | None:
    """Preload the mpich wheel's ``libmpi.so.12`` with global symbol visibility.

    Returns the loaded path, or ``None`` when the system linker already finds the library.
    """
    for path in _libmpi_candidates():
        if path.exists():
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            return path
    return None


def lammps_module():
    """Return the imported ``lammps`` module, loading libmpi first."""
    load_libmpi()
    import lammps

    return lammps


def new_lammps(cmdargs: list[str] | None = None):
    """A new LAMMPS instance with screen and log output off unless asked for."""
    args = ["-log", "none", "-screen", "none", "-nocite"]
    if cmdargs:
        args += cmdargs
    return lammps_module().lammps(cmdargs=args)


def lmp_executable() -> str:
    """Path of the ``lmp`` executable installed by the wheel (for ``mpiexec`` runs)."""
    exe = Path(sys.prefix) / "bin" / "lmp"
    return str(exe) if exe.exists() else "lmp"


def mpiexec_executable() -> str:
    exe = Path(sys.prefix) / "bin" / "mpiexec"
    return str(exe) if exe.exists() else "mpiexec"


def lammps_version() -> str:
    """The LAMMPS version number (e.g. ``"20250722"``)."""
    lmp = new_lammps()
    try:
        return str(lmp.version())
    finally:
        lmp.close()


