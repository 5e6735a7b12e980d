"""The contact laws, one home for both solvers.

Generated from :mod:`collide.symbolic` into ``collide/_generated.py`` as plain
arithmetic, so the same functions run on floats, NumPy and JAX arrays and
inside numba kernels (``numba.njit(normal_force_clipped)``).

.. math::

    F_n = \\kappa \\xi^{3/2} + \\tfrac32 A \\kappa \\sqrt{\\xi}\\,\\dot\\xi
    \\quad\\text{(eqs. 2-3)},\\qquad
    F_t = -\\operatorname{sign}(v_t)\\min(\\gamma_t |v_t|, \\mu F_n).
"""

from ._generated import (
    damping_b,
    dimensionless_force,
    dimensionless_rhs,
    effective_mass,
    elastic_duration,
    effective_radius,
    hertz_energy,
    hertz_kappa,
    normal_force,
    normal_force_clipped,
    radius_F,
    sphere_mass,
    sphere_inertia,
    tangential_force,
    tau0,
    xi0,
)

__all__ = [
    "damping_b", "dimensionless_force", "dimensionless_rhs", "effective_mass",
    "effective_radius", "elastic_duration", "hertz_energy", "hertz_kappa", "normal_force", "normal_force_clipped",
    "radius_F", "sphere_inertia", "sphere_mass", "tangential_force", "tau0", "xi0",
]
