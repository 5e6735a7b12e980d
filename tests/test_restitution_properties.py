"""Invariants of e(b) and of restitution under similarity scaling (hypothesis)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collide import symbolic
from collide.collision import damping_parameter, restitution, restitution_vs_alpha
from collide.materials import material
from collide.scaling import System

alphas = st.floats(1e-3, 1e3)
radii = st.floats(1e-4, 1.0)
speeds = st.floats(1e-3, 10.0)
bs = st.floats(0.0, 1e3)
ends = st.sampled_from(["force", "geometric"])
NAIVE_EXPONENT = float(symbolic.naive_b_exponent)  # b' / b = alpha^(-9/10)


def _system(radius, speed):
    return System(material=material("chute"), radius=radius, impact_speed=speed)


@given(alpha=alphas, radius=radii, speed=speeds)
def test_correct_scaling_keeps_e(alpha, radius, speed):
    e0, e1 = restitution_vs_alpha(_system(radius, speed), [1.0, alpha], correct=True)
    assert abs(e1 - e0) <= 1e-13  # b is invariant (Table II); only rounding is left


@given(alpha=alphas, radius=radii, speed=speeds)
def test_naive_scaling_drifts(alpha, radius, speed):
    system = _system(radius, speed)
    e0, e1 = restitution_vs_alpha(system, [1.0, alpha], correct=False)
    b0 = damping_parameter(speed, system.material, radius)
    # the drift is exactly that of b -> alpha^(-9/10) b
    assert abs(e1 - restitution(b0 * alpha**NAIVE_EXPONENT)) <= 1e-13
    if abs(math.log(alpha)) > 1e-2:  # alpha < 1: more damped; alpha > 1: more elastic
        assert (e1 < e0) if alpha < 1 else (e1 > e0)


@given(b1=bs, b2=bs, end=ends)
def test_e_is_monotone_and_bounded(b1, b2, end):
    lo, hi = sorted((b1, b2))
    e_lo, e_hi = restitution(np.array([lo, hi]), end=end)
    assert 0 < e_hi <= e_lo <= 1


@given(b=bs)
def test_force_end_is_more_elastic(b):
    # the force end comes first; the attractive tail would only slow the spheres down
    assert restitution(b, end="force") >= restitution(b, end="geometric")


@settings(max_examples=25)
@given(b=st.floats(0.0, 100.0), end=ends)
def test_fast_agrees_with_the_solver(b, end):
    # two independent routes to e: the shipped fit (of the mpmath reference) and diffrax
    assert abs(restitution(b, end=end) - restitution(b, end=end, method="ode")) <= 1e-10
