"""The high-precision reference (collide.reference): analytic limits, self-convergence,
an independent integrator, the closed-form c1 and the published series."""

import json

import mpmath
import pytest

from collide import symbolic
from collide.collision import RAMIREZ_C1, RAMIREZ_C2, _B_PER_BETA_G
from collide.fast import DATA_PATH
from collide.reference import reference

REFERENCE_JSON = DATA_PATH.with_name("restitution_reference.json")


def test_elastic_limit_is_exact():
    # b = 0: e = 1 and tau_c = (4/5) B(2/5, 1/2) (energy conservation, eq. 6 with b = 0)
    r = reference(0.0, digits=40)
    with mpmath.workdps(40):
        tau = mpmath.mpf(4) / 5 * mpmath.beta(mpmath.mpf(2) / 5, mpmath.mpf(1) / 2)
        assert abs(r.e_force - 1) < mpmath.mpf("1e-35")
        assert abs(r.e_geometric - 1) < mpmath.mpf("1e-35")
        assert abs(r.duration_geometric - tau) < mpmath.mpf("1e-35")
        assert abs(r.max_compression - 1) < mpmath.mpf("1e-35")


def test_symbolic_closed_forms():
    assert symbolic.elastic_duration.equals(
        symbolic.sp.Rational(4, 5) * symbolic.sp.beta(symbolic.sp.Rational(2, 5),
                                                      symbolic.sp.Rational(1, 2)))
    assert abs(float(symbolic.elastic_duration) - 2.9432751843247) < 1e-12
    # c1 = (4/5) B(3/5, 3/2), checked against a direct quadrature of 2 int sqrt(x) v dx
    quad = 2 * mpmath.quad(lambda x: mpmath.sqrt(x) * mpmath.sqrt(1 - x**2.5), [0, 1])
    assert abs(float(symbolic.restitution_c1) - float(quad)) < 1e-13


@pytest.mark.parametrize("b", [0.3, 4.0])
def test_self_convergence(b):
    # 30 and 50 working digits agree far below the 13 digits the tests need
    lo, hi = reference(b, digits=30), reference(b, digits=50)
    for end in ("force", "geometric"):
        assert abs(lo.e(end) - hi.e(end)) < mpmath.mpf("1e-25") * abs(hi.e(end))
        assert abs(lo.duration(end) - hi.duration(end)) < mpmath.mpf("1e-25")


def test_against_mpmath_odefun():
    # an independent Taylor integrator (mpmath.odefun) on the regularised system,
    # with the events found by mpmath.findroot
    b = mpmath.mpf("0.5")
    with mpmath.workdps(20):
        f = mpmath.odefun(lambda s, u: [u[1], -2 * u[0] ** 2 * (b * u[1] + 1.25 * u[0] ** 2),
                                        2 * u[0]], 0, [0, 1, 0])
        s_geo = mpmath.findroot(lambda s: f(s)[0], 2.7)
        s_force = mpmath.findroot(lambda s: b * f(s)[1] + 1.25 * f(s)[0] ** 2, 2.4)
        r = reference(0.5)
        assert abs(-f(s_geo)[1] - r.e_geometric) < 1e-15
        assert abs(-f(s_force)[1] - r.e_force) < 1e-15
        assert abs(f(s_force)[2] - r.duration_force) < 1e-15


def test_first_order_coefficient():
    # e = 1 - c1 b + c2 b^2 + ...: (1 - e)/b -> c1 with an O(b) error
    c1 = float(symbolic.restitution_c1)
    for b in (1e-6, 1e-7):
        r = reference(b)
        for end in ("force", "geometric"):
            assert abs(float((1 - r.e(end)) / b) - c1) < 2 * b


def test_ramirez_series():
    # Ramírez et al. (1999): e = 1 - C1 q + C2 q^2, q = beta g^(1/5) = (4/5)^(3/5) b.
    # The published C1, C2 (6 and 5 digits) must match the reference's expansion.
    r = reference(1e-4)
    b = mpmath.mpf(1e-4)  # the float, exactly
    c1 = mpmath.mpf(symbolic.restitution_c1.evalf(30))
    c2 = (r.e_geometric - 1 + c1 * b) / b**2  # + O(b)
    C1 = c1 * mpmath.mpf(_B_PER_BETA_G)
    C2 = c2 * mpmath.mpf(_B_PER_BETA_G) ** 2
    assert abs(C1 - RAMIREZ_C1) < 1e-5          # printed to 6 digits
    assert abs(C2 - RAMIREZ_C2) < 2e-4          # 5 digits, plus the O(b) remainder
    # the force criterion differs from the geometric one only at O(b^(5/2))
    assert abs(r.e_force - r.e_geometric) < b**2


def test_shipped_reference_is_current():
    # the tabulated grid was made by this code: recompute a few points independently
    with open(REFERENCE_JSON) as fh:
        grid = {row["b"]: row for row in json.load(fh)["grid"]}
    for b in (1e-8, 0.3, 30.0):
        r = reference(b, digits=30)
        with mpmath.workdps(30):
            for end in ("force", "geometric"):
                shipped = mpmath.mpf(grid[b][f"e_{end}"])
                assert abs(shipped - r.e(end)) < mpmath.mpf("1e-20") * shipped
