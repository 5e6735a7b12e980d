"""Serial against 2 threads, one process, rounds interleaved (issue 11, session 16).

From the repository root::

    OMP_NUM_THREADS=1 python docs/measured/issue11/s16/threads_rounds.py COPIES ROUNDS [SPHERE_STEPS]

The benchmark's two-thread figure is the ratio of two medians of 5 rounds, each taken over
a few seconds; on this VM the serial rate alone moved by 30 % between runs. Here the serial
and the 2-thread kernels step the same state of the tiled settled chute (N = 1000 COPIES)
alternately, round after round, and the figure is the median of the rounds' own ratios
(wall time), with its quartiles. Every round must end with status 0 (no failed check).
"""
import sys
import time
from pathlib import Path

import numpy as np

root = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(root / "benchmarks"))
from dem_throughput import settled_base, tiled  # noqa: E402

from collide.dem import advance, initial_state  # noqa: E402
from collide.dem import kernel as K  # noqa: E402
from collide.dem import simulate as S  # noqa: E402

copies, rounds = int(sys.argv[1]), int(sys.argv[2])
ss = float(sys.argv[3]) if len(sys.argv) > 3 else 5e7
base, dt = settled_base(0.5)
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
steps = max(1, int(ss / s.n))
prm = S.params(s, dt)
fns = {T: K.make_advance(*S._flags(s), T) for T in (1, 2)}
for f in fns.values():
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    f(k, prm, nbr, built, 2)  # compile
wall = {T: [] for T in fns}
for r in range(rounds):
    for T in ((1, 2) if r % 2 == 0 else (2, 1)):
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        t0 = time.perf_counter()
        out = fns[T](k, prm, nbr, built, steps)
        wall[T].append(time.perf_counter() - t0)
        assert out[0] == 0, out[:3]
w1, w2 = np.array(wall[1]), np.array(wall[2])
x = w1 / w2
print(f"N={s.n} steps={steps} rounds={rounds}: serial {np.median(s.n * steps / w1):.3g}, "
      f"2 threads {np.median(s.n * steps / w2):.3g} sphere-steps per wall second; "
      f"speed-up, median of the rounds' ratios {np.median(x):.3f} "
      f"(q25 {np.quantile(x, .25):.3f}, q75 {np.quantile(x, .75):.3f}; min {x.min():.3f}, "
      f"max {x.max():.3f})")
