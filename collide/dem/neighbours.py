"""Cell list and Verlet half list of the chute (periodic in x, open in y).

A pair (i, j), i mobile and j > i (mobile or a fixed base sphere), is listed
when its centres are closer than ``R_i + R_j + skin``. The list stays valid
while every mobile sphere has moved less than ``skin / 2`` since the build:
then no pair can have closed the skin, so no contact is missing. The kernel
checks the displacement every step and rebuilds before the forces when it is
exceeded. A build that needs more room than the list has reports the size it
needs, and the caller grows the list and builds again: a contact is never
silently dropped.

Cells are at least ``2 R_max + skin`` wide, so the 3 x 3 cells around a sphere
hold all its partners. In y the grid spans the spheres' current range (capped
at ``max_rows`` rows: spheres beyond share the last row, which stays correct).
"""

from __future__ import annotations

import numba
import numpy as np

from .space import periodic_dx, wrap_x

__all__ = ["build_cells", "build_verlet", "min_length"]


def min_length(radii_max: float, skin: float) -> float:
    """Shortest period for which the minimum image of every listed pair is unique [m]."""
    return 2.0 * (2.0 * radii_max + skin)


@numba.njit(cache=True)
def build_cells(pos, length, cell_min, max_rows):
    """Counting sort of the spheres into cells.

    Parameters
    ----------
    pos : ndarray, shape (N, 2)
        Centres, x already wrapped into [0, length).
    length : float
        Period in x [m].
    cell_min : float
        Smallest allowed cell size [m] (the largest interaction range).
    max_rows : int
        Cap on the number of cell rows.

    Returns
    -------
    ncx, ncy : int
        Cells in x and y.
    ymin, cy : float
        Bottom of the grid and row height [m].
    cell_start : ndarray, shape (ncx * ncy + 1,)
        Sphere indices of cell c are ``order[cell_start[c]:cell_start[c + 1]]``.
    order : ndarray, shape (N,)
    """
    N = pos.shape[0]
    ncx = max(1, int(length // cell_min))
    cx = length / ncx
    ymin = pos[0, 1]
    ymax = pos[0, 1]
    for i in range(N):
        y = pos[i, 1]
        if y < ymin:
            ymin = y
        if y > ymax:
            ymax = y
    cy = cell_min
    ncy = min(int((ymax - ymin) / cy) + 1, max_rows)
    cell_of = np.empty(N, dtype=np.int64)
    counts = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for i in range(N):
        ix = min(int(pos[i, 0] / cx), ncx - 1)
        iy = min(int((pos[i, 1] - ymin) / cy), ncy - 1)
        c = iy * ncx + ix
        cell_of[i] = c
        counts[c + 1] += 1
    for c in range(ncx * ncy):
        counts[c + 1] += counts[c]
    cell_start = counts.copy()
    order = np.empty(N, dtype=np.int64)
    for i in range(N):
        c = cell_of[i]
        order[counts[c]] = i
        counts[c] += 1
    return ncx, ncy, ymin, cy, cell_start, order


@numba.njit(cache=True)
def build_verlet(pos, radii, n_mobile, length, skin, max_rows, start, nbr):
    """Fill the Verlet half list; return the number of entries it needs.

    Wraps the mobile spheres' x into [0, length) first. ``start`` (shape
    ``(n_mobile + 1,)``) and ``nbr`` are written in place; entries beyond
    ``nbr.size`` are counted but not written, so a return value above
    ``nbr.size`` means: grow ``nbr`` and build again.
    """
    N = pos.shape[0]
    for i in range(n_mobile):
        pos[i, 0] = wrap_x(pos[i, 0], length)
    rmax = 0.0
    for i in range(N):
        if radii[i] > rmax:
            rmax = radii[i]
    ncx, ncy, ymin, cy, cell_start, order = build_cells(pos, length, 2.0 * rmax + skin, max_rows)
    cx = length / ncx
    span_x = 3 if ncx >= 3 else ncx
    cap = nbr.size
    count = 0
    for i in range(n_mobile):
        start[i] = count
        xi = pos[i, 0]
        yi = pos[i, 1]
        ri = radii[i] + skin
        ix = min(int(xi / cx), ncx - 1)
        iy = min(int((yi - ymin) / cy), ncy - 1)
        for ky in range(max(iy - 1, 0), min(iy + 2, ncy)):
            for kx in range(span_x):
                col = (ix - 1 + kx) % ncx if ncx >= 3 else kx
                c = ky * ncx + col
                for k in range(cell_start[c], cell_start[c + 1]):
                    j = order[k]
                    if j <= i:
                        continue
                    dx = periodic_dx(pos[j, 0] - xi, length)
                    dy = pos[j, 1] - yi
                    cut = ri + radii[j]
                    if dx * dx + dy * dy < cut * cut:
                        if count < cap:
                            nbr[count] = j
                        count += 1
    start[n_mobile] = count
    return count
