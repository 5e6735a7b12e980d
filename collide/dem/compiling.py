"""The kernel's first compile, split over two processes when numba's cache is cold.

numba compiles one function at a time, under one lock, in one process. The serial
kernel's callees fall into two independent halves: the neighbour-list build with the
reorder (:func:`~collide.dem.kernel._rebuild`, which compiles ``build_list`` and
``build_cells``), and the phases of a step with the per-entry arrays and the drift.
On a cold cache with two or more cores, :func:`compiled` starts a second Python
process that compiles the first half into numba's cache while this one compiles the
second; the closure of :func:`~collide.dem.kernel.make_advance` then finds every callee
compiled or cached and compiles only itself (0.78x the one-process cold compile of
the default scene here: docs/measured/issue11/s14/). The code is the same, so are the
results.

The signatures are those the closure's own typing asks for (``signatures()``;
tests/test_dem_compiling.py checks them against a plain compile). A wrong one would
only compile a function twice (or, if numba refused it, compile it later, in the
closure's typing). Anything that goes wrong in the second process leaves the compile to
this one, as without it; a timeout or Ctrl-C stops it. The environment variable
``COLLIDE_COMPILE_PROCESSES`` is 2 (or unset: the default) or 1 (always one process).
It reads numba's private cache index (``Dispatcher._cache``) to tell a cold cache from a
warm one.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
from numba.core import types

from .. import _cores
from ..errors import InputError
from . import kernel as K

__all__ = ["compiled"]

#: seconds to wait for the second process (it takes 5-7 s here; then this one goes on)
WAIT_S = 120.0


def signatures(k, p, nbr, friction, rotation, damping):
    """{callee name: numba argument types} of the serial closure's callees for the
    :class:`~collide.dem.kernel.Kernel` k, :class:`~collide.dem.kernel.Params` p and list
    storage nbr (the types its arrays have there: see ``make_advance``)."""
    t = numba.typeof
    lit = types.literal
    f64 = types.float64
    use_vel = damping or friction
    pos, radii, start, pt = t(k.pos), t(k.radii), t(k.start), t(p)
    i32 = t(np.empty(0, np.int32))  # row_of, cl (and nbr)
    kap = vp = out = t(np.empty((0, 2)))
    wp = flat = t(np.empty(0))
    rows = t(K._Rows(*(np.empty(0),) * len(K._Rows._fields)))
    return {
        "_rebuild": (t(k), pt, t(nbr), vp, wp),
        "_entries": (pos, radii, start, pt, t(nbr), i32, i32),
        "_drift": (rows, pt, f64, lit(use_vel), lit(rotation)),
        "_touching": (pos, radii, t(nbr), i32, kap, lit(0), start.dtype, i32),
        "_pairs": (pos, radii, pt, t(nbr), i32, i32, lit(0), types.int64, kap, vp, wp, out,
                   lit(friction), lit(rotation), lit(damping)),
        "_finish_rows": (rows, pt, flat, t(np.empty(0, np.uint8)), f64, types.boolean,
                         lit(use_vel), lit(rotation)),
        "_copy_velocities": (t(k.vel), t(k.spin), vp, wp, types.int64, lit(rotation)),
    }


#: the half the second process compiles (the rest is compiled here)
CHILD = ("_rebuild",)


def _is_cached(fn, args) -> bool:
    # (the index only: loading the entry here would load it twice, +0.04 s per process)
    try:
        key = fn._cache._index_key(tuple(map(numba.typeof, args)), fn.targetctx.codegen())
        return key in fn._cache._cache_file._load_index()
    except Exception:  # (numba's internals changed, or no cache: take it as warm)
        return True


def _processes() -> int:
    """``COLLIDE_COMPILE_PROCESSES``: 2 (unset or empty: the default) or 1."""
    value = os.environ.get("COLLIDE_COMPILE_PROCESSES", "").strip()
    if value not in ("", "1", "2"):
        raise InputError(f"COLLIDE_COMPILE_PROCESSES = {value!r} is invalid: must be 1 (compile "
                         "in one process) or 2 (a cold compile in two; the default)")
    return int(value or 2)


def compiled(friction: bool, rotation: bool, damping: bool, threads: int, k, p, nbr):
    """:func:`~collide.dem.kernel.make_advance`'s function, compiled for these arguments
    (called with ``built`` and ``nsteps`` next). Internal to :mod:`collide.dem.simulate`,
    which builds the arguments."""
    fn = K.make_advance(friction, rotation, damping, threads)
    if (_processes() == 1 or threads > 1 or fn.overloads or _cores.usable() < 2
            or _is_cached(fn, (k, p, nbr, True, 0))):
        return fn
    sigs = signatures(k, p, nbr, friction, rotation, damping)
    child = _start({name: sigs[name] for name in CHILD})
    try:
        _prefetch({name: sig for name, sig in sigs.items() if name not in CHILD})
        if child is not None:
            child.wait(WAIT_S)
    except BaseException as exc:  # (a timeout, Ctrl-C: leave no process behind)
        if child is not None:
            child.kill()
            child.wait()
        if not isinstance(exc, subprocess.TimeoutExpired):
            raise
    return fn


def _prefetch(sigs):
    """Compile {name: signature} here; one numba refuses is left to the closure's typing
    (the tests check that none is wrong)."""
    for name, sig in sigs.items():
        try:
            getattr(K, name).compile(sig)
        except Exception:
            pass


def _start(sigs):
    """The second process, compiling ``sigs`` into numba's cache (None if it cannot
    start)."""
    if not sys.executable:  # (an embedded interpreter)
        return None
    root = str(Path(K.__file__).resolve().parents[2])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [x for x in [os.environ.get("PYTHONPATH")] if x]))
    try:
        child = subprocess.Popen(
            [sys.executable, "-P", "-c",  # (-P: this collide, not one in the cwd)
             "from collide.dem.compiling import _worker; _worker()"],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=env)
        child.stdin.write(pickle.dumps(sigs))
        child.stdin.close()
    except (OSError, pickle.PicklingError):
        return None
    return child


def _worker():
    """The second process: compile the pickled {name: signature} from stdin."""
    for name, sig in pickle.loads(sys.stdin.buffer.read()).items():
        getattr(K, name).compile(sig)
