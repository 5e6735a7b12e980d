"""Invariants of the similarity transform, over many decades (hypothesis)."""

import math

from hypothesis import given
from hypothesis import strategies as st

from collide import Material, System, naive_scale, pair, scale, symbolic
from collide import _generated as gen

decades = st.floats(-3.0, 3.0).map(lambda e: 10.0**e)
radii = st.floats(-6.0, 1.0).map(lambda e: 10.0**e)
materials = st.builds(
    Material, name=st.just("m"), Y=st.floats(6.0, 12.0).map(lambda e: 10.0**e),
    nu=st.floats(-0.9, 0.49), rho=st.floats(2.0, 4.5).map(lambda e: 10.0**e),
    A=st.floats(-8.0, -3.0).map(lambda e: 10.0**e))
systems = st.builds(System, material=materials, radius=radii, length=radii.map(lambda r: 100 * r),
                    time=decades, impact_speed=st.floats(-4.0, 2.0).map(lambda e: 10.0**e),
                    mu=st.floats(0.0, 1.0))


def rel(a, b):
    return abs(a - b) / abs(b)


def b_of(s: System, r2_factor=1.7):
    p = pair(s.material, s.radius, s.material, r2_factor * s.radius)
    return gen.damping_b(p.A, p.kappa, p.m_eff, s.impact_speed)


@given(radii, radii, decades)
def test_F_homogeneous_degree_minus_one(r1, r2, alpha):
    assert rel(gen.radius_F(alpha * r1, alpha * r2), gen.radius_F(r1, r2) / alpha) < 1e-12


@given(systems, decades)
def test_scale_round_trip(s, alpha):
    back = scale(scale(s, alpha), 1 / alpha)
    for name in ("radius", "length", "time", "impact_speed"):
        assert rel(getattr(back, name), getattr(s, name)) < 1e-12
    for name in ("Y", "rho", "A"):
        assert rel(getattr(back.material, name), getattr(s.material, name)) < 1e-12
    assert back.material.nu == s.material.nu and back.mu == s.mu


@given(systems, decades)
def test_b_invariant_under_correct_scaling(s, alpha):
    assert rel(b_of(scale(s, alpha)), b_of(s)) < 1e-12


@given(systems, decades)
def test_b_under_naive_scaling(s, alpha):
    p = float(symbolic.naive_b_exponent)
    assert p == -0.9
    assert rel(b_of(naive_scale(s, alpha)), b_of(s) * alpha**p) < 1e-12
    if not math.isclose(alpha, 1.0, rel_tol=1e-3):
        # alpha < 1 is more damped (larger b), alpha > 1 more elastic
        assert (b_of(naive_scale(s, alpha)) > b_of(s)) == (alpha < 1)
