"""Kernel rate against the Verlet skin (issue 11, session 6).
From the repository root: ``OMP_NUM_THREADS=1 python docs/measured/issue11/s6/skin_sweep.py COPIES ROUNDS F1 F2 ...``
(skins F x the mean radius, the first the reference; rounds alternate the order)."""
import sys, time; sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import simulate as S, kernel as K
copies, rounds = int(sys.argv[1]), int(sys.argv[2])
base, dt = settled_base(0.5)
s0 = tiled(base, copies)
R = float(np.mean(s0.radii))
fracs = [float(x) for x in sys.argv[3:]]
steps = max(100, int(1e7 / s0.n))
cases = {}
for f in fracs:
    s = s0.replace(skin=f * R)
    st = advance(s, initial_state(s), 10, dt)
    cases[f] = (s, st)
fn = K.make_advance(*S._flags(s0), 1)
rates = {f: [] for f in fracs}; builds = {}
for r in range(rounds):
    for f in (fracs if r % 2 == 0 else fracs[::-1]):
        s, st = cases[f]
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        prm = S.params(s, dt)
        t0 = time.perf_counter(); out = fn(k, prm, nbr, built, steps); rates[f].append(s.n * steps / (time.perf_counter() - t0))
        builds[f] = (out[2], int(k.start[s.n]) / s.n)
ref = np.array(rates[fracs[0]])
for f in fracs:
    print(f"N={s0.n} skin={f:.2f} R: median {np.median(rates[f]):.3g}  vs first {np.median(np.array(rates[f]) / ref):.3f}  builds/{steps} steps {builds[f][0]}, entries/sphere {builds[f][1]:.2f}")
