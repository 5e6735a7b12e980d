"""Each derived expression against the form printed in the paper (PSS 2001)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import sympy as sp

from collide import _generated as gen
from collide import symbolic as s

half = sp.Rational(1, 2)


def same(a, b):
    return sp.simplify(a - b) == 0


def test_characteristic_scales_eq7():
    printed_xi0 = (sp.Rational(5, 4) * s.m_eff / s.kappa) ** sp.Rational(2, 5) * s.g ** sp.Rational(4, 5)
    assert same(s.xi0, printed_xi0)
    assert same(s.tau0, printed_xi0 / s.g)
    # and the defining energy balance holds
    assert same(s.m_eff * s.g**2 / 2, sp.Rational(2, 5) * s.kappa * s.xi0 ** sp.Rational(5, 2))


def test_dimensionless_equation_eq6():
    assert s.elastic_coefficient == sp.Rational(5, 4)
    printed_b = (sp.Rational(3, 2) * sp.Rational(5, 4) ** sp.Rational(3, 5) * s.A
                 * (s.kappa / s.m_eff) ** sp.Rational(2, 5) * s.g ** sp.Rational(1, 5))
    assert same(s.b_expr, printed_b)
    # a wrong exponent would not pass
    assert not same(s.b_expr, printed_b * s.g ** sp.Rational(1, 5))


def test_normal_force_eqs2_3():
    printed = s.kappa * s.xi ** sp.Rational(3, 2) + sp.Rational(3, 2) * s.A * s.kappa * sp.sqrt(s.xi) * s.xi_dot
    assert same(s.normal_force_expr, printed)
    # elastic part is minus the gradient of the Hertz energy (force on the overlap)
    assert same(s.normal_force_expr.subs(s.A, 0), sp.diff(s.hertz_energy_expr, s.xi))
    # the pair kappa reduces to eq. (2) for equal materials
    k = s.kappa_expr.subs({s.Y_i: s.Y, s.Y_j: s.Y, s.nu_i: s.nu, s.nu_j: s.nu})
    assert same(k, 2 * s.Y / (3 * (1 - s.nu**2)) * sp.sqrt(s.R_eff))


def test_radius_function_eqs8_9():
    assert same(s.radius_function, s.F_printed)
    assert same(s.F_homogeneity, 1 / s.alpha)
    # eq. (8): A (kappa/m_eff)^(2/5) g^(1/5) = (2 pi)^(-2/5) A F g^(1/5) E^(2/5)
    kap = 2 * s.Y / (3 * (1 - s.nu**2)) * sp.sqrt(s.R_i * s.R_j / (s.R_i + s.R_j))
    mi, mj = (sp.Rational(4, 3) * sp.pi * s.rho * r**3 for r in (s.R_i, s.R_j))
    lhs = s.A * (kap * (mi + mj) / (mi * mj)) ** sp.Rational(2, 5) * s.g ** sp.Rational(1, 5)
    E = sp.Symbol("E", positive=True)
    rhs = s.prefactor_expansion.subs(E, s.Y / (s.rho * (1 - s.nu**2)))
    vals = {s.A: 2e-5, s.Y: 7e9, s.nu: 0.3, s.rho: 2000, s.R_i: 0.03, s.R_j: 0.07, s.g: 1.3}
    assert float(lhs.subs(vals)) == pytest.approx(float(rhs.subs(vals)), rel=1e-13)


def test_scaling_conditions_eqs13_18():
    assert same(s.kappa_over_m_factor, s.alpha ** sp.Rational(-3, 2))
    assert same(s.A_factor, sp.sqrt(s.alpha))
    assert same(s.elastic_constant_factor, s.alpha)
    assert s.mu_factor == 1
    assert same(s.gamma_t_factor, s.alpha ** sp.Rational(5, 2))
    assert s.naive_b_exponent == sp.Rational(-9, 10)


@pytest.mark.parametrize("dim, expected", [
    ((1, 0, 0), 1), ((0, 1, 0), half), ((0, 0, 1), 3), ((2, -2, 0), 1),  # Y/(rho(1-nu^2))
    ((0, -1, 1), sp.Rational(5, 2)), ((-1, -2, 1), 1), ((1, -2, 0), 0), ((-3, 0, 1), 0),
])
def test_similarity_exponent_rule(dim, expected):
    assert s.similarity_exponent(*dim) == expected


def test_generated_module_is_current():
    from pathlib import Path

    path = Path(gen.__file__)
    assert path.read_text() == s.generate_source(), "run `python -m collide.symbolic`"


_POINTS = {
    "xi0": ((s.m_eff, s.kappa, s.g), s.xi0, (0.5, 8e8, 1.2)),
    "tau0": ((s.m_eff, s.kappa, s.g), s.tau0, (0.5, 8e8, 1.2)),
    "damping_b": ((s.A, s.kappa, s.m_eff, s.g), s.b_expr, (2e-5, 8e8, 0.5, 1.2)),
    "radius_F": ((s.R_i, s.R_j), s.F_printed, (0.03, 0.07)),
    "normal_force": ((s.xi, s.xi_dot, s.kappa, s.A), s.normal_force_expr, (1e-4, -0.3, 8e8, 2e-5)),
    "dimensionless_force": ((s.x, s.v, s.b), s.dimensionless_force_expr, (0.7, -0.4, 0.2)),
    "sphere_inertia": ((s.m_i, s.R_i), s.sphere_inertia_expr, (0.52, 0.05)),
    "elastic_duration": ((s.m_eff, s.kappa, s.g), s.elastic_duration * s.tau0, (0.5, 8e8, 1.2)),
}


@pytest.mark.parametrize("name", sorted(_POINTS))
def test_generated_matches_symbolic_float64_and_jit(name):
    args, expr, values = _POINTS[name]
    exact = float(expr.subs(dict(zip(args, values))).evalf(30))
    fn = getattr(gen, name)
    assert fn(*values) == pytest.approx(exact, rel=1e-14)
    out = jax.jit(fn)(*(jnp.asarray(v) for v in values))
    assert out.dtype == jnp.float64
    assert float(out) == pytest.approx(exact, rel=1e-14)


def test_clipped_and_tangential_laws():
    assert gen.normal_force_clipped(1e-4, -10.0, 8e8, 2e-5) == 0.0  # never attractive
    f = gen.normal_force(1e-4, 0.1, 8e8, 2e-5)
    assert gen.normal_force_clipped(1e-4, 0.1, 8e8, 2e-5) == f > 0
    assert gen.tangential_force(0.2, 10.0, 0.1, 100.0) == pytest.approx(-2.0)  # viscous branch
    assert gen.tangential_force(-50.0, 10.0, 0.1, 100.0) == pytest.approx(10.0)  # Coulomb branch
    assert gen.tangential_force(0.0, 10.0, 0.1, 100.0) == 0.0
    assert math.isfinite(gen.hertz_energy(0.0, 1.0))


def test_lowered_law_vectorises_numpy():
    x = np.linspace(0, 1, 5)
    out = gen.dimensionless_force(x, -np.ones(5), 0.3)
    assert out.dtype == np.float64 and out.shape == (5,)


# --- the published pairs as one structure (also rendered on the docs' Derivations page) ---
@pytest.mark.parametrize("d", s.DERIVATIONS, ids=lambda d: d.name)
def test_each_derivation_matches_its_printed_form(d):
    assert d.holds(), f"{d.name}: derived {d.derived} != printed {d.printed}"
    assert d.derived_tex() and d.paper_tex()


def test_derivations_cover_the_papers_equations():
    numbered = {eq for d in s.DERIVATIONS if d.equation for eq in d.equation.replace(
        "text after ", "").split(", ")}
    assert numbered >= {"(2)", "(3)", "(6)", "(7)", "(8)", "(9)", "(10)", "(14)", "(15)", "(18)"}
    assert len({d.name for d in s.DERIVATIONS}) == len(s.DERIVATIONS)


def test_derivation_check_can_fail():
    import dataclasses

    b = next(d for d in s.DERIVATIONS if d.name == "b_expr")
    wrong = dataclasses.replace(b, printed=b.printed * s.g ** sp.Rational(1, 5))
    assert not wrong.holds()
