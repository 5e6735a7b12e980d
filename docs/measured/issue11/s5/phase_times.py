"""Time the kernel's phases apart (issue 11, session 5): phase 1 alone, 1+2, the three, and the
kernel itself, serial, in calls of REPS steps from the same state. From the repository root:
``OMP_NUM_THREADS=1 python docs/measured/issue11/s5/phase_times.py COPIES REPS``."""
import sys, time
sys.path.insert(0, "benchmarks")
import numba, numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
base, dt = settled_base(0.5)
s = tiled(base, int(sys.argv[1]))
st = advance(s, initial_state(s), 10, dt)
prm = S.params(s, dt)
fr, ro, da = S._flags(s)
@numba.njit(fastmath=K._FASTMATH)
def ph(k, p, nbr, reps, upto):
    n = p.n
    vp, wp, acc, row_of, cl = K._scratch(k.pos.shape[0], 1, nbr.size)
    kap, row_of, cl = K._entries(k, p, nbr, row_of, cl)
    K._copy_velocities(k, vp, wp, n, True)
    tot = 0.0
    for r in range(reps):
        c = K._touching(k, p, nbr, row_of, 0, k.start[n], cl)
        tot += c
        if upto >= 2:
            st, bi, bj, wv = K._pairs(k, p, nbr, row_of, cl, 0, c, kap, vp, wp, acc[0],
                                      True, True, True)
            tot += wv
        if upto >= 3:  # h = 0, no drift: phase 3 without moving anything
            d2, mb, mw, kb = K._finish_rows(k, p, 0, n, acc[0], vp, wp, 0.5 * p.dt, True, True, True)
            tot += d2
    return tot
k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
out = K.make_advance(fr, ro, da, 1)(k, prm, nbr, built, 1)
nbr = out[3]
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 150
k0 = k
import copy
def fresh():
    return K.Kernel(*[a.copy() for a in k0])
for u in (1, 2, 3):
    ph(fresh(), prm, nbr, 1, u)
full = K.make_advance(fr, ro, da, 1)
res = {1: [], 2: [], 3: [], 4: []}
for r in range(int(3e7 / (reps * s.n)) + 3):
    for u in (1, 2, 3):
        kk = fresh()
        t0 = time.perf_counter(); ph(kk, prm, nbr, reps, u); res[u].append((time.perf_counter() - t0) / (reps * s.n) * 1e9)
    kk = fresh()
    t0 = time.perf_counter(); full(kk, prm, nbr.copy(), True, reps); res[4].append((time.perf_counter() - t0) / (reps * s.n) * 1e9)
m = {u: np.median(v) for u, v in res.items()}
print(f"N={s.n} ns per sphere-step: phase1 {m[1]:.2f}, +phase2 {m[2]-m[1]:.2f}, +phase3 {m[3]-m[2]:.2f}, total {m[3]:.2f}; the kernel {m[4]:.2f}")
