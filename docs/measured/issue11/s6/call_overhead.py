"""Per-call cost of collide.dem.advance at N = 1000 COPIES (issue 11, session 6).
From the repository root: ``OMP_NUM_THREADS=1 python docs/measured/issue11/s6/call_overhead.py COPIES``.
Median wall times of calls of 1, 2 and 11 steps on 1 and 2 threads, and of the
state<->kernel conversions (``_kernel``, ``_state``, ``Arrays.of``) alone."""
import sys, time; sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import simulate as S, kernel as K
base, dt = settled_base(0.5)
s = tiled(base, int(sys.argv[1])); st = advance(s, initial_state(s), 10, dt)
advance(s, st, 2, dt, threads=2)
for T in (1, 2):
    for n in (1, 2, 11):
        ts=[]
        for r in range(7):
            t0=time.perf_counter(); advance(s, st, n, dt, threads=T); ts.append(time.perf_counter()-t0)
        print(T, n, f"{np.median(ts)*1e3:.2f} ms")
# pieces
arr = S.Arrays.of(s)
ts=[]
for r in range(7):
    t0=time.perf_counter(); k, nbr, built = S._kernel(s, arr, st); ts.append(time.perf_counter()-t0)
print("_kernel", f"{np.median(ts)*1e3:.2f} ms")
ts=[]
for r in range(7):
    t0=time.perf_counter(); S._state(k, nbr, s, 0, 0.0, int(k.start[s.n])); ts.append(time.perf_counter()-t0)
print("_state", f"{np.median(ts)*1e3:.2f} ms")
ts=[]
for r in range(7):
    t0=time.perf_counter(); arr = S.Arrays.of(s); ts.append(time.perf_counter()-t0)
print("Arrays.of", f"{np.median(ts)*1e3:.2f} ms")
