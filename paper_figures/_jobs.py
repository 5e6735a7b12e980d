"""Independent runs in parallel processes: one home for ``--jobs``.

Each job is a picklable callable with its arguments; it runs in a fresh ``spawn``
process (never ``fork``: JAX and numba hold threads), so a job must be a module-level
function. Results come back in the order of ``tasks``. ``jobs = 1`` runs in this
process, one after the other (the old behaviour; easiest to debug). Every DEM run
writes its own resumable results folder, so a killed pool loses nothing that a rerun
does not pick up.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed

__all__ = ["default_jobs", "map_jobs"]


def default_jobs() -> int:
    """The number of cores this process may use (``os.sched_getaffinity``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def map_jobs(fn, tasks, jobs=None, on_done=None):
    """``[fn(*args) for args in tasks]``, computed in ``jobs`` processes.

    Parameters
    ----------
    fn : callable
        A module-level function (picklable).
    tasks : sequence of tuple
        The positional arguments of each call.
    jobs : int or None
        Processes; None is :func:`default_jobs`. 1 runs here, in order.
    on_done : callable or None
        Called as ``on_done(index, result)`` as each job finishes (progress).
    """
    tasks = list(tasks)
    from collide import _validate as check

    jobs = default_jobs() if jobs is None else check.integer("jobs", jobs, 1)
    results = [None] * len(tasks)
    if jobs == 1 or len(tasks) <= 1:
        for i, args in enumerate(tasks):
            results[i] = fn(*args)
            if on_done:
                on_done(i, results[i])
        return results
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
        futures = {pool.submit(fn, *args): i for i, args in enumerate(tasks)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_done:
                on_done(i, results[i])
    return results
