"""Conservation laws of the DEM kernel: energy (A = 0, mu = 0) and momentum."""

import numpy as np

from collide import contact
from collide.dem import (Scene, advance, chute_scene, collision_time, initial_state,
                         total_energy)
from collide.materials import material

from _dem import touching_pairs


def test_energy_conserved_without_dissipation():
    """A = 0, mu = 0: a gas of 60 spheres bouncing on the rough base under gravity
    (slope 0, so the potential m g y is single-valued) conserves kinetic + Hertz +
    gravitational energy to 1e-6 relative over hundreds of collisions.

    Velocity Verlet is symplectic: the energy error is bounded, O(dt^2), and
    largest inside contacts; at dt = tau_c/200 its amplitude is about 3e-7."""
    s = chute_scene(n_particles=60, length=1.0, slope_deg=0.0, seed=3, damping=False,
                    friction=False, rotation=False, mu=0.0)
    rng = np.random.default_rng(1)
    s = s.replace(velocities=rng.normal(0.0, 1.0, (s.n, 2)), impact_speed=3.0)
    dt = collision_time(s) / 200
    st = initial_state(s)
    e0 = total_energy(s, st)
    worst, seen, collisions = 0.0, set(), 0
    for _ in range(300):
        st = advance(s, st, 300, dt)
        worst = max(worst, abs(total_energy(s, st) - e0) / abs(e0))
        now = touching_pairs(s, st)
        collisions += len(now - seen)
        seen = now
    assert collisions > 200
    assert worst < 1e-6


def test_momentum_conserved_without_gravity_and_base():
    """Damping and friction on, no gravity, no base: a cluster of spheres thrown
    together conserves linear and angular momentum (orbital + spin, I = 2/5 m R^2)
    to rounding, which checks Newton's third law for forces and torques."""
    rng = np.random.default_rng(7)
    n = 40
    g = np.stack(np.meshgrid(np.arange(8), np.arange(5)), -1).reshape(-1, 2) * 0.105
    pos = g + np.array([1.0, 1.0]) + rng.uniform(-0.002, 0.002, (n, 2))
    centre = pos.mean(axis=0)
    vel = -(pos - centre) * 3.0 + rng.normal(0, 0.3, (n, 2))
    s = Scene(positions=pos, radii=rng.uniform(0.045, 0.052, n), base_positions=np.zeros((0, 2)),
              base_radii=[], length=5.0, material=material("chute"), mu=0.3, gamma_t=2000.0,
              gravity=0.0, velocities=vel, spins=rng.normal(0, 5.0, n), impact_speed=2.0)
    m = contact.sphere_mass(s.material.rho, s.radii)
    inertia = 0.4 * m * s.radii**2

    def momenta(st):
        p = (m[:, None] * st.velocities).sum(axis=0)
        x = st.positions
        L = np.sum(m * (x[:, 0] * st.velocities[:, 1] - x[:, 1] * st.velocities[:, 0])
                   + inertia * st.spins)
        return p, L

    st = initial_state(s)
    p0, L0 = momenta(st)
    pscale = np.sum(m * np.hypot(*vel.T))
    Lscale = np.sum(m * np.hypot(*pos.T) * np.hypot(*vel.T))
    dt = collision_time(s) / 50
    pairs = set()
    for _ in range(40):
        st = advance(s, st, 100, dt)
        pairs |= touching_pairs(s, st)
        p, L = momenta(st)
        np.testing.assert_allclose(p, p0, rtol=0, atol=1e-13 * pscale)
        assert abs(L - L0) < 1e-12 * Lscale
    assert len(pairs) > 30  # the cluster did collide
    assert np.ptp(st.positions[:, 0]) < 0.5 * s.length  # no periodic wrap in the L check
