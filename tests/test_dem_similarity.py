"""The similarity transform on DEM scenes: exact for correct scaling, not for naive."""

import numpy as np
import pytest

from collide import naive_scale, scale, symbolic
from collide.dem import advance, chute_scene, initial_state, suggest_timestep

from _dem import touching_pairs


@pytest.fixture(scope="module")
def dense():
    """A dense flowing chute: 200 spheres released from the lattice, flowing for 1.07 s
    (about 130 contacts; after the 0.3 s used before, only 29), sliding down the slope."""
    s = chute_scene(n_particles=200, length=2.0, seed=1)
    dt = suggest_timestep(s, 50)  # the step this test was calibrated at (1e-9 over 2000)
    st = advance(s, initial_state(s), 140000, dt)
    assert len(touching_pairs(s, st)) >= 100
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins), dt


def _deviation(orig, other, alpha, d):
    ex = np.abs(other.positions / alpha - orig.positions).max() / d
    ev = np.abs(other.velocities / np.sqrt(alpha) - orig.velocities).max() \
        / np.abs(orig.velocities).max()
    ew = np.abs(other.spins * np.sqrt(alpha) - orig.spins).max() / np.abs(orig.spins).max()
    return max(ex, ev, ew)


@pytest.mark.parametrize("alpha", [16.0, 1 / 16, 3.0])
def test_correctly_scaled_flow_is_the_same_flow(dense, alpha):
    """Mapped back (x/alpha, t/sqrt(alpha)) with dt' = sqrt(alpha) dt, the scaled scene
    follows the original over 2000 steps to 1e-9 (relative to a diameter, the largest
    speed and spin); a naively scaled one departs within 10 steps."""
    s, dt = dense
    ref = advance(s, initial_state(s), 2000, dt)
    assert ref.velocities[:, 0].mean() > 0.05  # flowing
    sc = scale(s, alpha)
    out = advance(sc, initial_state(sc), 2000, np.sqrt(alpha) * dt)
    assert _deviation(ref, out, alpha, 0.1) < 1e-9
    nv = naive_scale(s, alpha)
    early = advance(s, initial_state(s), 10, dt)
    out = advance(nv, initial_state(nv), 10, np.sqrt(alpha) * dt)
    assert _deviation(early, out, alpha, 0.1) > 1e-4


def test_scene_fields_scale_by_their_dimensions():
    s = chute_scene(n_particles=50, length=2.0, dt=1e-5)
    a = 16.0
    t = scale(s, a)
    np.testing.assert_array_equal(t.positions, a * s.positions)
    np.testing.assert_array_equal(t.base_radii, a * s.base_radii)
    assert t.length == a * s.length and t.skin == a * s.skin
    gamma_factor = float(symbolic.gamma_t_factor.subs(symbolic.alpha, a))
    assert t.gamma_t == pytest.approx(gamma_factor * s.gamma_t, rel=1e-14)
    assert gamma_factor == pytest.approx(a**2.5, rel=1e-14)
    for f in ("dt", "duration", "output_interval", "checkpoint_interval"):
        assert getattr(t, f) == pytest.approx(np.sqrt(a) * getattr(s, f), rel=1e-14), f
    assert t.impact_speed == pytest.approx(np.sqrt(a) * s.impact_speed, rel=1e-14)
    assert (t.mu, t.slope_deg, t.gravity) == (s.mu, s.slope_deg, s.gravity)
    assert t.material.A == pytest.approx(np.sqrt(a) * s.material.A, rel=1e-14)
    # suggest_timestep scales as sqrt(alpha) for the correct transform
    u = s.replace(dt=None)
    assert suggest_timestep(scale(u, a)) == pytest.approx(np.sqrt(a) * suggest_timestep(u),
                                                          rel=1e-12)
    n = naive_scale(s, a)
    assert n.material is s.material and n.gamma_t == s.gamma_t and n.mu == s.mu
    np.testing.assert_array_equal(n.radii, a * s.radii)


def test_naive_timestep_needs_resuggesting():
    """Naively scaled, tau_0 scales as alpha^(9/10) and b as alpha^(-9/10), not as
    sqrt(alpha) and 1: for alpha = 1/16 a fixed dt carried along by sqrt(alpha) is
    about 4x too large, and a run refuses it; dt = None re-suggests it."""
    from collide.dem import collision_time, resolve_timestep
    from collide.dem.simulate import STEPS_PER_COLLISION

    a = 1 / 16
    s = chute_scene(n_particles=50, length=2.0)
    dt = 0.049 * collision_time(s)  # just below tau_c/20
    fixed = naive_scale(s.replace(dt=dt), a)
    with pytest.raises(ValueError, match="tau_c/20"):
        resolve_timestep(fixed)
    ratio = collision_time(naive_scale(s, a)) / collision_time(s)
    assert ratio < 0.3 * np.sqrt(a)
    assert resolve_timestep(naive_scale(s, a)) == pytest.approx(
        collision_time(naive_scale(s, a)) / STEPS_PER_COLLISION, rel=1e-12)
