"""Rates of the kernel for several thread counts, rounds alternating (issue 11, session 6).
From the repository root: ``OMP_NUM_THREADS=1 python docs/measured/issue11/s6/thread_efficiency.py COPIES ROUNDS 1 2``;
with ``NUMBA_NUM_THREADS=1`` the 2-strip kernel runs on one OS thread (its overhead alone)."""
import sys, time; sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import simulate as S, kernel as K
copies, rounds = int(sys.argv[1]), int(sys.argv[2]); Ts = [int(x) for x in sys.argv[3:]]
base, dt = settled_base(0.5)
s = tiled(base, copies); st = advance(s, initial_state(s), 10, dt); prm = S.params(s, dt)
steps = max(1, int(2e7 / s.n))
fns = {T: K.make_advance(*S._flags(s), T) for T in Ts}
for T, f in fns.items():
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st); f(k, prm, nbr, built, 2)
rates = {T: [] for T in Ts}
for r in range(rounds):
    for T in (Ts if r % 2 == 0 else Ts[::-1]):
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        t0 = time.perf_counter(); fns[T](k, prm, nbr, built, steps); rates[T].append(s.n * steps / (time.perf_counter() - t0))
r1 = np.array(rates[Ts[0]])
for T in Ts:
    print(f"N={s.n} T={T}: median {np.median(rates[T]):.3g}, ratio to T={Ts[0]} {np.median(np.array(rates[T]) / r1):.3f}")
