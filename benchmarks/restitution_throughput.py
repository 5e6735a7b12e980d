"""Throughput of the fast evaluator: NumPy path and jax path (jit, vmap, grad).

    python benchmarks/restitution_throughput.py [--n 1000000] [--repeat 7]

Prints values per second (median of ``repeat`` runs, CPU time of this process) for
e(b) and tau_c(b) at b uniform in [0, 1e3] and log-uniform in [1e-8, 1e8], for
scalar calls of the public function, and for the jitted jax value and derivative.
Also prints the machine's load average: timings under load are upper bounds.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import collide  # noqa: E402,F401  (float64)
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from collide import collision as col  # noqa: E402


def median_rate(fn, n, repeat):
    fn()  # warm-up (compilation)
    times = []
    for _ in range(repeat):
        t = time.process_time()
        jax.block_until_ready(fn())
        times.append(time.process_time() - t)
    return n / float(np.median(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10**6)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    samples = {"uniform [0, 1e3]": rng.uniform(0, 1e3, args.n),
               "log-uniform [1e-8, 1e8]": 10 ** rng.uniform(-8, 8, args.n)}
    print(f"load average {os.getloadavg()[0]:.1f}; n = {args.n}; median of {args.repeat}")
    for label, b in samples.items():
        bj = jnp.asarray(b)
        rows = {
            "numpy e": (lambda: col.restitution(b), args.n),
            "numpy tau_c": (lambda: col.duration(b), args.n),
            "jax jit e": (lambda f=jax.jit(col.restitution): f(bj), args.n),
            "jax jit vmap grad e": (lambda f=jax.jit(jax.vmap(jax.grad(col.restitution))):
                                    f(bj), args.n),
            "jax jit tau_c": (lambda f=jax.jit(col.duration): f(bj), args.n),
        }
        for name, (fn, n) in rows.items():
            print(f"{label:24s} {name:22s} {median_rate(fn, n, args.repeat):.3g} values/s")
    k = 20000
    print(f"{'scalar calls':24s} {'numpy e(0.1)':22s} "
          f"{median_rate(lambda: [col.restitution(0.1) for _ in range(k)], k, 3):.3g} calls/s")


if __name__ == "__main__":
    main()
