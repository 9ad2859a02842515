"""Start-up cost: what a fresh interpreter imports, the lazy exports, numba's on-disk cache."""

import ast
import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numba
import pytest
from datasets import synthetic_trajectory

#: The stack a light command must not load (xarray, dask and numba bring pandas and scipy).
STACK = ("numpy", "xarray", "dask", "numba", "scipy", "pandas", "netCDF4")
LAZY_PACKAGES = ("granflow", "granflow.calibrate", "granflow.catalog", "granflow.closure",
                 "granflow.coarse",
                 "granflow.rheology", "granflow.solver")


def imported_modules(*args: str) -> set[str]:
    """The modules a fresh ``python -X importtime ARGS`` imports (its stderr lists each)."""
    proc = subprocess.run([sys.executable, "-X", "importtime", *args], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    return set(re.findall(r"^import time:\s+\d+ \|\s+\d+ \|\s*(\S+)$", proc.stderr, re.M))


def loaded(modules: set[str], packages) -> list[str]:
    return sorted(p for p in packages if p in modules)


@pytest.mark.parametrize("args", [
    ("-m", "granflow", "--help"),
    ("-m", "granflow", "scenes"),
    ("-m", "granflow", "coarse-grain", "--help"),
    ("-m", "granflow", "solve", "--help"),
    ("-m", "granflow", "catalog", "add", "--help"),
    ("-c", "import granflow, granflow.calibrate, granflow.catalog, granflow.coarse, "
           "granflow.rheology, granflow.solver, granflow.scenes"),
], ids=["help", "scenes", "coarse-grain-help", "solve-help", "catalog-add-help", "packages"])
def test_light_commands_do_not_load_the_stack(args):
    assert loaded(imported_modules(*args), STACK) == []


def test_grids_come_without_xarray_dask_numba():
    modules = imported_modules("-c", "from granflow.coarse import PlaneGrid, parse_grid")
    assert loaded(modules, ("xarray", "dask", "numba", "scipy")) == []


def test_coarse_graining_leaves_out_what_it_does_not_use(tmp_path):
    """The whole coarse-graining path (API import, a file coarse-grained with every field and
    the time average's standard errors, the fields written) leaves out scipy.stats and
    dask.distributed (which dask and xarray import to look for a Client that a command on
    dask's default scheduler cannot have), and, for a small trajectory whose sums and errors
    take the plain-numpy path, numba."""
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=8).to_netcdf(src)
    modules = imported_modules("-m", "granflow", "coarse-grain", str(src), "--n-blocks", "4")
    assert "granflow.coarse.averaging" in modules and "granflow.stats" in modules
    assert "granflow.coarse.plain" in modules
    assert loaded(modules, ("scipy.stats", "distributed", "numba")) == []


def type_checking_imports(package: str) -> set[tuple[str, str, str]]:
    """(module, name, public name) of each import under the package's ``if TYPE_CHECKING:``."""
    tree = ast.parse(Path(importlib.import_module(package).__file__).read_text())
    blocks = [node for node in tree.body if isinstance(node, ast.If)
              and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"]
    assert len(blocks) == 1, f"{package}: expected one `if TYPE_CHECKING:` block"
    return {(node.module, alias.name, alias.asname or alias.name)
            for node in blocks[0].body if isinstance(node, ast.ImportFrom)
            for alias in node.names}


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_lazy_exports_resolve_and_match_the_type_checking_imports(package):
    pkg = importlib.import_module(package)
    seen = type_checking_imports(package)
    publics = {public for _, _, public in seen}
    assert publics == set(pkg.__all__) - {"GranflowWarning", "__version__"}
    declared = set()
    for module, names in pkg._EXPORTS.items():
        for entry in names:
            name, _, public = entry.partition(" as ")
            declared.add((module, name, public or name))
    assert declared == seen
    for module, name, public in seen:
        assert getattr(pkg, public) is getattr(importlib.import_module(module), name), public
    assert set(pkg.__all__) <= set(dir(pkg))
    with pytest.raises(AttributeError, match="no_such_name"):
        pkg.no_such_name  # noqa: B018


CACHE_STATS = """
import json, sys
import numba
from granflow import _stats_compiled, stats as se_stats
from granflow.coarse import _compiled, coarse_grain_file, kernels
kernels.PLAIN_CANDIDATES = se_stats.PLAIN_VALUES = -1      # the compiled kernels, however small
coarse_grain_file(sys.argv[1], sys.argv[2], n_blocks=4)
stats = {}
for module in (_compiled, _stats_compiled):
    for name, obj in vars(module).items():
        if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.stats.cache_path:
            s = obj.stats
            if s.cache_hits or s.cache_misses:
                stats[name] = [sum(s.cache_hits.values()), sum(s.cache_misses.values())]
print(json.dumps(stats))
"""


def cache_stats(src: Path, out: Path, env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-c", CACHE_STATS, str(src), str(out)],
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


CACHE_LOCATIONS = {
    # editable install or a fresh clone: beside the sources, in __pycache__
    "in-tree": lambda tmp: {},
    # an installed package whose directory is not writable: numba's user-wide cache directory
    "user-wide": lambda tmp: {"NUMBA_CACHE_LOCATOR_CLASSES": "UserWideCacheLocator",
                              "XDG_CACHE_HOME": str(tmp)},
    "NUMBA_CACHE_DIR": lambda tmp: {"NUMBA_CACHE_DIR": str(tmp)},
}


@pytest.mark.parametrize("location", [
    "in-tree",
    pytest.param("user-wide", marks=pytest.mark.slow),
    pytest.param("NUMBA_CACHE_DIR", marks=pytest.mark.slow),
])
def test_numba_kernels_load_from_the_disk_cache_after_the_first_run(tmp_path, location):
    """A second process compiles nothing: every kernel the coarse-graining calls from Python is
    loaded from the cache that the first process found or wrote (the kernels those call are
    compiled into them)."""
    if location == "user-wide" and not hasattr(numba.config, "CACHE_LOCATOR_CLASSES"):
        pytest.skip("this numba cannot be told to skip the in-tree cache")
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=8).to_netcdf(src)
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(CACHE_LOCATIONS[location](tmp_path / "cache"))
    first = cache_stats(src, tmp_path / "a.nc", env)
    assert {"_field_sums", "_standard_error"} <= set(first)
    second = cache_stats(src, tmp_path / "b.nc", env)
    assert {"_field_sums", "_standard_error"} <= set(second)
    assert all(hits > 0 and misses == 0 for hits, misses in second.values()), second
    if location != "in-tree":
        assert any((tmp_path / "cache").rglob("*.nbi"))
