"""Where the two-thread speed-up goes: the serial kernel, the 2-strip kernel on one OS
thread, and on two (issue 11, session 10).

From the repository root::

    OMP_NUM_THREADS=1 python docs/measured/issue11/s10/threads_scaling.py COPIES ROUNDS [SPHERE_STEPS]

The same state of the tiled settled chute (N = 1000 COPIES) is stepped, round after
round in alternating order, by the serial kernel (``make_advance(..., 1)``) and by the
2-strip kernel (``make_advance(..., 2)``) with ``numba.set_num_threads`` 1 and 2. Prints
the medians of the rates and of the rounds' ratios: strips on one thread / serial (the
2-strip kernel's own cost), two threads / one thread (how the machine scales this work),
and two threads / serial (the speed-up the benchmark reports).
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

copies, rounds = int(sys.argv[1]), int(sys.argv[2])
ss = float(sys.argv[3]) if len(sys.argv) > 3 else 1e7
base, dt = settled_base(0.5)
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
steps = max(1, int(ss / s.n))
prm = S.params(s, dt)
cases = {"serial": (K.make_advance(*S._flags(s), 1), 2),
         "strips on 1 thread": (K.make_advance(*S._flags(s), 2), 1),
         "strips on 2 threads": (K.make_advance(*S._flags(s), 2), 2)}
for f, _ in cases.values():
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    f(k, prm, nbr, built, 2)  # compile
rates = {c: [] for c in cases}
for r in range(rounds):
    for c in (list(cases) if r % 2 == 0 else list(cases)[::-1]):
        f, threads = cases[c]
        numba.set_num_threads(threads)
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        t0 = time.perf_counter()
        out = f(k, prm, nbr, built, steps)
        rates[c].append(s.n * steps / (time.perf_counter() - t0))
numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
a = {c: np.array(v) for c, v in rates.items()}
print(f"N={s.n} steps={steps} rounds={rounds}, layer {numba.threading_layer()}: "
      + ", ".join(f"{c} {np.median(v):.3g}" for c, v in a.items()) + " sphere-steps/s")
for num, den in (("strips on 1 thread", "serial"), ("strips on 2 threads", "strips on 1 thread"),
                 ("strips on 2 threads", "serial")):
    q = a[num] / a[den]
    print(f"  {num} / {den}: {np.median(q):.3f} (q25 {np.quantile(q, .25):.3f}, "
          f"q75 {np.quantile(q, .75):.3f})")
