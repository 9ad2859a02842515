"""The dask scheduler that coarse-graining computes on: dask's local threads by default, or a
``dask.distributed`` cluster (one started here, or a running one given by its address).

Processes rather than threads pay off where the threads wait for each other: a trajectory's
reads go through the HDF5 library one thread at a time in a process, and each worker process
has its own.  The results do not depend on the scheduler: every task is the same computation on
the same chunk, and the partial sums are added in a fixed order.
"""

from __future__ import annotations

import contextlib
import os
import sys

import dask
import dask.threaded


@contextlib.contextmanager
def open_scheduler(spec: str | None = None):
    """Yield what ``dask.compute(..., scheduler=...)`` takes for ``spec``, and shut down what
    was started here on leaving.

    Parameters
    ----------
    spec : str or None
        ``None``: dask's configured scheduler, a ``dask.distributed`` one if dask's
        configuration names a ``scheduler-address`` (``DASK_SCHEDULER_ADDRESS``), else local
        threads; ``"threads"``: local threads; ``"local"`` or ``"local:N"``: a
        ``dask.distributed`` LocalCluster of N worker processes (default: the cores this
        process may use) with one thread each; anything else: the address of a running
        ``dask.distributed`` scheduler (``tcp://host:8786``).

    Raises
    ------
    ValueError
        For ``local:N`` with N not a positive integer.
    """
    if spec == "threads" or (spec is None and not dask.config.get("scheduler-address", None)):
        yield "threads" if spec else None
        return
    from distributed import Client, LocalCluster

    if spec is None:
        with Client(dask.config.get("scheduler-address")) as client:
            yield client
        return
    if spec == "local" or spec.startswith("local:"):
        n = spec.partition(":")[2] or str(len(os.sched_getaffinity(0)))
        if not (n.isdigit() and int(n) > 0):
            raise ValueError(f"--scheduler {spec!r}: local:N needs a positive worker count N")
        with LocalCluster(n_workers=int(n), threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client
        return
    with Client(spec) as client:
        yield client


def default_threads(scheduler=None) -> bool:
    """Whether ``scheduler`` leaves the computation to dask's local threads, as dask decides for
    ``None``: its configuration names no scheduler (a default Client names itself there) and no
    Client exists (none can while ``dask.distributed`` is not imported)."""
    if (scheduler is not None or dask.config.get("scheduler", None)
            or dask.config.get("scheduler-address", None)):
        return False
    if "distributed" not in sys.modules:
        return True
    from distributed import get_client

    try:
        get_client()
    except ValueError:
        return True
    return False


def resolve(scheduler=None):
    """What to hand ``dask.compute`` for ``scheduler``: dask's local threads by name where
    :func:`default_threads` says they are dask's choice, else ``scheduler`` itself.

    dask's own choice for ``None`` imports ``dask.distributed`` on every computation to look for
    a Client, the larger part of a small command's start-up.
    """
    return dask.threaded.get if default_threads(scheduler) else scheduler
