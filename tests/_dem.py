"""Helpers shared by the DEM tests: independent (brute-force) counts of contacts."""

import numpy as np


def touching_pairs(scene, state):
    """The touching pairs (i, j), i mobile, i < j, base spheres included (rows n and up),
    by brute force over all pairs with the minimum image in x: an independent count of
    the contacts."""
    pos = np.vstack([state.positions, scene.base_positions])
    r = np.concatenate([scene.radii, scene.base_radii])
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 0] -= scene.length * np.round(d[..., 0] / scene.length)
    touch = np.hypot(d[..., 0], d[..., 1]) < r[:, None] + r[None, :]
    i, j = np.nonzero(np.triu(touch, 1))
    return {(a, b) for a, b in zip(i, j) if a < scene.n}
