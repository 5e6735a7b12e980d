"""How much of the serial step at N = 1000 the list rebuilds take (issue 11, session 5).
From the repository root: ``OMP_NUM_THREADS=1 python docs/measured/issue11/s5/rebuild_share.py COPIES STEPS``.
The kernel's phases in a bare loop (no rebuild: the list goes stale, so a fast bound only),
with a run-time drift flag, with the rebuild branch, and the kernel itself, in calls of STEPS steps."""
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

@numba.njit(fastmath=K._FASTMATH)
def bare(k, p, nbr, reps, variant):
    n = p.n
    h = 0.5 * p.dt
    vp, wp, forces, row_of, cl = K._scratch(k.pos.shape[0], 1, nbr.size)
    kap, row_of, cl = K._entries(k, p, nbr, row_of, cl)
    K._copy_velocities(k, vp, wp, n, True)
    tot = 0.0
    lim2 = (0.5 * p.skin) ** 2
    need = False
    for r in range(reps):
        if variant >= 2 and need:
            nbr = K._rebuild(k, p, nbr, vp, wp)
            kap, row_of, cl = K._entries(k, p, nbr, row_of, cl)
        c = K._touching(k, p, nbr, row_of, 0, k.start[n], cl)
        st, bi, bj, wv = K._pairs(k, p, nbr, row_of, cl, 0, c, kap, vp, wp, forces[0], True, True, True)
        if variant >= 1:
            d2, mb, mw, kb = K._finish_rows(k, p, 0, n, forces[0], vp, wp, h, r < reps, True, True)
        else:
            d2, mb, mw, kb = K._finish_rows(k, p, 0, n, forces[0], vp, wp, h, True, True, True)
        need = d2 > lim2
        tot += d2 + wv
    return tot
k0, nbr, built = S._kernel(s, S.Arrays.of(s), st)
full = K.make_advance(*S._flags(s), 1)
out = full(k0, prm, nbr, built, 1); nbr = out[3]
fresh = lambda: K.Kernel(*[a.copy() for a in k0])
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 150
names = ["bare", "runtime drift", "+rebuild branch", "kernel"]
for v in range(3):
    bare(fresh(), prm, nbr, 1, v)
res = {nm: [] for nm in names}
for r in range(max(3, int(3e7 / (reps * s.n)))):
    for v, nm in enumerate(names):
        kk = fresh()
        t0 = time.perf_counter()
        if v < 3:
            bare(kk, prm, nbr.copy(), reps, v)
        else:
            full(kk, prm, nbr.copy(), True, reps)
        res[nm].append(s.n * reps / (time.perf_counter() - t0))
for nm, v in res.items():
    print(f"N={s.n} reps={reps} {nm}: {np.median(v):.3g}")
