"""The kernel's first compile, split over two processes when numba's cache is cold.

numba compiles one function at a time, under one lock, in one process. The serial
kernel's callees are independent of each other: the neighbour-list build with the
reorder (:func:`~collide.dem.kernel._rebuild`, which compiles ``build_list`` and
``build_cells``), and the six phases of a step. On a cold cache with two or more cores,
:func:`compiled` starts a second process that compiles ``_rebuild`` into numba's cache,
while this one compiles the phases; the phases are shared out through a pipe holding one
byte per phase (longest first), which each process reads when it is free, so the two
finish together whatever the load. The closure of :func:`~collide.dem.kernel.make_advance`
then finds every callee compiled or cached and compiles only itself. The second process
is a fork of this one on Linux when no other Python thread runs and JAX is not imported
(it starts with numba imported and set up), else a fresh interpreter. The code is the same, so are the results;
the measurements are in docs/measured/issue11/s14/ and s15/.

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

import multiprocessing
import os
import pickle
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numba
import numpy as np
from numba.core import types

from .. import _cores
from ..errors import InputError
from . import kernel as K

__all__ = ["compiled"]

#: seconds to wait for the second process (it takes 3-5 s here; then this one goes on)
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


#: what the second process compiles first (the neighbour-list build with the reorder)
FIRST = "_rebuild"

#: the step's phases, shared out between the two processes: each takes the next one left
#: (longest first, so the two finish close together), the second once it has done FIRST
SHARED = ("_finish_rows", "_pairs", "_drift", "_entries", "_touching", "_copy_velocities")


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
    first, shared = (FIRST, sigs[FIRST]), [(name, sigs[name]) for name in SHARED]
    fd = _tokens(len(shared))
    try:
        child = _start(first, shared, fd)
        try:
            _share(shared, fd)
            if child is not None:
                child.wait(WAIT_S)
        except BaseException as exc:  # (a timeout, Ctrl-C: leave no process behind)
            if child is not None:
                child.kill()
                child.wait()
            if not isinstance(exc, subprocess.TimeoutExpired):
                raise
    finally:
        os.close(fd)
    return fn


def _tokens(n):
    """The read end of a pipe that holds the bytes 0 to n - 1: whoever reads a byte
    compiles that shared callee (a read of one byte is atomic; an empty pipe reads b"")."""
    fd, w = os.pipe()
    with open(w, "wb") as pipe:
        pipe.write(bytes(range(n)))
    return fd


def _share(shared, fd):
    """Compile the shared callees ``[(name, signature)]`` whose bytes this process reads
    from the pipe ``fd``, until it is empty. One numba refuses is left to the closure's
    typing (the tests check that none is wrong)."""
    while token := os.read(fd, 1):
        name, sig = shared[token[0]]
        try:
            _compile_one(name, sig)
        except Exception:
            pass


def _compile_one(name, sig):
    getattr(K, name).compile(sig)


def _start(first, shared, fd):
    """The second process: it compiles ``first`` into numba's cache, then takes its share
    of ``shared`` from the pipe ``fd``. A fork of this one where that is safe, else a
    fresh interpreter; None if neither starts."""
    if _can_fork():
        try:
            return _fork(first, shared, fd)
        except Exception:  # (no fork: e.g. in a daemonic multiprocessing worker)
            pass
    return _spawn(first, shared, fd)


def _can_fork() -> bool:
    # Linux, no other Python thread (it could hold a lock the fork needs) and no JAX (its
    # runtime holds threads, and it warns at every fork)
    return (sys.platform.startswith("linux") and threading.active_count() == 1
            and "jax" not in sys.modules)


class _Forked:
    """A forked :class:`multiprocessing.Process` with the part of the
    :class:`subprocess.Popen` interface :func:`compiled` uses."""

    def __init__(self, process):
        self.process = process

    def wait(self, timeout=None):
        self.process.join(timeout)
        if self.process.exitcode is None:
            raise subprocess.TimeoutExpired("fork", timeout)
        return self.process.exitcode

    def kill(self):
        self.process.kill()

    def poll(self):
        return self.process.exitcode


def _fork(first, shared, fd):
    """A fork of this process (it starts with numba imported and set up: 1.1 s less than
    a fresh interpreter here; docs/measured/issue11/s15/)."""
    try:  # (numba's set-up, 0.5 s here: done before the fork, once for both)
        K._rebuild.targetctx.refresh()
    except Exception:
        pass
    process = multiprocessing.get_context("fork").Process(
        target=_forked, args=(first, shared, fd), daemon=True)
    with warnings.catch_warnings():  # (3.12+ warns of any thread, such as OpenBLAS's idle
        warnings.simplefilter("ignore", DeprecationWarning)  # ones; the fork uses none)
        process.start()
    return _Forked(process)


def _forked(first, shared, fd):
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    _second(first, shared, fd)


def _second(first, shared, fd):
    """What the second process does: ``first``, then its share of ``shared``."""
    _compile_one(*first)
    if fd is not None:
        _share(shared, fd)


def _spawn(first, shared, fd):
    """A fresh interpreter (None if it cannot start)."""
    if not sys.executable:  # (an embedded interpreter)
        return None
    fds = (fd,) if os.name == "posix" else ()
    root = str(Path(K.__file__).resolve().parents[2])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [x for x in [os.environ.get("PYTHONPATH")] if x]))
    try:
        child = subprocess.Popen(
            [sys.executable, "-P", "-c",  # (-P: this collide, not one in the cwd)
             "from collide.dem.compiling import _worker; _worker()"],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=env, pass_fds=fds)
        child.stdin.write(pickle.dumps((first, shared, fds[0] if fds else None)))
        child.stdin.close()
    except (OSError, pickle.PicklingError):
        return None
    return child


def _worker():
    """The spawned second process: :func:`_second` of the arguments pickled on stdin."""
    _second(*pickle.loads(sys.stdin.buffer.read()))
