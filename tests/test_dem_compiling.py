"""The cold compile split over two processes (collide.dem.compiling), in fresh processes
with empty numba caches: the signatures it prefetches are those a plain compile asks for,
each callee is compiled once, by one of the two (forked or spawned), and what the second
compiled is loaded from the cache; a broken second process changes nothing, nor does one
stopped for being slow or a signature numba refuses; a warm cache starts none, and the
results are the same bits."""

import json
import os
import subprocess
import sys
import tempfile

import pytest

# One run in a fresh process: the mode sets how the compile goes, then the kernel's
# callees' signatures and cache hits and a digest of a 40-step run are printed.
SCRIPT = r"""
import hashlib, json, os, sys, time
import numpy as np
from collide.dem import advance, chute_scene, initial_state, suggest_timestep
from collide.dem import compiling, kernel as K, simulate as S

mode, log = sys.argv[1], sys.argv[2]
parent = os.getpid()
one = compiling._compile_one
def _logged(name, sig):  # (in both processes where they fork: who compiled what)
    one(name, sig)
    with open(log, "a") as f:
        f.write(json.dumps([os.getpid() == parent, name]) + "\n")
compiling._compile_one = _logged
if mode in ("split", "spawn"):  # this process holds its first phase until the second one
    import glob                 # has cached _rebuild: the second then takes the next one
    def _held(name, sig, first=[True]):
        while first and os.getpid() == parent and time.time() - t0 < 120 and not glob.glob(
                os.path.join(os.environ["NUMBA_CACHE_DIR"], "**", "*_rebuild*.nbi"),
                recursive=True):
            time.sleep(0.01)
        first.clear()
        _logged(name, sig)
    t0 = time.time()
    compiling._compile_one = _held
signatures = compiling.signatures
if mode == "refused":  # a signature numba refuses (too few arguments) is left out
    def _refused(*args):
        sigs = signatures(*args)
        sigs["_drift"] = sigs["_drift"][:2]
        return sigs
    compiling.signatures = _refused
if mode in ("spawn", "broken-spawn"):  # no fork: a fresh interpreter
    def _no_fork(*args):
        raise OSError("no fork here")
    compiling._fork = _no_fork
if mode == "broken":  # a forked second process that fails at once
    compiling._second = lambda *args: os._exit(3)
if mode == "broken-spawn":  # a spawned one that fails at once
    compiling.sys.executable = "/bin/false"
if mode == "timeout":  # a second process that takes a callee and hangs: stopped after 0.5 s
    compiling.WAIT_S = 0.5
    def _slow(first, shared, fd):
        os.read(fd, 1)
        time.sleep(60)
    compiling._second = _slow
if mode == "warm":  # the cache is warm: no second process may start
    def _no(*args):
        raise AssertionError("a second process started on a warm cache")
    compiling._start = _no
children = []
start = compiling._start
def _kept(*args):
    children.append(start(*args))
    return children[-1]
compiling._start = _kept
if mode == "plain":  # a second choice of terms first (flags False are literals too)
    other = chute_scene(n_particles=60, length=1.0, seed=4, friction=False, rotation=False)
    st = initial_state(other)
    advance(other, st, 5, suggest_timestep(other))
    k, nbr, _ = S._kernel(other, S.Arrays.of(other), st)
    want = signatures(k, S.params(other, 0.0), nbr, False, False, True)
    other = {n: str(sig) for n, sig in want.items()}
else:
    other = {}
scene = chute_scene(n_particles=120, length=1.5, seed=3)
st = initial_state(scene)
st = advance(scene, st, 40, suggest_timestep(scene))
k, nbr, _ = S._kernel(scene, S.Arrays.of(scene), st)
want = signatures(k, S.params(scene, 0.0), nbr, scene.friction, scene.rotation,
                  scene.damping)
h = hashlib.sha256()
for f in ("positions", "velocities", "spins", "accelerations"):
    h.update(np.ascontiguousarray(getattr(st, f)).tobytes())
print(json.dumps({
    "digest": h.hexdigest(),
    "want": {n: str(sig) for n, sig in want.items()},
    "other": other,
    "have": {n: [str(s) for s in getattr(K, n).signatures] for n in want},
    "hits": {n: sum(getattr(K, n).stats.cache_hits.values()) for n in want},
    "exits": [None if c is None else c.poll() for c in children],
    "log": [json.loads(x) for x in open(log)] if os.path.exists(log) else [],
}))
"""


def _run(mode, cache, processes=True):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    env.pop("COLLIDE_COMPILE_PROCESSES", None)
    if not processes:
        env["COLLIDE_COMPILE_PROCESSES"] = "1"
    log = os.path.join(cache, f"{mode}.log")
    r = subprocess.run([sys.executable, "-c", SCRIPT, mode, log], env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def runs():
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        out = {"plain": _run("plain", a, processes=False), "split": _run("split", b)}
        out["warm"] = _run("warm", b)  # (b: the cache the split compile left)
        for mode in ("spawn", "broken", "broken-spawn", "refused", "timeout"):
            with tempfile.TemporaryDirectory() as d:
                out[mode] = _run(mode, d)
        yield out


def test_prefetched_signatures_are_those_a_plain_compile_asks_for(runs):
    # A plain compile (no second process) records what the closure's typing asked for:
    # for two choices of terms, each callee must have exactly the signatures
    # compiling.signatures() names (one where a callee does not depend on them).
    plain = runs["plain"]
    for n, have in plain["have"].items():
        assert sorted(have) == sorted({plain["want"][n], plain["other"][n]}), n
    assert plain["want"]["_pairs"] != plain["other"]["_pairs"]
    assert runs["plain"]["exits"] == [] and runs["warm"]["exits"] == []


def _compiled_here(run):
    return sorted(name for here, name in run["log"] if here)


@pytest.mark.parametrize("mode", ["split", "spawn"])
def test_each_callee_is_compiled_once_in_one_of_the_two_processes(runs, mode):
    # The second process compiled _rebuild and took some of the phases (this one held
    # its first until _rebuild was cached), this one the rest; what the second compiled
    # is a cache hit here, the closure compiled nothing again.
    run = runs[mode]
    want = sorted(run["want"])
    assert run["exits"] == [0]
    hits = {n for n, h in run["hits"].items() if h}
    assert all(h in (0, 1) for h in run["hits"].values())
    here = _compiled_here(run)
    assert "_rebuild" in hits and len(hits) >= 2  # (_rebuild and at least one phase)
    assert sorted(hits | set(here)) == want and not hits & set(here)
    assert run["have"] == {n: [w] for n, w in run["want"].items()}
    if mode == "split":  # (forked: its own log says what it compiled)
        there = sorted(name for h, name in run["log"] if not h)
        assert there == sorted(hits)
    assert runs["plain"]["hits"] == {n: 0 for n in run["hits"]}


@pytest.mark.parametrize("mode", ["broken", "broken-spawn", "timeout"])
def test_a_failing_or_slow_second_process_leaves_the_compile_to_this_one(runs, mode):
    # (forked or spawned, it fails at once; forked, it takes a phase and hangs, and is
    # killed after WAIT_S: the closure compiles that phase and _rebuild itself)
    run = runs[mode]
    # (a spawned one can be gone before its arguments are written: then it is None)
    assert run["exits"][0] in {"broken": [3], "broken-spawn": [1, None], "timeout": [-9]}[mode]
    assert len(run["exits"]) == 1
    assert run["hits"] == {n: 0 for n in run["want"]}
    assert run["have"] == {n: [w] for n, w in run["want"].items()}
    here = _compiled_here(run)
    if mode == "timeout":  # (one phase was taken by the hanging process)
        assert len(here) == len(run["want"]) - 2 and "_rebuild" not in here
    else:
        assert here == sorted(set(run["want"]) - {"_rebuild"})


def test_a_signature_numba_refuses_is_left_to_the_closure(runs):
    # _drift's prefetch fails (two of its five arguments): compiled once, in the typing
    run = runs["refused"]
    assert run["have"] == {n: [w] for n, w in run["want"].items()}
    assert run["hits"]["_rebuild"] == 1
    assert "_drift" not in _compiled_here(run)


def test_the_same_bits_however_it_compiled(runs):
    digests = {m: r["digest"] for m, r in runs.items()}
    assert len(set(digests.values())) == 1, digests


def test_it_forks_only_where_that_is_safe(monkeypatch):
    # Linux, no other Python thread, no JAX; otherwise a fresh interpreter
    from collide.dem import compiling

    monkeypatch.setattr(compiling.sys, "platform", "linux")
    monkeypatch.setattr(compiling.threading, "active_count", lambda: 1)
    monkeypatch.delitem(sys.modules, "jax", raising=False)
    assert compiling._can_fork()
    monkeypatch.setitem(sys.modules, "jax", sys)
    assert not compiling._can_fork()
    monkeypatch.delitem(sys.modules, "jax")
    monkeypatch.setattr(compiling.sys, "platform", "darwin")
    assert not compiling._can_fork()
    monkeypatch.setattr(compiling.sys, "platform", "linux")
    monkeypatch.setattr(compiling.threading, "active_count", lambda: 2)
    assert not compiling._can_fork()
