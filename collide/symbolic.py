"""The derivations of Pöschel, Salueña & Schwager, done in SymPy.

This module is the single home of the formulas. Every expression below is
*derived* from the equation of motion (5) of the paper, not typed in; the
tests compare each one with the form printed in the paper. The numeric code
of collide uses functions generated from these expressions
(:func:`generate_source` writes ``collide/_generated.py``; a test checks the
file is current).

Equation numbers refer to T. Pöschel, C. Salueña and T. Schwager,
"Scaling properties of granular materials", Phys. Rev. E 64, 011308 (2001),
doi:10.1103/PhysRevE.64.011308.

Names
-----
xi0, tau0
    Characteristic compression and time, eq. (7).
dimensionless_eom, elastic_coefficient, b_expr
    Eq. (6): ``x'' + (5/4) x^{3/2} + b sqrt(x) x' = 0``.
radius_function, F_homogeneity
    Eqs. (8)-(9): ``F(alpha R_i, alpha R_j) = F(R_i, R_j) / alpha``.
scaling_solution, elastic_constant_factor, A_factor, mu_factor, gamma_t_factor
    Eqs. (11)-(18): the faithful similarity transform.
naive_b_exponent
    How b changes under naive (length-only) scaling: ``alpha^(-9/10)``.
similarity_exponent
    The rule of dimensions: ``L^a T^b M^c`` scales as ``alpha^(a + b/2 + 3c)``.
elastic_duration, restitution_c1
    tau_c(b = 0) = (4/5) B(2/5, 1/2) and c1 of e = 1 - c1 b + O(b^2), (4/5) B(3/5, 3/2).
Derivation, DERIVATIONS
    Each derived expression next to the form printed in the paper and its equation
    number: what the tests compare and the documentation's Derivations page shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

__all__ = [
    "t", "xi", "xi_dot", "kappa", "m_eff", "A", "g", "Y", "nu", "rho", "R_i", "R_j",
    "alpha", "mu", "gamma_t", "x", "v", "b",
    "eom_residual", "xi0", "tau0", "elastic_coefficient", "b_expr", "dimensionless_eom",
    "kappa_expr", "R_eff_expr", "m_eff_expr", "sphere_mass_expr", "sphere_inertia_expr", "radius_function",
    "F_printed", "F_homogeneity", "prefactor_expansion",
    "scaling_solution", "kappa_over_m_factor", "A_factor", "elastic_constant_factor",
    "Y_factor", "mu_factor", "gamma_t_factor", "naive_b_exponent", "similarity_exponent",
    "normal_force_expr", "hertz_energy_expr", "dimensionless_force_expr",
    "dimensionless_rhs_expr", "tangential_force_expr", "normal_force_clipped_expr", "generate_source",
    "elastic_duration", "restitution_c1", "Derivation", "DERIVATIONS",
    # the regularised form of eq. (6) used by collide.ode and collide.reference
    "sigma", "y_reg", "regularised_rhs_exprs", "regularised_force_expr", "elastic_potential_expr",
    "dissipation_expr", "regularised_dissipation_expr", "regularised_twice_potential_expr",
]

# --- symbols -----------------------------------------------------------------
t, tau = sp.symbols("t tau", positive=True)
xi = sp.Symbol("xi", nonnegative=True)
xi_dot, xi_ddot = sp.symbols("xi_dot xi_ddot", real=True)
kappa, m_eff, A, g = sp.symbols("kappa m_eff A g", positive=True)
Y, nu, rho = sp.symbols("Y nu rho", positive=True)
Y_i, Y_j, nu_i, nu_j = sp.symbols("Y_i Y_j nu_i nu_j", positive=True)
R_i, R_j, m_i, m_j, R_eff = sp.symbols("R_i R_j m_i m_j R_eff", positive=True)
alpha, mu, gamma_t, G = sp.symbols("alpha mu gamma_t G", positive=True)
x, v, x_ddot = sp.symbols("x v x_ddot", real=True)
b = sp.Symbol("b", nonnegative=True)
v_t, F_n = sp.symbols("v_t F_n", real=True)

# --- the contact laws, eqs. (2)-(3) --------------------------------------------
#: Effective radius and mass of a pair.
R_eff_expr = R_i * R_j / (R_i + R_j)
m_eff_expr = m_i * m_j / (m_i + m_j)
#: Mass of a sphere, m = (4/3) pi rho R^3.
sphere_mass_expr = sp.Rational(4, 3) * sp.pi * rho * R_i**3
#: Moment of inertia of a solid sphere, I = (2/5) m R^2 (kept unevaluated so that the
#: generated code multiplies in this order, ((2/5) m) R^2).
sphere_inertia_expr = sp.Mul(sp.Rational(2, 5), m_i, R_i**2, evaluate=False)
#: Hertz prefactor for two materials; for equal ones it is eq. (2),
#: kappa = 2Y/(3(1-nu^2)) sqrt(R_eff)  (1/E* = (1-nu_i^2)/Y_i + (1-nu_j^2)/Y_j).
kappa_expr = sp.Rational(4, 3) * sp.sqrt(R_eff) / ((1 - nu_i**2) / Y_i + (1 - nu_j**2) / Y_j)

#: Elastic energy whose derivative is the Hertz force: (2/5) kappa xi^(5/2).
hertz_energy_expr = sp.Rational(2, 5) * kappa * xi ** sp.Rational(5, 2)
_F_el = sp.diff(hertz_energy_expr, xi)  # Hertz, eq. (2)
#: Viscoelastic normal force, eqs. (2)+(3): F = kappa xi^(3/2) + A xi_dot dF_el/dxi.
normal_force_expr = _F_el + A * xi_dot * sp.diff(_F_el, xi)
#: Regularised Coulomb friction of the paper's simple type (F_t = mu F_n when sliding).
tangential_force_expr = -sp.sign(v_t) * sp.Min(gamma_t * sp.Abs(v_t), mu * F_n)
#: The normal force clipped at zero: never attractive (the force-end criterion).
normal_force_clipped_expr = sp.Max(0, normal_force_expr)

# --- equation of motion (5) and its scales (7) ---------------------------------
#: Left-hand side of eq. (5): xi'' + F_n/m_eff.
eom_residual = xi_ddot + normal_force_expr / m_eff

_xi0 = sp.Symbol("xi_0", positive=True)
# eq. (7): m_eff g^2/2 equals the elastic energy at maximal compression.
_u = sp.Symbol("u", positive=True)  # u = xi_0^(5/2): the energy balance is linear in u
(_u_sol,) = sp.solve(sp.Eq(m_eff * g**2 / 2, hertz_energy_expr.subs(xi, _u ** sp.Rational(2, 5))), _u)
xi0 = sp.powsimp(sp.expand_power_base(_u_sol ** sp.Rational(2, 5), force=True), force=True)
tau0 = xi0 / g

# eq. (6): xi = xi0 x(tau), t = tau0 tau, so xi' = (xi0/tau0) x', xi'' = (xi0/tau0^2) x''.
_eom_scaled = eom_residual.subs(
    {xi: xi0 * x, xi_dot: xi0 / tau0 * v, xi_ddot: xi0 / tau0**2 * x_ddot}
)
_eom_dimless = sp.expand(sp.powsimp(sp.expand(_eom_scaled / (xi0 / tau0**2)), force=True))
#: Coefficient of x^(3/2) in eq. (6): 5/4.
elastic_coefficient = sp.simplify(_eom_dimless.coeff(x_ddot, 0).subs(v, 0) / x ** sp.Rational(3, 2))
#: Prefactor of sqrt(x) x' in eq. (6), the paper's only free parameter.
b_expr = sp.simplify(sp.diff(_eom_dimless, v) / sp.sqrt(x))
#: Eq. (6) with the prefactor named b.
dimensionless_eom = x_ddot + elastic_coefficient * x ** sp.Rational(3, 2) + b * sp.sqrt(x) * v
#: Total dimensionless normal force of eq. (6) (the force-end criterion), and x''.
dimensionless_force_expr = elastic_coefficient * x ** sp.Rational(3, 2) + b * sp.sqrt(x) * v
dimensionless_rhs_expr = -dimensionless_force_expr

# --- eqs. (8)-(9): the radius function -------------------------------------------
_E = sp.Symbol("E", positive=True)  # the elastic constant Y/(rho (1-nu^2))
_same = {Y_i: Y, Y_j: Y, nu_i: nu, nu_j: nu}
_kappa_pair = kappa_expr.subs(_same).subs(R_eff, R_eff_expr)
_m_pair = m_eff_expr.subs({m_i: sphere_mass_expr, m_j: sphere_mass_expr.subs(R_i, R_j)})
_k_over_m = sp.simplify((_kappa_pair / _m_pair).subs(Y, _E * rho * (1 - nu**2)))
#: F(R_i, R_j), eq. (9): what is left of (kappa/m_eff)^(2/5) after (2 pi)^(-2/5) E^(2/5).
radius_function = sp.simplify(
    sp.powsimp(sp.expand_power_base(_k_over_m ** sp.Rational(2, 5) * (2 * sp.pi) ** sp.Rational(2, 5)
                                    / _E ** sp.Rational(2, 5), force=True), force=True)
)
#: F as printed in eq. (9).
F_printed = (R_i * R_j / (R_i + R_j)) ** sp.Rational(1, 5) / (
    (R_i**3 * R_j**3 / (R_i**3 + R_j**3)) ** sp.Rational(2, 5)
)
#: F(alpha R_i, alpha R_j) / F(R_i, R_j); simplifies to 1/alpha.
F_homogeneity = sp.simplify(radius_function.subs({R_i: alpha * R_i, R_j: alpha * R_j},
                                                 simultaneous=True) / radius_function)
#: Eq. (8): A (kappa/m_eff)^(2/5) g^(1/5) expressed through F and E.
prefactor_expansion = (2 * sp.pi) ** sp.Rational(-2, 5) * A * radius_function * g ** sp.Rational(1, 5) \
    * _E ** sp.Rational(2, 5)

# --- eqs. (10)-(15): the faithful similarity transform -------------------------
_K, _Kp, _Ap = sp.symbols("K K_p A_p", positive=True)  # kappa/m_eff, scaled, and A'
_xs, _vs = sp.symbols("xi_s v_s", positive=True)
# eq. (11) written in unprimed variables with eq. (12): xi' = alpha xi,
# dxi'/dt' = sqrt(alpha) dxi/dt, d2xi'/dt'^2 = d2xi/dt^2 (eq. 10, gravity fixed).
_scaled = _Kp * (alpha * _xs) ** sp.Rational(3, 2) \
    + sp.Rational(3, 2) * _Ap * _Kp * sp.sqrt(alpha * _xs) * sp.sqrt(alpha) * _vs
_orig = _K * _xs ** sp.Rational(3, 2) + sp.Rational(3, 2) * A * _K * sp.sqrt(_xs) * _vs
_diff = sp.expand(_scaled - _orig)
#: Solution of eq. (13): {K_p: alpha^(-3/2) K, A_p: sqrt(alpha) A}.
scaling_solution = sp.solve(
    [_diff.coeff(_vs, 0), sp.expand(_diff.coeff(_vs, 1))], [_Kp, _Ap], dict=True
)[0]
kappa_over_m_factor = sp.simplify(scaling_solution[_Kp] / _K)
A_factor = sp.simplify(scaling_solution[_Ap] / A)
# eq. (14): kappa/m_eff = E R^{-5/2} (..) with R -> alpha R; solve for E'/E.
_Ep = sp.Symbol("E_p", positive=True)
_kom = _k_over_m.subs(_E, _Ep).subs({R_i: alpha * R_i, R_j: alpha * R_j}, simultaneous=True)
(_Ep_sol,) = sp.solve(sp.Eq(_kom, kappa_over_m_factor * _k_over_m), _Ep)
#: (Y/(rho(1-nu^2)))' / (Y/(rho(1-nu^2))) = alpha, eq. (15).
elastic_constant_factor = sp.simplify(_Ep_sol / _E)
#: Y'/Y at fixed density and Poisson ratio.
Y_factor = elastic_constant_factor
# eqs. (16)-(18): F_t'/m' = F_t/m with F_n'/m' = F_n/m and F_t = mu F_n.
_mup = sp.Symbol("mu_p", positive=True)
_m, _Fn = sp.symbols("m_s F_s", positive=True)
_Mfac = alpha**3  # masses at fixed density
(_mu_sol,) = sp.solve(sp.Eq(_mup * (_Mfac * _Fn) / (_Mfac * _m), mu * _Fn / _m), _mup)
mu_factor = sp.simplify(_mu_sol / mu)
# viscous branch of the friction law, F_t = gamma_t v_t, with v' = sqrt(alpha) v.
_gp = sp.Symbol("gamma_p", positive=True)
(_g_sol,) = sp.solve(sp.Eq(_gp * sp.sqrt(alpha) * v_t / (_Mfac * _m), gamma_t * v_t / _m), _gp)
#: gamma_t'/gamma_t = alpha^(5/2).
gamma_t_factor = sp.simplify(_g_sol / gamma_t)

# --- naive scaling --------------------------------------------------------------
# lengths by alpha, same material, impact speed by sqrt(alpha): b'/b = alpha^p.
_b_sub = b_expr.subs({kappa: _kappa_pair, m_eff: _m_pair})
_b_naive = _b_sub.subs({R_i: alpha * R_i, R_j: alpha * R_j, g: sp.sqrt(alpha) * g},
                       simultaneous=True)
#: Exponent p of b'/b = alpha^p under naive scaling: -9/10.
naive_b_exponent = sp.simplify(sp.log(sp.simplify(_b_naive / _b_sub)) / sp.log(alpha))
naive_b_exponent = sp.nsimplify(sp.expand_log(naive_b_exponent, force=True))


def similarity_exponent(length: int | sp.Rational, time=0, mass=0) -> sp.Expr:
    """Exponent p such that a quantity of dimension L^a T^b M^c scales as alpha^p.

    Lengths scale as alpha; time follows from eq. (10) (gravity fixed):
    ``d^2(alpha x)/dt'^2 = d^2x/dt^2`` gives t' = sqrt(alpha) t; masses follow
    from fixed density, ``M L^-3`` invariant. Hence p = a + b/2 + 3c.

    Parameters
    ----------
    length, time, mass : int or sympy.Rational
        The exponents a, b, c of length, time and mass in the quantity's dimension.

    Returns
    -------
    sympy.Expr
        The exponent p (a rational number).
    """
    tp = sp.Symbol("tp", positive=True)
    (t_fac,) = sp.solve(sp.Eq(alpha / tp**2, 1), tp)  # eq. (10)
    (m_fac,) = sp.solve(sp.Eq(sp.Symbol("mp", positive=True) / alpha**3, 1),
                        sp.Symbol("mp", positive=True))
    factor = alpha**length * t_fac**time * m_fac**mass
    return sp.nsimplify(sp.expand_log(sp.log(factor), force=True) / sp.log(alpha))


# --- code generation --------------------------------------------------------------
class _Printer(PythonCodePrinter):
    """Plain arithmetic only (``x**(3/2)``), so that one function serves
    Python floats, NumPy, JAX and numba alike.

    Squares and cubes are written as products (``R_i*R_i*R_i``): each product of
    numbers scaled by powers of two is the unscaled product scaled exactly, so the
    correctly scaled systems of the paper with alpha = 16 or 1/16 repeat the original's
    arithmetic bit for bit. ``R_i**3``, evaluated by ``pow`` (NumPy's, the C library's),
    is not always correctly rounded: for 2 of the chute's 1000 radii the scaled mass
    missed 4096 m by one unit in the last place, and the scaled run left the original's
    trajectory at that sphere's first contact (docs/measured/issue11/s9/)."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Rational and not exp.is_Integer:
            return f"{self.parenthesize(base, 100)}**({exp.p}/{exp.q})"
        if exp == -1:
            return f"1/{self.parenthesize(base, 100)}"
        if exp in (2, 3):
            factor = self.parenthesize(base, 100)
            return "(" + "*".join([factor] * int(exp)) + ")"
        return super()._print_Pow(expr, rational=rational)

    def _print_Pi(self, expr):
        return "3.141592653589793"


def _generated_functions() -> list[tuple[str, tuple, sp.Expr, str]]:
    """(name, arguments, expression, docstring) of every generated function."""
    return [
        ("sphere_mass", (rho, R_i), sphere_mass_expr, "Mass (4/3) pi rho R^3 [kg]."),
        ("effective_radius", (R_i, R_j), R_eff_expr, "R_i R_j/(R_i+R_j) [m]."),
        ("effective_mass", (m_i, m_j), m_eff_expr, "m_i m_j/(m_i+m_j) [kg]."),
        ("hertz_kappa", (Y_i, nu_i, Y_j, nu_j, R_eff), kappa_expr,
         "Hertz prefactor kappa [N/m^(3/2)], eq. (2), for two materials."),
        ("xi0", (m_eff, kappa, g), xi0, "Characteristic compression xi_0 [m], eq. (7)."),
        ("tau0", (m_eff, kappa, g), tau0, "Characteristic time tau_0 [s], eq. (7)."),
        ("damping_b", (A, kappa, m_eff, g), b_expr,
         "Dimensionless damping b of eq. (6) (A [s], kappa, m_eff [kg], g [m/s])."),
        ("radius_F", (R_i, R_j), radius_function, "Radius function F(R_i, R_j), eq. (9)."),
        ("normal_force", (xi, xi_dot, kappa, A), normal_force_expr,
         "Viscoelastic normal force [N], eqs. (2)-(3), not yet clipped at zero."),
        ("normal_force_clipped", (xi, xi_dot, kappa, A), normal_force_clipped_expr,
         "Viscoelastic normal force [N] clipped at zero (never attractive)."),
        ("tangential_force", (v_t, gamma_t, mu, F_n), tangential_force_expr,
         "Regularised Coulomb force [N]: -sign(v_t) min(gamma_t |v_t|, mu F_n)."),
        ("sphere_inertia", (m_i, R_i), sphere_inertia_expr,
         "Moment of inertia (2/5) m R^2 of a solid sphere [kg m^2]."),
        ("elastic_duration", (m_eff, kappa, g), sp.Float(elastic_duration.evalf(20), 17) * tau0,
         "Duration [s] of an elastic Hertz collision, (4/5) B(2/5, 1/2) tau_0 (eq. 7)."),
        ("hertz_energy", (xi, kappa), hertz_energy_expr, "Elastic energy (2/5) kappa xi^(5/2) [J]."),
        ("dimensionless_force", (x, v, b), dimensionless_force_expr,
         "Total normal force of eq. (6) in units of m_eff xi_0/tau_0^2 (not clipped)."),
        ("dimensionless_rhs", (x, v, b), dimensionless_rhs_expr, "x'' of eq. (6)."),
    ]


def generate_source() -> str:
    """Python source of ``collide/_generated.py`` (plain arithmetic functions)."""
    printer = _Printer({"fully_qualified_modules": False})
    ordered = _Printer({"fully_qualified_modules": False, "order": "none"})
    lines = [
        '"""Generated by ``python -m collide.symbolic`` from collide/symbolic.py: do not edit.',
        "",
        "Plain arithmetic, usable on floats, NumPy and JAX arrays and inside numba kernels.",
        '"""',
        "",
        "from math import copysign",
        "",
    ]
    for name, args, expr, doc in _generated_functions():
        arglist = ", ".join(str(a) for a in args)
        # sphere_inertia is an unevaluated product: print it in its written order
        body = (ordered if name == "sphere_inertia" else printer).doprint(expr)
        tex = sp.latex(expr, symbol_names=_LATEX_NAMES)
        docs = [f'    r"""{doc}', "", f"    .. math:: {tex}", "", "    Parameters",
                "    ----------"]
        for a in args:
            docs += [f"    {a} : float or array", f"        {_ARG_DOCS[a]}"]
        docs += ['    """']
        lines += ["", f"def {name}({arglist}):", *docs, f"    return {body}", ""]
    return "\n".join(lines).rstrip() + "\n"


#: What each argument of a generated function is, with its unit (for the docstrings).
_ARG_DOCS = {
    rho: "Density [kg/m^3].", R_i: "Radius of sphere i [m].", R_j: "Radius of sphere j [m].",
    m_i: "Mass of sphere i [kg].", m_j: "Mass of sphere j [kg].",
    Y_i: "Young modulus of sphere i [Pa].", Y_j: "Young modulus of sphere j [Pa].",
    nu_i: "Poisson ratio of sphere i.", nu_j: "Poisson ratio of sphere j.",
    R_eff: "Effective radius R_i R_j/(R_i + R_j) [m].",
    m_eff: "Effective mass m_i m_j/(m_i + m_j) [kg].",
    kappa: "Hertz prefactor of eq. (2) [N/m^(3/2)].",
    g: "Impact speed [m/s] (the paper's impact rate g).",
    A: "Dissipative constant of eq. (3) [s].",
    xi: "Compression (overlap) xi >= 0 [m].", xi_dot: "Compression rate dxi/dt [m/s].",
    v_t: "Relative tangential velocity of the contact point [m/s].",
    gamma_t: "Tangential regularisation (viscous) coefficient [N s/m].",
    mu: "Coulomb friction coefficient.", F_n: "Normal force [N], >= 0.",
    x: "Dimensionless compression xi/xi_0 of eq. (6).",
    v: "Dimensionless compression rate dx/dtau of eq. (6).",
    b: "Dimensionless damping of eq. (6).",
}


# === appended for issue 3 (collide/collision.py): regularised eq. (6) and c1 =========
# Substituting x = y^2 and dt = 2 y dsigma into eq. (6) removes the square roots:
# dy/dsigma = x', dx'/dsigma = 2 y x'', dtau/dsigma = 2 y, a polynomial (analytic)
# system, so the sqrt(x) start and the x -> 0 end are ordinary points.
sigma = sp.Symbol("sigma", real=True)
y_reg = sp.Symbol("y", positive=True)  # y = sqrt(x) on the contact (x > 0)


def _regularise(expr):
    return sp.expand(sp.powsimp(expr.subs(x, y_reg**2), force=True))


#: Right-hand side (dy, dv, dtau)/dsigma of eq. (6) in sigma-time, x = y^2:
#: (v, -2 y^2 (b v + (5/4) y^2), 2 y).
regularised_rhs_exprs = (
    v,
    sp.expand(2 * y_reg * _regularise(dimensionless_rhs_expr)),
    2 * y_reg,
)
#: Dimensionless normal force of eq. (6) divided by sqrt(x) = y: b v + (5/4) y^2.
#: It has the sign of the force, and crosses zero (simply) where the force does.
regularised_force_expr = sp.expand(_regularise(dimensionless_force_expr) / y_reg)

# Energy of eq. (6): v^2/2 + U(x) with U' = (5/4) x^{3/2}; dE/dtau = -b sqrt(x) v^2.
elastic_potential_expr = sp.integrate(elastic_coefficient * x ** sp.Rational(3, 2), (x, 0, x))
_xp = sp.Symbol("x_p", positive=True)
_v_elastic = sp.sqrt(1 - 2 * elastic_potential_expr.subs(x, _xp))  # b = 0, E = 1/2
_ut = sp.Symbol("u_t", positive=True)  # u = x^(5/2): the energy balance is linear in u
(_ut_sol,) = sp.solve(sp.Eq(_v_elastic.subs(_xp, _ut ** sp.Rational(2, 5)) ** 2, 0), _ut)
_x_turn = sp.simplify(_ut_sol ** sp.Rational(2, 5))  # maximal compression, 1


def _beta_integral(integrand, var, upper):
    """integral_0^upper integrand dvar for integrand = c var^a (1 - var^k)^p, as a Beta function."""
    _u = sp.Symbol("u", positive=True)
    k = sp.Rational(5, 2)
    sub = sp.powsimp(sp.expand_power_base(
        (integrand.subs(var, _u ** (1 / k)) * sp.diff(_u ** (1 / k), _u)), force=True), force=True)
    assert upper == 1
    coeff, rest = sub.as_independent(_u)
    powers = sp.Mul.make_args(rest)
    a = sum((f.as_base_exp()[1] for f in powers if f.as_base_exp()[0] == _u), sp.Integer(0))
    q = sum((f.as_base_exp()[1] for f in powers if f.as_base_exp()[0] == 1 - _u), sp.Integer(0))
    return coeff * sp.beta(a + 1, q + 1)


#: Elastic collision duration tau_c(b=0) = 2 int_0^1 dx / v = (4/5) B(2/5, 1/2) = 2.9432...
elastic_duration = 2 * _beta_integral(1 / _v_elastic, _xp, _x_turn)
#: c1 of e = 1 - c1 b + O(b^2): e^2 = 1 - 2 Delta E with Delta E = b int sqrt(x) v^2 dtau
#: over the elastic collision, = 2 b int_0^1 sqrt(x) v dx: c1 = (4/5) B(3/5, 3/2) = 1.00891...
restitution_c1 = 2 * _beta_integral(sp.sqrt(_xp) * _v_elastic, _xp, _x_turn)
#: Dissipated power of eq. (6): -dE/dtau with E = v^2/2 + U(x): b sqrt(x) v^2.
dissipation_expr = sp.simplify(-v * (dimensionless_rhs_expr
                                     + sp.diff(elastic_potential_expr, x)))
#: The same per unit b and per unit sigma (x = y^2, dtau = 2 y dsigma): 2 y^2 v^2.
regularised_dissipation_expr = sp.expand(2 * y_reg * _regularise(dissipation_expr) / b)
#: 2 U(x) at x = y^2: y^5 (with e^2 = 1 - 2 b D - 2 U(x_end), D = int 2 y^2 v^2 dsigma).
regularised_twice_potential_expr = sp.expand(2 * _regularise(elastic_potential_expr))



# === what is derived against what is printed ====================================
@dataclass(frozen=True)
class Derivation:
    """One derived expression next to the form printed in the paper.

    Parameters
    ----------
    name : str
        What is derived (the attribute of this module, or how it is built from them).
    symbol : str
        LaTeX of the left-hand side, e.g. ``\\xi_0``.
    derived : sympy.Expr
        The expression derived in this module.
    printed : sympy.Expr
        The form printed in the paper (or the literature), typed in independently.
    equation : str or None
        The paper's equation number, e.g. ``"(7)"``; None where the paper prints no
        formula (collide's own derivation, see ``source``).
    source : str
        Where the printed form comes from.
    printed_tex : str
        The printed form as the paper typesets it (LaTeX); default the LaTeX of ``printed``.
    """

    name: str
    symbol: str
    derived: sp.Expr
    printed: sp.Expr
    equation: str | None
    source: str
    printed_tex: str = ""

    def holds(self) -> bool:
        """True when ``simplify(derived - printed)`` is zero."""
        return sp.simplify(self.derived - self.printed) == 0

    def derived_tex(self) -> str:
        """LaTeX of the derived expression, in the paper's notation."""
        return sp.latex(self.derived, symbol_names=_LATEX_NAMES)

    def paper_tex(self) -> str:
        """LaTeX of the printed form: ``printed_tex`` when given, else of ``printed``."""
        return self.printed_tex or sp.latex(self.printed, symbol_names=_LATEX_NAMES)


_PSS = "Pöschel, Salueña & Schwager (2001)"
_LATEX_NAMES = {xi_dot: r"\dot\xi", m_eff: r"m^{\rm eff}", R_eff: r"R^{\rm eff}"}
_r = sp.Rational
_Ep_sym = sp.Symbol("E", positive=True)  # Y/(rho (1-nu^2)) in eq. (8)

#: Every derived expression with the form printed in the paper, in the paper's order.
#: ``tests/test_symbolic.py`` checks each pair; the documentation renders them.
DERIVATIONS: tuple[Derivation, ...] = (
    Derivation("kappa_expr (equal materials)", r"\kappa",
               kappa_expr.subs({Y_i: Y, Y_j: Y, nu_i: nu, nu_j: nu}),
               2 * Y / (3 * (1 - nu**2)) * sp.sqrt(R_eff), "(2)", _PSS,
               r"\frac{2Y}{3\left(1-\nu^2\right)}\sqrt{R^{\rm eff}}"),
    Derivation("normal_force_expr", r"F^n = F^n_{\rm el} + F^n_{\rm dis}", normal_force_expr,
               kappa * xi ** _r(3, 2) + _r(3, 2) * A * kappa * sp.sqrt(xi) * xi_dot, "(2), (3)",
               _PSS, r"\kappa \xi^{3/2} + \frac32 A\kappa\sqrt{\xi}~\frac{d\xi}{dt}"),
    Derivation("elastic_coefficient", r"\text{coefficient of } \hat\xi^{3/2}",
               elastic_coefficient, _r(5, 4), "(6)", _PSS, r"\frac54"),
    Derivation("b_expr", "b", b_expr,
               _r(3, 2) * _r(5, 4) ** _r(3, 5) * A * (kappa / m_eff) ** _r(2, 5) * g ** _r(1, 5),
               "(6)", _PSS, r"\frac32\left(\frac54\right)^{3/5} A\left(\frac{\kappa}"
               r"{m^{\rm eff}}\right)^{2/5} g^{1/5}"),
    Derivation("xi0", r"\xi_0", xi0, (_r(5, 4) * m_eff / kappa) ** _r(2, 5) * g ** _r(4, 5), "(7)",
               _PSS, r"\left(\frac54\frac{m^{\rm eff}}{\kappa}\right)^{2/5} g^{4/5}"),
    Derivation("tau0", r"\tau_0", tau0, (_r(5, 4) * m_eff / kappa) ** _r(2, 5) * g ** _r(-1, 5),
               "(7)", _PSS, r"\xi_0/g"),
    Derivation("A (kappa/m_eff)^(2/5) g^(1/5), same material", r"A\left(\frac{\kappa}"
               r"{m^{\rm eff}}\right)^{2/5} g^{1/5}",
               (A * _k_over_m ** _r(2, 5) * g ** _r(1, 5)).subs(_E, _Ep_sym),
               (2 * sp.pi) ** _r(-2, 5) * A * F_printed * g ** _r(1, 5) * _Ep_sym ** _r(2, 5),
               "(8)", _PSS + r"; here E = Y/(rho (1 - nu^2))",
               r"\left(2\pi\right)^{-2/5} A F(R_i,R_j)\, g^{1/5} \left(\frac{Y}"
               r"{\rho\left(1-\nu^2\right)}\right)^{2/5}"),
    Derivation("radius_function", "F(R_i, R_j)", radius_function, F_printed, "(9)", _PSS,
               r"\frac{\left[R_iR_j/\left(R_i+R_j\right)\right]^{1/5}}{\left[R_i^3R_j^3/"
               r"\left(R_i^3+R_j^3\right)\right]^{2/5}}"),
    Derivation("F_homogeneity", r"F(\alpha R_i, \alpha R_j) / F(R_i, R_j)", F_homogeneity,
               1 / alpha, "text after (9)", _PSS, r"\alpha^{-1}"),
    Derivation("similarity_exponent(time=1)", r"t^\prime / t",
               alpha ** similarity_exponent(0, 1, 0), sp.sqrt(alpha), "(10)", _PSS,
               r"\sqrt{\alpha}"),
    Derivation("kappa_over_m_factor", r"\frac{\kappa^\prime/(m^{\rm eff})^\prime}"
               r"{\kappa/m^{\rm eff}}", kappa_over_m_factor, alpha ** _r(-3, 2), "(14)", _PSS,
               r"\alpha^{-3/2}"),
    Derivation("A_factor", r"A^\prime / A", A_factor, sp.sqrt(alpha), "(14), (15)", _PSS,
               r"\sqrt{\alpha}"),
    Derivation("elastic_constant_factor", r"\left(\frac{Y}{\rho(1-\nu^2)}\right)^\prime"
               r"\Big/ \frac{Y}{\rho(1-\nu^2)}", elastic_constant_factor, alpha, "(15)", _PSS,
               r"\alpha"),
    Derivation("mu_factor", r"\mu^\prime / \mu", mu_factor, sp.Integer(1), "(18)", _PSS, "1"),
    Derivation("gamma_t_factor", r"\gamma_t^\prime / \gamma_t", gamma_t_factor,
               alpha ** _r(5, 2), None, "collide: the viscous branch F_t = gamma_t v_t of the "
               "regularised friction scaled as eq. (16) requires (the paper gives no gamma_t)"),
    Derivation("naive_b_exponent", r"\log_\alpha (b^\prime / b)\ \text{(naive)}",
               naive_b_exponent, _r(-9, 10), None, "collide: from eqs. (8)-(9), F ~ 1/alpha "
               "and g ~ sqrt(alpha); the paper states only the direction (alpha < 1 more damped)"),
    Derivation("elastic_duration", r"\tau_c(b=0)/\tau_0", elastic_duration,
               _r(4, 5) * sp.beta(_r(2, 5), _r(1, 2)), None,
               "the elastic Hertz collision time (e.g. Schwager & Pöschel 2008)",
               r"\frac45 B\left(\frac25, \frac12\right)"),
    Derivation("restitution_c1", r"c_1 = -\left.\frac{de}{db}\right|_{b=0}", restitution_c1,
               _r(4, 5) * sp.beta(_r(3, 5), _r(3, 2)), None,
               "collide; Ramírez et al. (1999) print C_1 = 1.15344 = c_1 (5/4)^(3/5)",
               r"\frac45 B\left(\frac35, \frac32\right)"),
)


if __name__ == "__main__":  # pragma: no cover - regenerates the numeric module
    from pathlib import Path

    path = Path(__file__).with_name("_generated.py")
    path.write_text(generate_source())
    print(f"wrote {path}")
