"""The DEM kernel's rate alone, for comparing two checkouts side by side.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_kernel_rate.py COPIES [--threads 1 2]
        [--sphere-steps 2e7] [--rounds 3]
    # another checkout's kernel on the same state, e.g. 0.2.0's:
    git worktree add /tmp/old 58b1224
    OMP_NUM_THREADS=1 PYTHONPATH=/tmp/old python benchmarks/dem_kernel_rate.py 64

The settled 1000-sphere chute of ``dem_throughput.py`` tiled COPIES times along the flow
(N = 1000 COPIES) is stepped by the compiled kernel (``make_advance``) directly, from
the same state each round, ``--sphere-steps`` / N steps per call; for each thread count
the median, min and max of the rounds' rates (mobile-sphere steps per wall second) are
printed. Alternate the checkouts' processes and compare medians; nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from dem_throughput import settled_base, tiled  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("copies", type=int)
    p.add_argument("--threads", type=int, nargs="+", default=[1])
    p.add_argument("--sphere-steps", type=float, default=2e7)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args(argv)
    from collide.dem import advance, initial_state
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    base, dt = settled_base(0.5)
    s = tiled(base, args.copies)
    st = advance(s, initial_state(s), 10, dt)
    prm = S.params(s, dt)
    steps = max(1, int(args.sphere_steps / s.n))
    fns = {T: K.make_advance(*S._flags(s), T) for T in args.threads}
    for fn in fns.values():  # compile or load
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        fn(k, prm, nbr, built, 2)
    rates = {T: [] for T in fns}
    for _ in range(args.rounds):
        for T, fn in fns.items():
            k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
            t0 = time.perf_counter()
            fn(k, prm, nbr, built, steps)
            rates[T].append(s.n * steps / (time.perf_counter() - t0))
    for T, r in rates.items():
        r = np.array(r)
        print(f"N={s.n} threads={T} steps={steps}: median {np.median(r):.3g} min {r.min():.3g} "
              f"max {r.max():.3g} mobile-sphere steps/s")
    return rates


if __name__ == "__main__":
    main()
