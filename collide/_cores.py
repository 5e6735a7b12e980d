"""The number of cores this process may use: one home for ``--jobs`` (paper_figures) and
the split compile (:mod:`collide.dem.compiling`)."""

import os


def usable() -> int:
    """Cores in this process's affinity mask (``os.sched_getaffinity``), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)
