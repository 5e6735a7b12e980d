"""The serial step's three phases timed apart (issue 11, session 8; session 11: runs on
the kernel before and after phase 3 worked on flat views, so that one script times both).

From the repository root::

    OMP_NUM_THREADS=1 python docs/measured/issue11/s11/phase_probe.py [COPIES] [REPEATS]
    OMP_NUM_THREADS=1 PYTHONPATH=OTHER_CHECKOUT python docs/measured/issue11/s11/phase_probe.py

The settled chute of ``benchmarks/dem_throughput.py`` (N = 1000 COPIES) after 10 steps:
each phase of :mod:`collide.dem.kernel` (the same inlined functions the stepping loop
calls) is repeated REPEATS times on that frozen state, and one rebuild of the list
(with the per-entry arrays) is timed likewise; the kernel's own rate and its number of
rebuilds come from a 20 000-step call. ns per mobile sphere, medians of 7. A frozen
state repeats one contact pattern, so these are lower bounds of the phases' share of a
real step (the branch predictor and the caches see the same pattern every time).
"""
import sys
import time
from pathlib import Path

import numba
import numpy as np

root = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(root / "benchmarks"))
from dem_throughput import settled_base, tiled  # noqa: E402

from collide.dem import advance, initial_state  # noqa: E402
from collide.dem import kernel as K  # noqa: E402
from collide.dem import simulate as S  # noqa: E402

copies = int(sys.argv[1]) if len(sys.argv) > 1 else 1
R = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
base, dt = settled_base(0.5)
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
prm = S.params(s, dt)
fn = K.make_advance(*S._flags(s), 1)
FR, RO, DA = S._flags(s)
jit = numba.njit(fastmath=K._FASTMATH, error_model="numpy")


FLAT = hasattr(K, "_rows")  # session 11's kernel: phase 3 on flat views, with marks


@jit
def setup(k, p, nbr):
    sc = K._scratch(k.pos.shape[0], 1, nbr.size)
    vp, wp, forces, row_of, cl = sc[0], sc[1], sc[2], sc[3], sc[4]
    kap, row_of, cl = K._entries(k, p, nbr, row_of, cl)
    K._copy_velocities(k, vp, wp, p.n, True)
    return vp, wp, forces, row_of, cl, kap


@jit
def phase1(k, p, nbr, row_of, kap, cl, R):
    c = 0
    for _ in range(R):
        c = K._touching(k, p, nbr, row_of, kap, 0, k.start[p.n], cl)
    return c


@jit
def phase2(k, p, nbr, row_of, cl, c, kap, vp, wp, out, R):
    w = 0.0
    for _ in range(R):
        st, bi, bj, wv = K._pairs(k, p, nbr, row_of, cl, 0, c, kap, vp, wp, out, FR, RO, DA)
        w += wv + st + bi + bj
    return w


@jit
def phase3_2d(k, p, out, vp, wp, R):
    d = 0.0
    for _ in range(R):
        d2, mbad, mwhy, kbad = K._finish_rows(k, p, 0, p.n, out, vp, wp, 0.5 * p.dt, True,
                                              FR or DA, RO)
        d += d2 + mbad + mwhy + kbad  # (all results used: no check is optimised away)
    return d


@jit
def phase3_flat(k, p, out, vp, wp, R):
    f = K._rows(k, 0, p.n, vp, wp)
    o = out[:p.n].reshape(-1)
    marks = np.empty(p.n, dtype=np.uint8)
    d = 0.0
    for _ in range(R):
        d2, mbad, mwhy, kbad = K._finish_rows(f, p, o, marks, 0.5 * p.dt, True, FR or DA, RO)
        d += d2 + mbad + mwhy + kbad
    return d


phase3 = phase3_flat if FLAT else phase3_2d


@jit
def rebuild(k, p, nbr, vp, wp, row_of, cl, R):
    for _ in range(R):
        nbr = K._rebuild(k, p, nbr, vp, wp)
        kap, row_of, cl = K._entries(k, p, nbr, row_of, cl)
    return nbr


def fresh():
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    fn(k, prm, nbr, built, 0)  # builds the list
    return (k, nbr) + setup(k, prm, nbr)


n = prm.n
k, nbr, vp, wp, forces, row_of, cl, kap = fresh()
c = phase1(k, prm, nbr, row_of, kap, cl, 1)
print(f"kernel: {K.__file__} ({'flat' if FLAT else '2-D'} phase 3)")
print(f"N = {n}: {k.start[n] / n:.2f} list entries and {c / n:.2f} contacts per sphere")
times = {}
for name, f, args in (
        ("phase 1 (touching entries)", phase1, (k, prm, nbr, row_of, kap, cl, R)),
        ("phase 2 (pair forces)", phase2, (k, prm, nbr, row_of, cl, c, kap, vp, wp, forces[0], R)),
        ("phase 3 (kicks, drift, checks)", phase3, (k, prm, forces[0], vp, wp, R))):
    f(*args[:-1], 1)
    ts = []
    for _ in range(7):
        t0 = time.perf_counter()
        f(*args)
        ts.append(time.perf_counter() - t0)
    times[name] = np.median(ts) / R / n * 1e9
    print(f"{name}: {times[name]:.2f} ns per sphere")
print(f"sum: {sum(times.values()):.2f} ns per sphere")
k, nbr, vp, wp, forces, row_of, cl, kap = fresh()
rebuild(k, prm, nbr, vp, wp, row_of, cl, 1)
ts = []
for _ in range(7):
    t0 = time.perf_counter()
    rebuild(k, prm, nbr, vp, wp, row_of, cl, 100)
    ts.append(time.perf_counter() - t0)
tb = np.median(ts) / 100 / n * 1e9
k2, nbr2, built2 = S._kernel(s, S.Arrays.of(s), st)
t0 = time.perf_counter()
out = fn(k2, prm, nbr2, built2, 20000)
tk = (time.perf_counter() - t0) / 20000 / n * 1e9
print(f"one rebuild (list, reorder, per-entry arrays): {tb:.1f} ns per sphere; "
      f"the kernel: {out[2]} rebuilds in 20000 steps ({tb * out[2] / 20000:.2f} ns per "
      f"sphere-step), {tk:.2f} ns per sphere-step in all")
