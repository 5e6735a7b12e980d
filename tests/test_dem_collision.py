"""Two-body collisions in the DEM against the restitution library, and the force law.

Reference: ``collide.collision.restitution(b, end="force")`` (the diffrax/mpmath
solution of eq. 6, accurate to 1e-12), which is independent of the DEM kernel.
"""

import math

import jax
import numpy as np
import pytest

from collide import contact, symbolic
from collide.collision import restitution
from collide.dem import Scene, collision_time, initial_state, advance, suggest_timestep
from collide.dem.neighbours import build_verlet
from collide.dem.simulate import STEPS_PER_COLLISION, contact_forces, steps_for_error
from collide.materials import material

CHUTE = material("chute")
R = 0.05


def pair_scene(v, gap=0.0, radii=(R, R), **kw):
    """Two free spheres approaching along y (the open direction) at relative speed v."""
    r1, r2 = radii
    return Scene(positions=[[0.5, 0.3], [0.5, 0.3 + r1 + r2 + gap]], radii=radii,
                 base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=CHUTE,
                 mu=0.0, gravity=0.0, velocities=[[0.0, v / 2], [0.0, -v / 2]],
                 impact_speed=v, friction=False, rotation=False, **kw)


def reference_e(v, radii=(R, R)):
    m1, m2 = (contact.sphere_mass(CHUTE.rho, r) for r in radii)
    m_eff = contact.effective_mass(m1, m2)
    kappa = contact.hertz_kappa(CHUTE.Y, CHUTE.nu, CHUTE.Y, CHUTE.nu,
                                contact.effective_radius(*radii))
    return restitution(contact.damping_b(CHUTE.A, kappa, m_eff, v), end="force")


def dem_e(scene, dt):
    """Coefficient of restitution measured in the DEM after the spheres separated."""
    v = scene.impact_speed
    n = int(1.6 * collision_time(scene) / dt) + 5 + int(np.ceil(
        (scene.positions[1, 1] - scene.positions[0, 1] - scene.radii.sum()) / (v * dt)))
    st = advance(scene, initial_state(scene), n, dt)
    assert st.positions[1, 1] - st.positions[0, 1] > scene.radii.sum()  # separated
    return (st.velocities[1, 1] - st.velocities[0, 1]) / v


@pytest.mark.parametrize("v", [0.01, 1.0, 10.0])
@pytest.mark.parametrize("phase", [0.0, 0.37, 0.81])
def test_restitution_at_default_step(v, phase):
    """e of a DEM collision equals restitution(b, end="force") to 1e-4 at the default dt,
    whatever the phase of the contact onset between two steps."""
    s = pair_scene(v)
    dt = suggest_timestep(s)
    s = pair_scene(v, gap=phase * v * dt)
    assert abs(dem_e(s, dt) - reference_e(v)) < 1e-4


def test_restitution_unequal_spheres():
    radii = (0.04, 0.06)
    s = pair_scene(2.0, radii=radii)
    dt = suggest_timestep(s)
    s = pair_scene(2.0, gap=0.5 * 2.0 * dt, radii=radii)
    assert abs(dem_e(s, dt) - reference_e(2.0, radii)) < 1e-4


def test_convergence_order_is_two():
    """Log-log fit of the restitution error against dt: velocity Verlet with the
    AB2 velocity predictor and the onset correction is second order."""
    v = 1.0
    tau = collision_time(pair_scene(v))
    steps = np.array([100, 200, 400, 800, 1600])  # the asymptotic range
    errs = []
    for k in steps:
        dt = tau / k
        errs.append(abs(dem_e(pair_scene(v, gap=0.37 * v * dt), dt) - reference_e(v)))
    order = np.polyfit(np.log(1.0 / steps), np.log(errs), 1)[0]
    assert 1.85 < order < 2.2, (order, errs)


def test_dt_refused_above_tau_c_over_20():
    from collide.dem import resolve_timestep

    s = pair_scene(1.0)
    tau = collision_time(s)
    with pytest.raises(ValueError, match=r"dt = .* tau_c/20 = .*tau_c = "):
        resolve_timestep(s, tau / 10)
    assert resolve_timestep(s, tau / 10, force=True) == tau / 10
    assert resolve_timestep(s) == pytest.approx(tau / STEPS_PER_COLLISION, rel=1e-14)


@pytest.mark.parametrize("target", [1e-3, 1e-5])
@pytest.mark.parametrize("v", [0.1, 10.0])
def test_suggested_step_meets_its_target_error(target, v):
    """suggest_timestep(target_error=...) picks the step from the measured error law:
    e is within the target at every onset phase, at speeds (b) other than the chute's."""
    s = pair_scene(v)
    dt = suggest_timestep(s, target_error=target)
    worst = max(abs(dem_e(pair_scene(v, gap=ph * v * dt), dt) - reference_e(v))
                for ph in (0.0, 0.37, 0.81))
    assert worst <= target
    assert collision_time(s) / dt == steps_for_error(target)
    with pytest.raises(ValueError, match="exclusive"):
        suggest_timestep(s, 30, target_error=target)


def test_elastic_force_is_minus_energy_gradient():
    """Symbolically, and in the compiled kernel against jax.grad of the Hertz energy."""
    assert sp_equal(symbolic.normal_force_expr.subs(symbolic.A, 0),
                    symbolic.sp.diff(symbolic.hertz_energy_expr, symbolic.xi))
    grad = jax.grad(contact.hertz_energy, argnums=0)
    for r1, r2, xi in [(0.05, 0.05, 1e-4), (0.04, 0.06, 3e-6), (0.05, 0.045, 2e-3)]:
        pos = np.array([[0.2, 0.3], [0.2 + (r1 + r2 - xi) * 0.6, 0.3 + (r1 + r2 - xi) * 0.8]])
        radii = np.array([r1, r2])
        start = np.empty(3, dtype=np.int64)
        nbr = np.empty(4, dtype=np.int64)
        assert build_verlet(pos, radii, 2, 1.0, 0.01, 16, start, nbr) == 1
        s = Scene(positions=pos, radii=radii, base_positions=np.zeros((0, 2)), base_radii=[],
                  length=1.0, material=CHUTE, mu=0.0, gravity=0.0, friction=False,
                  rotation=False, damping=False)
        force, _ = contact_forces(s, pos)
        xi_k = r1 + r2 - math.dist(pos[0], pos[1])
        kappa = contact.hertz_kappa(CHUTE.Y, CHUTE.nu, CHUTE.Y, CHUTE.nu,
                                    contact.effective_radius(r1, r2))
        expected = float(grad(xi_k, kappa))
        # force on sphere 2 points along +n with magnitude dE/dxi
        np.testing.assert_allclose(force[1], expected * np.array([0.6, 0.8]), rtol=1e-12)
        np.testing.assert_allclose(force[0], -force[1], rtol=0, atol=1e-15 * expected)


def sp_equal(a, b):
    return symbolic.sp.simplify(a - b) == 0
