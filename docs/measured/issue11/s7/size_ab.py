"""Rates per sphere of several sizes in ONE process, rounds alternating (issue 11, session 7).
``OMP_NUM_THREADS=1 python docs/measured/issue11/s7/size_ab.py 1 4 16`` (copies of the 1000-sphere chute)."""
import sys, time
sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
base, dt = settled_base(0.5)
sizes = [int(c) for c in sys.argv[1:]]
prep = {}
for c in sizes:
    s = tiled(base, c); st = advance(s, initial_state(s), 10, dt)
    prep[c] = (s, st, S.params(s, dt), K.make_advance(*S._flags(s), 1))
rates = {c: [] for c in sizes}
for r in range(10):
    for c in (sizes if r % 2 == 0 else sizes[::-1]):
        s, st, prm, fn = prep[c]
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        steps = int(2e7 / s.n)
        t0 = time.perf_counter(); out = fn(k, prm, nbr, built, steps); t = time.perf_counter() - t0
        rates[c].append(s.n * steps / t)
for c in sizes:
    print(c * 1000, f"median {np.median(rates[c]):.3g}", "ratio to first", f"{np.median(np.array(rates[c]) / np.array(rates[sizes[0]])):.3f}")
