"""Size classes (LAMMPS atom types) that carry our mass-free damping law.

Our dissipative force, eq. (3) of Pöschel, Salueña & Schwager (2001),

.. math::

    F^n_{\\rm dis} = \\tfrac32 A \\kappa \\sqrt{\\xi}\\,\\dot\\xi
                  = A \\frac{Y}{1-\\nu^2} \\sqrt{R^{\\rm eff}\\xi}\\,\\dot\\xi ,

does not depend on the masses. LAMMPS ``damping viscoelastic`` writes it as
:math:`\\eta_{n0}\\, m^{\\rm eff} \\sqrt{R^{\\rm eff}\\xi}\\,\\dot\\xi` with one
:math:`\\eta_{n0}` per pair of atom types, so a contact between particles of masses
:math:`m_i, m_j` in types :math:`k, l` with
:math:`\\eta_{n0} = A\\,Y/(1-\\nu^2)/m^{\\rm eff}(M_k, M_l)` feels the effective

.. math::

    A_{\\rm eff}/A = m^{\\rm eff}(m_i, m_j) / m^{\\rm eff}(M_k, M_l).

:math:`m^{\\rm eff}` is increasing in both arguments and homogeneous of degree 1, so if
every member of every class satisfies :math:`|m_i/M_k - 1| \\le \\varepsilon`, every
pair satisfies :math:`|A_{\\rm eff}/A - 1| \\le \\varepsilon`; the extremes are the
pairs (lightest, lightest) and (heaviest, heaviest) of two classes. A frozen base
particle has :math:`m^{\\rm eff} = m_i` in LAMMPS (``fix freeze``), so the error of a
base contact is :math:`m_i/M_k - 1`.

The classes are a greedy cover of the sorted masses by intervals
:math:`[M(1-\\varepsilon), M(1+\\varepsilon)]`, which uses the fewest classes
possible for a given :math:`\\varepsilon`; each class representative is then the
midpoint :math:`(m_{\\min}+m_{\\max})/2` of its members, which minimises the class's
largest relative error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _generated as gen
from .. import _validate as check
from ..errors import InputError

__all__ = ["SizeClasses", "size_classes", "damping_table"]


@dataclass(frozen=True)
class SizeClasses:
    """Masses binned into atom types.

    Attributes
    ----------
    masses : ndarray, shape (K,)
        Representative mass of each class [kg], increasing.
    index : ndarray of int, shape (n,)
        Class (0 .. K-1) of each input mass, in input order.
    lo, hi : ndarray, shape (K,)
        Lightest and heaviest member of each class [kg].
    tolerance : float
        The bound the classes were built for.
    """

    masses: np.ndarray
    index: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    tolerance: float

    @property
    def n_classes(self) -> int:
        return int(self.masses.size)

    @property
    def single_error(self) -> float:
        """max |m_i/M_k - 1| over all members: the error of a contact with the frozen base."""
        return float(np.max(np.maximum(self.hi / self.masses - 1.0, 1.0 - self.lo / self.masses)))

    @property
    def pair_error(self) -> float:
        """max |A_eff/A - 1| over every pair of members of any two classes (exact worst case)."""
        M = self.masses
        ref = gen.effective_mass(M[:, None], M[None, :])
        hi = gen.effective_mass(self.hi[:, None], self.hi[None, :]) / ref - 1.0
        lo = 1.0 - gen.effective_mass(self.lo[:, None], self.lo[None, :]) / ref
        return float(max(hi.max(), lo.max()))

    @property
    def max_error(self) -> float:
        """The worst |A_eff/A - 1| of any contact, free or with the base."""
        return max(self.single_error, self.pair_error)


def _cover(sorted_m, eps):
    """Greedy minimal cover; returns the class start indices into ``sorted_m``."""
    ratio = (1.0 + eps) / (1.0 - eps)
    starts, i, n = [], 0, sorted_m.size
    while i < n:
        starts.append(i)
        i = int(np.searchsorted(sorted_m, sorted_m[i] * ratio * (1.0 + 1e-15), side="right"))
    return np.asarray(starts)


def size_classes(masses, tolerance: float = 0.01, n_classes: int | None = None) -> SizeClasses:
    """Bin particle masses into the fewest classes whose damping error is <= ``tolerance``.

    Parameters
    ----------
    masses : array_like, shape (n,)
        Masses of the free particles [kg], > 0.
    tolerance : float
        Bound on |A_eff/A - 1| for every contact, in (0, 1); default 1 %.
    n_classes : int, optional
        Use at most this many classes instead; the tolerance is then the smallest
        one that needs no more (found by bisection) and is reported in the result.

    Returns
    -------
    SizeClasses
    """
    m = check.positive("masses", np.atleast_1d(masses))
    order = np.argsort(m, kind="stable")
    sm = m[order]
    if n_classes is not None:
        if not isinstance(n_classes, (int, np.integer)) or n_classes < 1:
            raise InputError(f"n_classes = {n_classes!r} is invalid: must be an integer >= 1")
        spread = sm[-1] / sm[0]
        # at this tolerance one class holds everything; bisect down to the smallest that fits
        lo_eps, hi_eps = 0.0, (spread - 1.0) / (spread + 1.0) * (1.0 + 1e-9) + 1e-12
        for _ in range(100):
            mid = 0.5 * (lo_eps + hi_eps)
            if _cover(sm, mid).size <= n_classes:
                hi_eps = mid
            else:
                lo_eps = mid
        tolerance = hi_eps
    else:
        tolerance = check.in_range("tolerance", tolerance, 0.0, 1.0)
    starts = _cover(sm, tolerance)
    ends = np.append(starts[1:], sm.size) - 1
    lo, hi = sm[starts], sm[ends]
    reps = 0.5 * (lo + hi)
    sorted_class = np.repeat(np.arange(starts.size), np.diff(np.append(starts, sm.size)))
    index = np.empty_like(sorted_class)
    index[order] = sorted_class
    return SizeClasses(masses=reps, index=index, lo=lo, hi=hi, tolerance=float(tolerance))


def damping_table(masses, A: float, reduced_modulus: float, base: bool = True) -> np.ndarray:
    """eta_n0 [1/(m s)] per pair of types for LAMMPS ``damping viscoelastic``.

    .. math:: \\eta_{n0}(k, l) = A\\,\\frac{Y}{1-\\nu^2} / m^{\\rm eff}(M_k, M_l)

    Parameters
    ----------
    masses : array_like, shape (K,)
        Representative masses of the free classes [kg].
    A : float
        Dissipative constant [s].
    reduced_modulus : float
        Y/(1-nu^2) of the pair [Pa] (2 E_eff for two materials).
    base : bool
        Append a type K for frozen base particles: LAMMPS gives a frozen partner
        m_eff = m of the free one, so eta_n0(k, K) = A Y/(1-nu^2)/M_k (and the
        base-base entry, which never acts, repeats the heaviest class's).

    Returns
    -------
    ndarray, shape (K, K) or (K+1, K+1)
    """
    M = check.positive("masses", np.atleast_1d(masses))
    A = check.nonnegative("A", A)
    c = A * check.positive("reduced_modulus", reduced_modulus)
    table = c / gen.effective_mass(M[:, None], M[None, :])
    if base:
        K = M.size
        out = np.empty((K + 1, K + 1))
        out[:K, :K] = table
        out[:K, K] = out[K, :K] = c / M
        out[K, K] = c / M[-1]
        table = out
    return table
