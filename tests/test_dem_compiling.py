"""The cold compile split over two processes (collide.dem.compiling), in fresh processes
with empty numba caches: the signatures it prefetches are those a plain compile asks for,
the second process's half is loaded from the cache, a broken second process changes
nothing, nor does one stopped for being slow or a signature numba refuses, a warm cache
starts none, and the results are the same bits."""

import json
import os
import subprocess
import sys
import tempfile

import pytest

# One run in a fresh process: the mode sets how the compile goes, then the kernel's
# callees' signatures and cache hits and a digest of a 40-step run are printed.
SCRIPT = r"""
import hashlib, json, sys
import numpy as np
from collide.dem import advance, chute_scene, initial_state, suggest_timestep
from collide.dem import compiling, kernel as K, simulate as S

mode = sys.argv[1]
signatures = compiling.signatures
if mode == "refused":  # a signature numba refuses (too few arguments) is left out
    def _refused(*args):
        sigs = signatures(*args)
        sigs["_drift"] = sigs["_drift"][:2]
        return sigs
    compiling.signatures = _refused
slow = []
if mode == "timeout":  # a second process that would take a minute: stopped after 0.5 s
    import subprocess
    compiling.WAIT_S = 0.5
    def _slow(sigs):
        slow.append(subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"]))
        return slow[0]
    compiling._start = _slow
if mode == "broken":  # a second process that fails at once
    compiling.sys.executable = "/bin/false"
if mode == "warm":  # the cache is warm: no second process may start
    def _no(sigs):
        raise AssertionError("a second process started on a warm cache")
    compiling._start = _no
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
    "slow": [c.poll() for c in slow],
}))
"""


def _run(mode, cache, processes=True):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    env.pop("COLLIDE_COMPILE_PROCESSES", None)
    if not processes:
        env["COLLIDE_COMPILE_PROCESSES"] = "1"
    r = subprocess.run([sys.executable, "-c", SCRIPT, mode], env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def runs():
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b, \
            tempfile.TemporaryDirectory() as c:
        out = {"plain": _run("plain", a, processes=False), "split": _run("split", b),
               "broken": _run("broken", c)}
        out["warm"] = _run("warm", b)  # (b: the cache the split compile left)
        for mode in ("refused", "timeout"):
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


def test_the_second_process_half_is_loaded_from_the_cache(runs):
    # In the split compile the closure found _rebuild in the cache (written by the
    # second process) and the other callees compiled here, once each.
    hits = runs["split"]["hits"]
    assert hits["_rebuild"] == 1
    assert all(hits[n] == 0 for n in hits if n != "_rebuild")
    split = runs["split"]
    assert split["have"] == {n: [w] for n, w in split["want"].items()}
    assert runs["plain"]["hits"] == {n: 0 for n in hits}


@pytest.mark.parametrize("mode", ["broken", "timeout"])
def test_a_failing_or_slow_second_process_leaves_the_compile_to_this_one(runs, mode):
    # (a process that fails at once; one that sleeps, killed after WAIT_S)
    run = runs[mode]
    assert run["slow"] == ([-9] if mode == "timeout" else [])
    assert run["hits"]["_rebuild"] == 0
    assert run["have"] == {n: [w] for n, w in run["want"].items()}


def test_a_signature_numba_refuses_is_left_to_the_closure(runs):
    # _drift's prefetch fails (two of its five arguments): compiled once, in the typing
    run = runs["refused"]
    assert run["have"] == {n: [w] for n, w in run["want"].items()}
    assert run["hits"]["_rebuild"] == 1


def test_the_same_bits_however_it_compiled(runs):
    digests = {m: r["digest"] for m, r in runs.items()}
    assert len(set(digests.values())) == 1, digests
