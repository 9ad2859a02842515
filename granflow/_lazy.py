"""Public names of a package imported on first use (PEP 562 module ``__getattr__``), and whether
numba's start-up, which the plain-numpy paths of small inputs avoid, is already paid.

A package lists its exports by defining module, as its import statements would, and repeats those
imports under ``if TYPE_CHECKING:`` so that type checkers and IDEs see them (the tests check that
the two agree).  Importing the package then costs only its own module: ``granflow --help`` and the
light submodules (grids, scenes) do not load xarray, dask, numba or scipy.
"""

from __future__ import annotations

import importlib
import sys


def lazy_exports(package: str, exports: dict[str, tuple[str, ...]]):
    """Module-level ``__getattr__`` and ``__dir__`` for ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict of str to tuple of str
        Defining module to the names it exports; ``"name as public"`` exports ``name`` as
        ``public``, as in an import statement.

    Returns
    -------
    tuple of callables
        ``(__getattr__, __dir__)``; the first imports the defining module on first access and
        stores the value in the package's namespace, so that later lookups are plain attributes.
    """
    where = {}
    for module, names in exports.items():
        for entry in names:
            name, _, public = entry.partition(" as ")
            where[public or name] = module, name

    def __getattr__(public: str):
        if public not in where:
            raise AttributeError(f"module {package!r} has no attribute {public!r}")
        module, name = where[public]
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], public, value)
        return value

    def __dir__():
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__


#: granflow's modules of compiled (numba) kernels, each imported on first use.
COMPILED_MODULES = ("granflow.coarse._compiled", "granflow._stats_compiled")


def numba_started() -> bool:
    """Whether this process has loaded one of granflow's compiled kernel modules: numba's
    start-up is then paid, and a plain-numpy path has nothing left to save."""
    return any(name in sys.modules for name in COMPILED_MODULES)
