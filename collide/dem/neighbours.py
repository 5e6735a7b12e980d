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
at ``max_rows`` rows and at about 4 cells per sphere: spheres beyond share the
last row, which stays correct). Cells are numbered column by column along the
flow (``c = ix * ncy + iy``): a chute is long and shallow, so this keeps the
partners of a sphere within a few columns' worth of rows of it.

Memory order. :func:`build_list` can also return the cell order of the mobile
spheres (``perm``, new row -> old row) and build the list for that order: the
caller then moves every per-sphere array with ``perm``, so spheres near in space
are near in memory, and each row's partners come out sorted (CSR half list with
sorted neighbours). The fixed base keeps its rows N - n_base..N - 1.
"""

from __future__ import annotations

import numba
import numpy as np

from .arrays import empty, zeros
from .space import periodic_dx, wrap_x

__all__ = ["build_cells", "build_list", "build_verlet", "min_length"]


def min_length(radii_max: float, skin: float) -> float:
    """Shortest period for which the minimum image of every listed pair is unique [m]."""
    return 2.0 * (2.0 * radii_max + skin)


@numba.njit(inline="always")
def _cell(u, nc):
    """The cell of the coordinate u in cells (u >= 0), at most nc - 1."""
    c = np.int64(u)
    return c if c < nc - 1 else nc - 1


@numba.njit(cache=True)
def build_cells(pos, length, cell_min, max_rows):
    """Counting sort of the spheres into cells, numbered column by column.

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
        Sphere indices of cell ``c = ix * ncy + iy`` are
        ``order[cell_start[c]:cell_start[c + 1]]``, ascending.
    order : ndarray, shape (N,)
    """
    N = pos.shape[0]
    ncx = np.int64(length // cell_min)
    ncx = ncx if ncx > 1 else 1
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
    rows = (4 * N + 16) // ncx
    rows = max_rows if rows > max_rows else (rows if rows > 1 else 1)
    ncy = np.int64((ymax - ymin) / cy) + 1
    ncy = ncy if ncy < rows else rows
    cell_of = empty(N, np.int64)
    counts = zeros(ncx * ncy + 1, np.int64)
    for i in range(N):
        ix = _cell(pos[i, 0] / cx, ncx)
        iy = _cell((pos[i, 1] - ymin) / cy, ncy)
        c = ix * ncy + iy
        cell_of[i] = c
        counts[c + 1] += 1
    for c in range(ncx * ncy):
        counts[c + 1] += counts[c]
    cell_start = counts.copy()
    order = empty(N, np.int64)
    for i in range(N):
        c = cell_of[i]
        order[counts[c]] = i
        counts[c] += 1
    return ncx, ncy, ymin, cy, cell_start, order


@numba.njit(cache=True)
def build_list(pos, radii, n_mobile, length, skin, max_rows, start, nbr, reorder):
    """Fill the Verlet half list; return ``(perm, count)``.

    Wraps the mobile spheres' x into [0, length) first. With ``reorder`` the
    list is built for the mobile spheres in cell order: new row i is old row
    ``perm[i]`` (the caller must move its arrays so); otherwise ``perm`` is the
    identity. ``start`` (shape ``(n_mobile + 1,)``) and ``nbr`` are written in
    place; entries beyond ``nbr.size`` are counted but not written, so a
    ``count`` above ``nbr.size`` means: grow ``nbr`` and build again.
    """
    N = pos.shape[0]
    for i in range(n_mobile):
        pos[i, 0] = wrap_x(pos[i, 0], length)
    rmax = 0.0
    for i in range(N):
        if radii[i] > rmax:
            rmax = radii[i]
    ncx, ncy, ymin, cy, cell_start, order = build_cells(pos, length, 2.0 * rmax + skin, max_rows)
    perm = empty(n_mobile, np.int64)
    new = empty(N, np.int64)  # old row -> new row
    for i in range(N):
        new[i] = i
        if i < n_mobile:
            perm[i] = i
    if reorder:
        m = 0
        for k in range(N):
            o = order[k]
            if o < n_mobile:
                perm[m] = o
                new[o] = m
                m += 1
    cx = length / ncx
    span_x = 3 if ncx >= 3 else ncx
    cap = nbr.size
    count = 0
    for i in range(n_mobile):
        start[i] = count
        o = perm[i]
        x_i = pos[o, 0]
        y_i = pos[o, 1]
        ri = radii[o] + skin
        ix = _cell(x_i / cx, ncx)
        iy = _cell((y_i - ymin) / cy, ncy)
        for kx in range(span_x):
            col = (ix - 1 + kx) % ncx if ncx >= 3 else kx
            for ky in range(iy - 1 if iy > 0 else 0, iy + 2 if iy + 2 < ncy else ncy):
                c = col * ncy + ky
                for k in range(cell_start[c], cell_start[c + 1]):
                    q = order[k]
                    j = new[q]
                    if j <= i:
                        continue
                    dx = periodic_dx(pos[q, 0] - x_i, length)
                    dy = pos[q, 1] - y_i
                    cut = ri + radii[q]
                    if dx * dx + dy * dy < cut * cut:
                        if count < cap:
                            nbr[count] = j
                        count += 1
    start[n_mobile] = count
    return perm, count


@numba.njit(cache=True)
def build_verlet(pos, radii, n_mobile, length, skin, max_rows, start, nbr):
    """:func:`build_list` without reordering; returns the entries it needs."""
    return build_list(pos, radii, n_mobile, length, skin, max_rows, start, nbr, False)[1]
