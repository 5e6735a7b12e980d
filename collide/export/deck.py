"""Pieces of a LAMMPS deck shared by the scene and the two-sphere exports.

The contact is ``pair_style granular`` of LAMMPS "29 Sep 2021" (Debian's ``lammps``):

.. math::

    F_n = \\tfrac43 E_{\\rm eff}\\sqrt{R^{\\rm eff}\\delta}\\,\\delta
          - \\eta_{n0}\\, m^{\\rm eff}\\sqrt{R^{\\rm eff}\\delta}\\; v_n ,
    \\qquad E_{\\rm eff} = \\frac{E}{2(1-\\nu^2)}

(``hertz/material E eta_n0 nu damping viscoelastic``), clipped at zero by
``limit_damping``. With E = Y and nu of our material this is
:math:`\\kappa\\xi^{3/2} + \\tfrac32 A\\kappa\\sqrt\\xi\\,\\dot\\xi` of eqs. (2)-(3) exactly
when :math:`\\eta_{n0} m^{\\rm eff} = A\\,Y/(1-\\nu^2)` (:mod:`collide.export.classes`).

``tangential linear_nohistory x_gamma mu`` gives
:math:`F_t = -\\hat v_t \\min(\\mu |F_n|,\\; x_\\gamma \\eta_{n0} m^{\\rm eff}
\\sqrt{R^{\\rm eff}\\delta}\\,|v_t|)`: the Coulomb cap is ours exactly, the viscous
branch is LAMMPS's normal damping coefficient times x_gamma, so it grows as
:math:`\\sqrt\\delta` where our :math:`\\gamma_t` is constant. See
:func:`tangential_factor` for the mapping.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["HEADER", "pair_coeff_lines", "write_data", "tangential_factor", "fmt"]

#: the deck's preamble: SI units, finite spheres, ghost velocities for the granular pair
HEADER = """\
# written by collide.export ({what})
units           si
dimension       {dimension}
atom_style      sphere
atom_modify     map array
boundary        {boundary}
newton          off
comm_modify     vel yes
"""


def fmt(x: float) -> str:
    """A float in LAMMPS syntax, round-trip exact."""
    return repr(float(x))


def pair_coeff_lines(E: float, nu: float, eta: np.ndarray, x_gamma: float, mu: float) -> list[str]:
    """``pair_coeff i j ...`` for every type pair i <= j (types are 1-based).

    Parameters
    ----------
    E : float
        Young modulus passed to ``hertz/material`` [Pa].
    nu : float
        Poisson ratio passed to ``hertz/material``.
    eta : ndarray, shape (T, T)
        eta_n0 per type pair [1/(m s)].
    x_gamma : float
        ``linear_nohistory`` tangential damping factor (dimensionless).
    mu : float
        Coulomb friction coefficient.
    """
    T = eta.shape[0]
    out = []
    for i in range(T):
        for j in range(i, T):
            out.append(f"pair_coeff {i + 1} {j + 1} hertz/material {fmt(E)} {fmt(eta[i, j])} "
                       f"{fmt(nu)} damping viscoelastic tangential linear_nohistory "
                       f"{fmt(x_gamma)} {fmt(mu)} limit_damping")
    return out


def write_data(path, *, ids, types, radii, rho, positions, velocities, spins, box,
               n_types: int, title: str = "collide export") -> None:
    """Write a LAMMPS data file for ``atom_style sphere``.

    ``positions`` and ``velocities`` are (n, 3); ``spins`` (n, 3) angular velocities;
    ``box`` is ((xlo, xhi), (ylo, yhi), (zlo, zhi)). LAMMPS sets each mass to
    (4/3) pi r^3 rho, in 2D too (checked in the tests).
    """
    n = len(ids)
    lines = [f"LAMMPS data file: {title}", "", f"{n} atoms", f"{n_types} atom types"]
    for (lo, hi), ax in zip(box, "xyz"):
        lines.append(f"{fmt(lo)} {fmt(hi)} {ax}lo {ax}hi")
    lines += ["", "Atoms # sphere", ""]
    for k in range(n):
        x, y, z = positions[k]
        lines.append(f"{ids[k]} {types[k]} {fmt(2 * radii[k])} {fmt(rho)} {fmt(x)} {fmt(y)} "
                     f"{fmt(z)}")
    lines += ["", "Velocities", ""]
    for k in range(n):
        v, w = velocities[k], spins[k]
        lines.append(f"{ids[k]} {fmt(v[0])} {fmt(v[1])} {fmt(v[2])} {fmt(w[0])} {fmt(w[1])} "
                     f"{fmt(w[2])}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def tangential_factor(gamma_t: float, A: float, reduced_modulus: float, r_eff: float,
                      overlap: float) -> float:
    """x_gamma of ``linear_nohistory`` that equals our gamma_t at one overlap.

    LAMMPS's viscous tangential coefficient is
    :math:`x_\\gamma \\eta_{n0} m^{\\rm eff}\\sqrt{R^{\\rm eff}\\delta}
    = x_\\gamma A\\,\\frac{Y}{1-\\nu^2}\\sqrt{R^{\\rm eff}\\delta}`, so

    .. math::

        x_\\gamma = \\gamma_t \\Big/ \\Big(A \\frac{Y}{1-\\nu^2}
                  \\sqrt{R^{\\rm eff}\\delta_{\\rm ref}}\\Big)

    matches it at :math:`\\delta = \\delta_{\\rm ref}`; it is larger above and smaller
    below (as :math:`\\sqrt{\\delta/\\delta_{\\rm ref}}`). x_gamma is invariant under the
    similarity transform (gamma_t ~ alpha^(5/2), A ~ alpha^(1/2), Y ~ alpha,
    R delta ~ alpha^2).
    """
    if gamma_t == 0.0:
        return 0.0
    denom = A * reduced_modulus * math.sqrt(r_eff * overlap)
    if not denom > 0:
        raise InputError(f"A = {A!r} is invalid with gamma_t = {gamma_t!r} > 0: LAMMPS "
                         "linear_nohistory scales the tangential damping by the normal "
                         "viscoelastic damping, so it needs A > 0")
    return gamma_t / denom
