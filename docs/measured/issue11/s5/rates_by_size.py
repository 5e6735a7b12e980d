"""Rates per sphere of the kernel at several sizes, interleaved in one process (issue 11,
session 5). From the repository root: ``OMP_NUM_THREADS=1 python
docs/measured/issue11/s5/rates_by_size.py COPIES,COPIES,... SPHERE_STEPS ROUNDS``, e.g.
``1,2,3,4,8,16 6e6 5``: the settled chute of benchmarks/dem_throughput.py tiled COPIES
times, stepped by the compiled kernel directly; the median rate and the median of the
rounds' ratios to the first size."""
import sys, time
sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
base, dt = settled_base(0.5)
cs = [int(c) for c in sys.argv[1].split(",")]
total = float(sys.argv[2]); rounds = int(sys.argv[3])
setups = {}
fn = None
for c in cs:
    s = tiled(base, c)
    st = advance(s, initial_state(s), 10, dt)
    prm = S.params(s, dt)
    fn = K.make_advance(*S._flags(s), 1)
    setups[c] = (s, st, prm)
rates = {c: [] for c in cs}
for r in range(rounds):
    for c in cs:
        s, st, prm = setups[c]
        steps = max(1, int(total / s.n))
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        fn(k, prm, nbr, built, 1)
        t0 = time.perf_counter()
        out = fn(k, prm, nbr, built, steps)
        rates[c].append(s.n * steps / (time.perf_counter() - t0))
ref = np.array(rates[cs[0]])
for c in cs:
    r = np.array(rates[c])
    print(f"copies={c} N={setups[c][0].n} median {np.median(r):.3g}  paired ratio to first {np.median(r/ref):.3f}")
