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
from concurrent.futures import ProcessPoolExecutor, as_completed

__all__ = ["Batch", "default_jobs", "map_jobs"]


def default_jobs() -> int:
    """The number of cores this process may use (``os.sched_getaffinity``)."""
    from collide import _cores

    return _cores.usable()


class Batch:
    """Jobs submitted to a ``spawn`` pool now, collected later (:meth:`results`), so that
    the caller can work meanwhile (``collide reproduce`` runs the cheap scripts while
    the Fig. 2 runs go). ``jobs = 1`` (or one task) computes in :meth:`results`."""

    def __init__(self, fn, tasks, jobs=None):
        from collide import _validate as check

        self.fn, self.tasks = fn, list(tasks)
        self.jobs = default_jobs() if jobs is None else check.integer("jobs", jobs, 1)
        self.pool, self.futures = None, {}
        self._others = set(multiprocessing.active_children())  # children not ours
        if self.jobs > 1 and len(self.tasks) > 1:
            self.pool = ProcessPoolExecutor(max_workers=min(self.jobs, len(self.tasks)),
                                            mp_context=multiprocessing.get_context("spawn"))
            self.futures = {self.pool.submit(fn, *args): i for i, args in enumerate(self.tasks)}

    def results(self, on_done=None) -> list:
        """The results in the order of the tasks; ``on_done(index, result)`` as each
        finishes. Shuts the pool down (also on an error or Ctrl-C)."""
        results = [None] * len(self.tasks)
        if self.pool is None:
            for i, args in enumerate(self.tasks):
                results[i] = self.fn(*args)
                if on_done:
                    on_done(i, results[i])
            return results
        try:
            for fut in as_completed(self.futures):
                i = self.futures[fut]
                results[i] = fut.result()
                if on_done:
                    on_done(i, results[i])
        finally:
            self.close()
        return results

    def close(self, kill: bool = False) -> None:
        """Cancel what has not started and wait for the rest; ``kill``: stop them now
        (SIGTERM: a DEM run loses at most what it did since its last checkpoint)."""
        if self.pool is None:  # (never started, or closed already)
            return
        pool, self.pool = self.pool, None
        if kill:  # the executor has no public way to stop a running job: stop its
            # processes (every child started since this batch), then wait for its
            # manager thread, which may start another meanwhile, and stop that too
            pool.shutdown(wait=False, cancel_futures=True)
            self._terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        if kill:
            self._terminate()

    def _terminate(self) -> None:
        ours = set(multiprocessing.active_children()) - self._others
        for proc in ours:
            proc.terminate()
        for proc in ours:
            proc.join()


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
    return Batch(fn, tasks, jobs).results(on_done)
