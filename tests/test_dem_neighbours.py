"""Neighbour lists: no contact is ever dropped (list overflow, large moves, small boxes)."""

import numpy as np
import pytest

from collide import contact
from collide.dem import advance, chute_scene, initial_state, suggest_timestep
from collide.dem.simulate import Arrays, contact_forces


def brute_force(scene, pos, vel, spin):
    """Forces and torques on the mobile spheres from every pair, O(N^2), in plain Python:
    an independent implementation of the geometry (minimum image, normal, tangent,
    contact point) around the law functions of collide.contact."""
    arrays = Arrays.of(scene)
    P = np.vstack([pos, arrays.base_positions])
    V = np.vstack([vel, np.zeros((scene.n_base, 2))])
    W = np.concatenate([spin, np.zeros(scene.n_base)])
    r = arrays.radii
    mat = scene.material
    F = np.zeros_like(P)
    T = np.zeros(len(P))
    for i in range(scene.n):
        for j in range(i + 1, len(P)):
            d = P[j] - P[i]
            d[0] -= scene.length * round(d[0] / scene.length)
            dist = np.hypot(*d)
            xi = r[i] + r[j] - dist
            if xi <= 0:
                continue
            n = d / dist
            t = np.array([-n[1], n[0]])
            dv = V[i] - V[j]
            kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu,
                                        r[i] * r[j] / (r[i] + r[j]))
            fn = contact.normal_force_clipped(xi, float(dv @ n), kappa, mat.A)
            ai, aj = r[i] - xi / 2, r[j] - xi / 2
            vt = float(dv @ t) + W[i] * ai + W[j] * aj
            ft = contact.tangential_force(vt, scene.gamma_t, scene.mu, fn)
            f = -fn * n + ft * t
            F[i] += f
            F[j] -= f
            T[i] += ai * ft
            T[j] += aj * ft
    return F[: scene.n], T[: scene.n]


def kernel_forces(scene, pos, vel, spin, capacity):
    stats = {}
    F, T = contact_forces(scene, pos, vel, spin, capacity=capacity, stats=stats)
    assert stats["capacity"] > capacity  # the overflow happened and the list grew
    return F, T


@pytest.fixture(scope="module")
def packed():
    s = chute_scene(n_particles=120, length=1.5, seed=2)
    st = advance(s, initial_state(s), 60000, suggest_timestep(s))
    return s, st


@pytest.mark.parametrize("length", [1.5, 0.29])
def test_kernel_forces_equal_brute_force(packed, length):
    """Every touching pair is in the list, across the periodic boundary too, and also
    when the box holds fewer than three cells (length 0.29 m: two cells)."""
    s, st = packed
    rng = np.random.default_rng(0)
    pos = st.positions.copy()
    if length != s.length:  # random, overlapping spheres in a box of two cells
        s = chute_scene(n_particles=12, length=length, seed=4)
        pos = np.column_stack([rng.uniform(0, length, s.n), rng.uniform(0.05, 0.4, s.n)])
    vel = rng.normal(0, 0.5, pos.shape)
    spin = rng.normal(0, 20.0, len(pos))
    F, T = kernel_forces(s, pos, vel, spin, capacity=1)
    Fb, Tb = brute_force(s, pos, vel, spin)
    scale = np.abs(Fb).max()
    assert scale > 0
    np.testing.assert_allclose(F, Fb, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(T, Tb, rtol=0, atol=1e-12 * scale * s.radii.max())
    if length == 1.5:  # a flowing pack: many spheres touch; some across the boundary
        assert np.mean(np.abs(Fb).sum(axis=1) > 0) > 0.3
        near = (pos[:, 0] < 0.1) | (pos[:, 0] > s.length - 0.1)
        assert np.any(near & (np.abs(F).sum(axis=1) > 0))


def test_list_overflow_grows_and_changes_nothing(packed):
    s, st = packed
    dt = suggest_timestep(s)
    stats_small, stats_big = {}, {}
    st = st.without_list()  # both calls build a list: one in storage of one entry
    a = advance(s, st, 300, dt, nbr_capacity=1, stats=stats_small)
    b = advance(s, st, 300, dt, stats=stats_big)
    assert stats_small["capacity"] > 1
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(a.spins, b.spins)


def test_moves_beyond_the_skin_trigger_a_rebuild(packed):
    """A sphere shot into the pack at 30 m/s moves more than the skin in one step of a
    scene with a tiny skin: the list is rebuilt before the forces and the trajectory
    equals the one with a skin so large that no rebuild is needed."""
    s, st = packed
    dt = suggest_timestep(s)
    vel = st.velocities.copy()
    k = int(np.argmax(st.positions[:, 1]))
    vel[k] = [5.0, -30.0]
    st = initial_state(s.replace(positions=st.positions, velocities=vel, spins=st.spins))
    tiny = s.replace(skin=1e-6)
    wide = s.replace(skin=0.12)
    stats_t, stats_w = {}, {}
    a = advance(tiny, st, 200, dt, stats=stats_t)
    b = advance(wide, st, 200, dt, stats=stats_w)
    assert 30.0 * dt > tiny.skin  # the fast sphere outruns the skin every step
    assert stats_t["n_builds"] == 200 and stats_w["n_builds"] == 1
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.velocities, b.velocities, rtol=0, atol=1e-10)
    assert a.velocities[k, 1] > -25.0  # it did hit the pack


def test_box_too_short_is_refused():
    s = chute_scene(n_particles=5, length=1.0)
    with pytest.raises(ValueError, match="length = 0.2 is invalid"):
        initial_state(s.replace(length=0.2, positions=s.positions * [0.2, 1.0],
                                base_positions=s.base_positions * [0.2, 1.0]))
