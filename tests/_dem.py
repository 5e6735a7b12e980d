"""Helpers shared by the DEM tests: independent (brute-force, O(N^2)) contact counts."""

import numpy as np


def brute_close(pos, radii, n, length, skin=0.0):
    """(n, N): mobile sphere i and sphere j closer than R_i + R_j + skin (minimum image,
    O(N^2); the diagonal is True)."""
    d = pos[None, :, :] - pos[:n, None, :]
    d[..., 0] -= length * np.round(d[..., 0] / length)
    return np.hypot(d[..., 0], d[..., 1]) < radii[:n, None] + radii[None, :] + skin


def touching_pairs(scene, state):
    """The touching pairs (i, j), i mobile, j > i, base spheres included (rows n and up):
    an independent count of the contacts."""
    pos = np.vstack([state.positions, scene.base_positions])
    r = np.concatenate([scene.radii, scene.base_radii])
    close = brute_close(pos, r, scene.n, scene.length)
    return {(i, j) for i, j in zip(*np.nonzero(close)) if j > i}


def pushed_into_nearest(positions, radii, spheres, depth):
    """A copy of ``positions`` in which each of ``spheres`` is moved along the line to its
    nearest neighbour (in ``positions``, no periodic image) until the two overlap by
    ``depth`` of its radius."""
    pos = np.array(positions, dtype=float)
    for i in spheres:
        d = np.hypot(*(positions - positions[i]).T)
        d[i] = np.inf
        j = int(np.argmin(d))
        u = (positions[i] - positions[j]) / d[j]
        pos[i] = positions[j] + u * (radii[i] + radii[j] - depth * radii[i])
    return pos


def strip_of(n, strips):
    """The strip of each list row for a kernel of ``strips`` threads."""
    bounds = np.array([(t * n) // strips for t in range(strips + 1)])
    return np.searchsorted(bounds, np.arange(n), side="right") - 1


def across_strips(st, n, strips):
    """Rows listed as partners by a row of another strip (brute force over the state's
    list): their sums come from two strips' accumulators."""
    strip = strip_of(n, strips)
    want = np.zeros(n, dtype=bool)
    for i in range(n):
        for j in st.list_index[st.list_start[i]:st.list_start[i + 1]]:
            if j < n and strip[j] != strip[i]:
                want[j] = True
    return want
