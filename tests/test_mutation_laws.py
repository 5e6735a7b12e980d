"""Pair laws and two-body observables in SI units against hand-worked Hertz theory.

Written for the blind spots that mutation testing found (docs/mutation.md): kappa of two
different materials, its symmetry under swapping the spheres, the SI duration of an
elastic collision, b of a mixed pair, durations and e above b ~ 100 against the mpmath
reference. Every reference here is computed from the textbook formula in the test (or by
mpmath quadrature), not from collide's own output.
"""

import math
import re

import mpmath
import numpy as np
import pytest

import collide
from collide import collision, contact
from collide.errors import InputError
from collide.reference import reference

STEEL, GLASS, CHUTE = (collide.material(n) for n in ("steel", "glass", "chute"))
R_STEEL, R_GLASS = 0.01, 0.03


def hertz_kappa(m1, r1, m2, r2):
    """kappa = (4/3) E* sqrt(R_eff), 1/E* = (1-nu1^2)/Y1 + (1-nu2^2)/Y2 (Hertz; Johnson 1985)."""
    e_star = 1.0 / ((1 - m1.nu**2) / m1.Y + (1 - m2.nu**2) / m2.Y)
    return 4.0 / 3.0 * e_star * math.sqrt(r1 * r2 / (r1 + r2))


def masses(m1, r1, m2, r2):
    a, b = (4.0 / 3.0 * math.pi * m.rho * r**3 for m, r in ((m1, r1), (m2, r2)))
    return a, b, a * b / (a + b)


def test_kappa_of_two_materials_hand_worked_and_symmetric():
    # by hand: 1/E* = 0.9159/2.06e11 + 0.9516/7.1e10 -> E* = 5.60258e10 Pa,
    # R_eff = 7.5 mm, kappa = (4/3) E* sqrt(R_eff) = 6.46930e9 N/m^1.5
    p = collide.pair(STEEL, R_STEEL, GLASS, R_GLASS, A=1e-6)
    q = collide.pair(GLASS, R_GLASS, STEEL, R_STEEL, A=1e-6)
    assert p.kappa == pytest.approx(6.46930e9, rel=2e-6)
    assert p.kappa == pytest.approx(hertz_kappa(STEEL, R_STEEL, GLASS, R_GLASS), rel=1e-14)
    _, _, m_eff = masses(STEEL, R_STEEL, GLASS, R_GLASS)
    assert p.m_eff == pytest.approx(m_eff, rel=1e-14)
    assert p.r_eff == pytest.approx(0.0075, rel=1e-14)
    for f in ("kappa", "m_eff", "r_eff"):  # swapping the spheres changes nothing
        assert getattr(q, f) == pytest.approx(getattr(p, f), rel=1e-14)


def test_sphere_on_wall_of_another_material():
    """A wall (R_2 = inf) of material 2: R_eff = R_1, m_eff = m_1, E* of both materials."""
    p = collide.pair(STEEL, R_STEEL, GLASS, math.inf, A=0.0)
    m1, _, _ = masses(STEEL, R_STEEL, GLASS, 1.0)
    e_star = 1.0 / ((1 - STEEL.nu**2) / STEEL.Y + (1 - GLASS.nu**2) / GLASS.Y)
    assert p.m_eff == pytest.approx(m1, rel=1e-14)
    assert p.kappa == pytest.approx(4 / 3 * e_star * math.sqrt(R_STEEL), rel=1e-14)


@pytest.mark.parametrize("g", [0.1, 2.0])
def test_damping_parameter_of_a_mixed_pair(g):
    """b = (3/2)(5/4)^(3/5) A (kappa/m_eff)^(2/5) g^(1/5) (eq. 6), either order."""
    A = 3e-6
    kappa = hertz_kappa(STEEL, R_STEEL, GLASS, R_GLASS)
    _, _, m_eff = masses(STEEL, R_STEEL, GLASS, R_GLASS)
    want = 1.5 * 1.25**0.6 * A * (kappa / m_eff) ** 0.4 * g**0.2
    b12 = collision.damping_parameter(g, STEEL, R_STEEL, GLASS, R_GLASS, A=A)
    b21 = collision.damping_parameter(g, GLASS, R_GLASS, STEEL, R_STEEL, A=A)
    assert b12 == pytest.approx(want, rel=1e-13)
    assert b21 == pytest.approx(want, rel=1e-13)


@pytest.mark.parametrize("g", [0.05, 3.0])
def test_elastic_duration_and_compression_in_seconds(g):
    """A = 0: m x'' = -kappa x^(3/2); x_max = (5 m g^2 / (4 kappa))^(2/5) and
    t_c = (2 x_max / g) * int_0^1 du / sqrt(1 - u^(5/2)) (energy conservation; quadrature
    by mpmath), for a mixed pair in either order, against collision_for's SI duration."""
    kappa = hertz_kappa(STEEL, R_STEEL, GLASS, R_GLASS)
    _, _, m_eff = masses(STEEL, R_STEEL, GLASS, R_GLASS)
    x_max = (5 * m_eff * g**2 / (4 * kappa)) ** 0.4
    with mpmath.workdps(30):  # at the default 15 digits the quadrature is 3e-10 off
        integral = float(mpmath.quad(lambda u: 1 / mpmath.sqrt(1 - u**2.5), [0, 1]))
    t_c = 2 * x_max / g * integral
    for args in ((STEEL, R_STEEL, GLASS, R_GLASS), (GLASS, R_GLASS, STEEL, R_STEEL)):
        out = collision.collision_for(g, *args, A=0.0, end="geometric")
        assert out["b"] == 0.0
        assert out["e"] == pytest.approx(1.0, abs=1e-13)
        assert out["duration_s"] == pytest.approx(t_c, rel=1e-11, abs=0)
    # the maximal compression of the diffrax solve, in units of xi_0 (eq. 7), back in metres
    xi0 = (1.25 * m_eff / kappa) ** 0.4 * g**0.8
    res = collision.collision(0.0, end="geometric")
    assert res.max_compression * xi0 == pytest.approx(x_max, rel=1e-10)


def test_dissipative_duration_in_seconds_against_reference():
    """tau_c [s] = tau_c(b) tau_0, tau_0 = ((5/4) m_eff / kappa)^(2/5) g^(-1/5) (eq. 7)."""
    g, A = 1.5, CHUTE.A
    kappa = hertz_kappa(CHUTE, 0.02, CHUTE, 0.05)
    _, _, m_eff = masses(CHUTE, 0.02, CHUTE, 0.05)
    b = 1.5 * 1.25**0.6 * A * (kappa / m_eff) ** 0.4 * g**0.2
    ref = reference(b, geometric=False)
    tau0 = (1.25 * m_eff / kappa) ** 0.4 * g**-0.2
    out = collision.collision_for(g, CHUTE, 0.02, CHUTE, 0.05)
    assert out["b"] == pytest.approx(b, rel=1e-13)
    assert out["e"] == pytest.approx(float(ref.e_force), rel=1e-10)
    assert out["duration_s"] == pytest.approx(float(ref.duration_force) * tau0, rel=1e-10)


# --- above b ~ 100: the fast evaluator's pieces, its tails and the ODE ---------------------
@pytest.mark.parametrize("end, bs", [("force", [150.0, 420.0, 999.0]),
                                     ("geometric", [150.0, 300.0])])
def test_large_b_durations_and_e_against_reference(end, bs):
    """1e-10 relative, as the fast evaluator promises for e (its duration_geometric piece
    ends at b = 100, so these go through the diffrax fallback). The geometric reference
    costs ~1 s at b = 300 and a minute at b = 1e3 (the creeping return), hence b <= 300."""
    ref = [reference(b, geometric=end == "geometric") for b in bs]
    tau = collision.duration(np.array(bs), end=end, method="fast")
    e = collision.restitution(np.array(bs), end=end, method="fast")
    for k, r in enumerate(ref):
        assert tau[k] == pytest.approx(float(r.duration(end)), rel=1e-10)
        assert e[k] == pytest.approx(float(r.e(end)), rel=1e-10)


def test_large_b_restitution_tail_against_reference():
    """e beyond the fitted range (b > 1e3): the built-in asymptotic tail."""
    for b in (3e3, 1e4, 1e6):
        assert collision.restitution(b) == pytest.approx(float(reference(b, geometric=False)
                                                               .e_force), rel=1e-10)


def test_force_end_duration_beyond_the_fitted_range():
    bs = np.array([3e3, 1e4])
    tau = collision.duration(bs, end="force", method="fast")
    for k, b in enumerate(bs):
        assert tau[k] == pytest.approx(float(reference(b, geometric=False).duration_force),
                                       rel=1e-10)


def test_swapping_spheres_keeps_restitution_for():
    """e of an impact does not depend on which sphere is called 1 (A given for the pair)."""
    g = np.array([0.3, 1.0, 4.0])
    e12 = collision.restitution_for(g, STEEL, R_STEEL, GLASS, R_GLASS, A=2e-6)
    e21 = collision.restitution_for(g, GLASS, R_GLASS, STEEL, R_STEEL, A=2e-6)
    np.testing.assert_allclose(e12, e21, rtol=1e-14)
    assert np.all(np.diff(e12) < 0)  # faster impacts are more damped (b ~ g^(1/5))


# --- the laws of collide.contact on their own ------------------------------------------------
def test_elastic_duration_law_against_quadrature():
    """contact.elastic_duration(m_eff, kappa, g): (2 x_max / g) int_0^1 du / sqrt(1 - u^(5/2))."""
    from collide import contact

    with mpmath.workdps(30):  # at the default 15 digits the quadrature is 3e-10 off
        integral = float(mpmath.quad(lambda u: 1 / mpmath.sqrt(1 - u**2.5), [0, 1]))
    for m_eff, kappa, g in ((1e-3, 1e8, 0.5), (2.0, 3e10, 7.0)):
        x_max = (5 * m_eff * g**2 / (4 * kappa)) ** 0.4
        assert contact.elastic_duration(m_eff, kappa, g) == pytest.approx(
            2 * x_max / g * integral, rel=1e-12, abs=0)


def test_dimensionless_force_and_rhs_are_eq6():
    """x'' = -(5/4) x^(3/2) - b sqrt(x) x' (eq. 6); the force is its negative."""
    from collide import contact

    for x, v, b in ((0.3, 0.7, 0.2), (1.2, -0.4, 3.0), (0.05, 1.0, 0.0)):
        want = -(1.25 * x**1.5 + b * math.sqrt(x) * v)
        assert contact.dimensionless_rhs(x, v, b) == pytest.approx(want, rel=1e-14)
        assert contact.dimensionless_force(x, v, b) == pytest.approx(-want, rel=1e-14)


def test_ramirez_series_against_reference_at_small_b():
    """e = 1 - C1 q + C2 q^2 + O(q^3), q = b (4/5)^(3/5) (geometric end). Tolerance: the
    printed digits of C1 (1e-5) and C2 (2e-4, tests/test_reference.py) plus 3 q^3; a wrong
    coefficient or variable is off by ~q = 1e-3."""
    for b in (1e-3, 3e-3):
        ref = float(reference(b).e_geometric)
        q = b * 0.8**0.6
        assert collision.ramirez_series(b) == pytest.approx(ref, abs=1e-5 * q + 2e-4 * q**2
                                                            + 3 * q**3)
        assert collision.ramirez_series(b, order=1) == pytest.approx(ref, abs=q**2)
        assert abs(collision.ramirez_series(b, order=1) - ref) > 0.5 * q**2  # C2 matters


def test_characteristic_scales_are_the_elastic_compression_and_its_time():
    """xi_0 of eq. (7) is the maximal compression of an elastic impact at speed g (energy:
    (1/2) m g^2 = (2/5) kappa x^(5/2)), and tau_0 = xi_0 / g."""
    from collide import contact

    for m_eff, kappa, g in ((1e-3, 1e8, 0.5), (2.0, 3e10, 7.0)):
        x_max = (5 * m_eff * g**2 / (4 * kappa)) ** 0.4
        assert contact.xi0(m_eff, kappa, g) == pytest.approx(x_max, rel=1e-14)
        assert contact.tau0(m_eff, kappa, g) == pytest.approx(x_max / g, rel=1e-14)
        assert contact.hertz_energy(x_max, kappa) == pytest.approx(0.5 * m_eff * g**2,
                                                                   rel=1e-13)


def test_batched_solver_agrees_with_the_reference():
    """ode.solve_batch (the vmapped solver the benchmarks time) gives the reference e and
    tau_c, element by element."""
    import jax.numpy as jnp

    from collide import ode

    bs = [0.5, 2.0]
    out = ode.solve_batch("force")(jnp.asarray(bs))
    assert np.shape(out["e"]) == (2,)
    for k, b in enumerate(bs):
        ref = reference(b, geometric=False)
        assert float(out["e"][k]) == pytest.approx(float(ref.e_force), rel=1e-10)
        assert float(out["duration"][k]) == pytest.approx(float(ref.duration_force), rel=1e-9)


# --- session 6: survivors of the mutation run on the current code (docs/mutation.md) -------
# The jax.numpy back end of the fast evaluator (collide.restitution / duration called with a
# jax array): its Horner loop, its large-b tails and its small-b derivative series.
JAX_CASES = {("e", "force"): [1e-4, 0.5, 50.0, 3e3],  # 3e3: beyond the fit (B = 1e3)
             ("duration", "force"): [0.5, 50.0, 3e3],
             ("e", "geometric"): [0.5, 5.0],
             ("duration", "geometric"): [0.5, 50.0, 150.0]}  # 150: beyond the fit (B = 100)


@pytest.mark.parametrize("quantity, end", sorted(JAX_CASES))
def test_fast_jax_back_end_against_reference(quantity, end):
    """1e-10 relative (the fit is right to ~1e-12, the tails to ~1e-13): a Horner loop that
    skips a coefficient is off by ~1e-3, a force tail for a geometric one by O(1)."""
    import jax.numpy as jnp

    bs = JAX_CASES[quantity, end]
    fn = collision.restitution if quantity == "e" else collision.duration
    got = np.asarray(fn(jnp.asarray(bs), end=end))
    want = [float(getattr(reference(b, geometric=end == "geometric"), quantity)(end))
            for b in bs]
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=0)


@pytest.mark.parametrize("end", ["force", "geometric"])
def test_fast_jax_derivative_inside_the_small_b_series(end):
    """de/db and dtau_c/db below s_max^2 = 2.5e-3, where the derivative comes from the
    shipped power series in sqrt(b): against an 8th-order difference of the mpmath
    reference (1e-9 relative; measured <= 9e-13, tests/test_restitution_jax.py)."""
    import jax
    import jax.numpy as jnp

    from collide.reference import derivative

    bs = [1e-4, 1e-3]
    for quantity, fn in (("e", collision.restitution), ("duration", collision.duration)):
        got = np.asarray(jax.vmap(jax.grad(lambda b: fn(b, end=end)))(jnp.asarray(bs)))
        want = [float(derivative(b, quantity, end, digits=25)) for b in bs]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=0, err_msg=quantity)


@pytest.mark.parametrize("end", ["force", "geometric"])
def test_traced_b_of_zero_is_valid(end):
    """b = 0 (no damping) is a valid input also under jax.jit: e = 1 exactly (elastic), and
    the duration is the elastic one of the mpmath reference; a traced b < 0 is refused at
    run time."""
    import jax

    e = jax.jit(lambda b: collision.restitution(b, end=end))(0.0)
    tau = jax.jit(lambda b: collision.duration(b, end=end))(0.0)
    assert float(e) == pytest.approx(1.0, abs=1e-14)
    want = float(reference(0.0, geometric=end == "geometric").duration(end))
    assert float(tau) == pytest.approx(want, rel=1e-12, abs=0)
    with pytest.raises(Exception, match="b is invalid"):
        jax.block_until_ready(jax.jit(lambda b: collision.restitution(b, end=end))(-0.1))


def test_trajectory_of_an_elastic_impact():
    """collision(0, trajectory=True): tau ascends from 0 (contact: x = 0, v = 1) to the
    reference duration, the return at v = -1, and the energy v^2/2 + U(x) of eq. (6) stays
    1/2 at every point (U: the Hertz energy of the dimensionless force, whose stiffness
    F(1, 0, 0) = 5/4 comes from collide.contact). (One case: each end compiles its own
    solver, ~5 s; tests/test_collision.py::test_trajectory has b = 0.5.)"""
    res = collision.collision(0.0, end="geometric", trajectory=True, n_points=41)
    tau, x, v = res.trajectory
    assert tau.shape == x.shape == v.shape == (41,)
    assert tau[0] == 0.0 and abs(x[0]) < 1e-15 and v[0] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(tau) > 0)
    assert tau[-1] == pytest.approx(float(reference(0.0).duration_geometric), rel=1e-10)
    assert v[-1] == pytest.approx(-1.0, abs=1e-11) and abs(x[-1]) < 1e-12
    stiffness = contact.dimensionless_force(1.0, 0.0, 0.0)
    energy = 0.5 * v**2 + contact.hertz_energy(np.abs(x), stiffness)
    np.testing.assert_allclose(energy, 0.5, rtol=0, atol=1e-11)
    assert x.max() == pytest.approx(1.0, abs=2e-3)  # the grid's point nearest x_max = 1


def test_damping_si_hand_worked_and_overflow_named():
    """b of eq. (6) from plain SI numbers (against collide.contact's damping_b of the
    hand-worked kappa and m_eff), for a scalar and an array of speeds; a radius whose mass
    leaves float64 is named with the speed in an InputError (b would be NaN)."""
    A, g = 2e-6, np.array([0.3, 2.0])
    kappa = hertz_kappa(STEEL, R_STEEL, GLASS, R_GLASS)
    _, _, m_eff = masses(STEEL, R_STEEL, GLASS, R_GLASS)
    want = contact.damping_b(A, kappa, m_eff, g)
    kw = dict(Y=STEEL.Y, nu=STEEL.nu, rho=STEEL.rho, A=A, radius_1=R_STEEL, radius_2=R_GLASS,
              Y_2=GLASS.Y, nu_2=GLASS.nu, rho_2=GLASS.rho)
    assert collision.damping_si(float(g[0]), **kw) == pytest.approx(want[0], rel=1e-13, abs=0)
    np.testing.assert_allclose(collision.damping_si(g, **kw), want, rtol=1e-13)
    for r in (1e-150, 1e150):
        named = re.escape(f"radius_1 = {r!r}, impact_speed = 1.0 are invalid")
        with pytest.raises(InputError, match=named):
            collision.damping_si(1.0, Y=STEEL.Y, nu=STEEL.nu, rho=STEEL.rho, A=A, radius_1=r)


@pytest.mark.parametrize("radius_1, radius_2, name", [
    (1e300, None, "radius_1"), (1e-300, None, "radius_1"), (1e300, math.inf, "radius_1"),
    (0.05, 1e-300, "radius_2"), (1e-300, 0.05, "radius_1")])
def test_an_overflowing_pair_names_the_radius_that_caused_it(radius_1, radius_2, name):
    # the radius whose mass leaves float64 is named (the first where both would), never a
    # wall (inf) or a second radius not given
    for fn in (collision.damping_parameter, collision.collision_for):
        with pytest.raises(InputError, match=f"^{name} = .* is invalid: .*float64"):
            fn(1.0, "chute", radius_1, radius_2=radius_2)


@pytest.mark.parametrize("speed", [1e300, [1.0, 1e300]])
def test_a_b_beyond_float64_is_refused_with_its_inputs(speed):
    # b = 8.3e3 A g^(1/5) (kappa/m_eff)^(2/5) for the chute's 5 cm spheres: A = 1e300 s and
    # g = 1e300 m/s overflow (inf), A = 1e300 with g = 1 m/s does not (8.3e303)
    with np.errstate(over="ignore"):
        with pytest.raises(InputError, match=r"^radius_1 = 0\.05, impact_speed = .* are "
                                             r"invalid: b = .*inf"):
            collision.damping_parameter(speed, "chute", 0.05, A=1e300)
        b = collision.damping_parameter(1.0, "chute", 0.05, A=1e300)
    assert b == pytest.approx(collision.damping_parameter(1.0, "chute", 0.05, A=1.0) * 1e300,
                              rel=1e-12)


def test_alpha_range_of_a_material_hand_worked():
    """Under scale() Y' = alpha Y and A' = sqrt(alpha) A (rho, nu invariant), each within
    1e-100 .. 1e100: for the chute material (Y = 8e9 Pa, A = 2e-5 s) alpha is in
    [1e-100/Y, 1e100/Y] (A's bounds, (1e+-100/A)^2, are wider); naive_scale keeps a
    material whole, so any alpha > 0 is allowed."""
    from collide.scaling import alpha_range, naive_scale, scale

    lo, hi = alpha_range(CHUTE)
    assert lo == pytest.approx(1e-100 / 8e9, rel=1e-12, abs=0)
    assert hi == pytest.approx(1e100 / 8e9, rel=1e-12, abs=0)
    lo_s, hi_s = alpha_range(STEEL)  # A unknown: Y alone
    assert (lo_s, hi_s) == (pytest.approx(1e-100 / 2.06e11, rel=1e-12, abs=0),
                            pytest.approx(1e100 / 2.06e11, rel=1e-12, abs=0))
    assert alpha_range(CHUTE, naive=True) == (0.0, math.inf)
    assert scale(CHUTE, 0.5 * hi).Y == pytest.approx(0.5 * hi * 8e9, rel=1e-12, abs=0)
    with pytest.raises(InputError, match="alpha = "):
        scale(CHUTE, 2 * hi)
    assert naive_scale(CHUTE, 2 * hi).Y == CHUTE.Y


def test_materials_json_keeps_non_ascii_text(tmp_path):
    """save_materials writes UTF-8 text that a person can read (like its TOML): the
    source "Pöschel, Salueña & Schwager" appears as typed, not as \\u escapes, and the file
    loads back to the same material."""
    from collide.materials import load_materials, save_materials

    path = save_materials(tmp_path / "m.json", STEEL)
    text = path.read_text(encoding="utf-8")
    assert "Pöschel, Salueña" in text and "\\u00" not in text
    assert load_materials(path)["steel"] == STEEL
