"""Accuracy of the diffrax path (collide.ode) and of both paths' derivatives.

    python benchmarks/ode_accuracy.py        # about 2-4 minutes (reference + compiles)

Prints, for the force end at the default tolerances (Tsit5, rtol = atol = 1e-12), the
relative error of e and tau_c against the mpmath reference (collide.reference, 30
digits) for b from 0 to 1e8; and the relative difference of de/db and dtau_c/db between
method="ode" (jax.grad through the solve) and the fast path.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import collide  # noqa: E402,F401
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from collide import collision as col  # noqa: E402
from collide import ode  # noqa: E402
from collide.reference import reference  # noqa: E402


def main():
    b = np.array([0.0, 1e-8, 1e-3, 0.5, 5.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5, 1e6, 1e7,
                  1e8])
    refs = [reference(x, digits=30, geometric=False) for x in b]
    out = ode.solve(b, "force")
    e_err = np.abs(out["e"] / np.array([float(r.e_force) for r in refs]) - 1)
    t_err = np.abs(out["duration"] / np.array([float(r.duration_force) for r in refs]) - 1)
    print("force end, Tsit5, rtol = atol = 1e-12 (relative errors vs reference)")
    for row in zip(b, e_err, t_err, out["num_steps"]):
        print(f"  b = {row[0]:<8.3g} e {row[1]:.1e}  tau_c {row[2]:.1e}  steps {row[3]}")
    print(f"  max: e {e_err.max():.1e}, tau_c {t_err.max():.1e}")
    bj = jnp.array([1e-6, 0.1, 1.0, 30.0, 1e3])
    for end in ("force", "geometric"):
        for name, fn in (("e", col.restitution), ("tau_c", col.duration)):
            d_ode = jax.vmap(jax.grad(lambda x, f=fn, e=end: f(x, end=e, method="ode")))(bj)
            d_fast = jax.vmap(jax.grad(lambda x, f=fn, e=end: f(x, end=e)))(bj)
            rel = np.abs(np.asarray(d_ode) / np.asarray(d_fast) - 1)
            print(f"d{name}/db ({end}) ode vs fast at b = {np.asarray(bj)}: max {rel.max():.1e}")


if __name__ == "__main__":
    main()
