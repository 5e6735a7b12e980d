"""Geometry of the chute: periodic in x (the flow direction), open in y.

As in jax-md's ``space.periodic``, geometry is a pair of functions, a
displacement and a shift, and force code does no boundary arithmetic of its
own. Both are compiled with numba (``inline="always"``) for the kernel and
work on plain floats and NumPy arrays outside it.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["periodic_dx", "wrap_x", "periodic_dx_array"]


@numba.njit(inline="always", cache=True)
def periodic_dx(dx, length):
    """Minimum-image x-displacement for |dx| < 1.5 length.

    Positions are wrapped only when the neighbour list is rebuilt, so between
    rebuilds they may leave [0, length) by less than half the skin; one
    conditional shift suffices.
    """
    half = 0.5 * length
    if dx > half:
        return dx - length
    if dx < -half:
        return dx + length
    return dx


@numba.njit(inline="always", cache=True)
def wrap_x(x, length):
    """x mapped into [0, length)."""
    x = x - length * np.floor(x / length)
    return 0.0 if x >= length else x


def periodic_dx_array(dx, length):
    """Minimum-image displacement of an array (NumPy, any magnitude)."""
    dx = np.asarray(dx, dtype=np.float64)
    return dx - length * np.round(dx / length)
