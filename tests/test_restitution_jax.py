"""collide's restitution under jax.jit, jax.vmap and jax.grad, and its derivatives against
the mpmath reference (an 8th-order central difference at 30 digits: no float64 difference
enters the comparison), plus the large-b durations against fresh reference values."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import collide
from collide import collision as col
from collide import symbolic
from collide.materials import Material, material
from collide.reference import derivative, reference

C1 = float(symbolic.restitution_c1)  # de/db at b = 0 (e = 1 - c1 b + ...)


def _fn(quantity, end):
    f = col.restitution if quantity == "e" else col.duration
    return lambda b: f(b, end=end)


# --- derivatives against the reference ------------------------------------------------
# b: below and above the small-b series' range (2.5e-3), inside the pieces, on both sides
# of the fitted range B (1e3 force, 8 geometric e, 100 geometric tau_c), and in the tails
DERIVATIVE_CASES = {("e", "force"): (1e-6, 0.0026, 1001.0, 1e6),
                    ("duration", "force"): (3e-3, 30.0, 999.0, 1e8),
                    ("e", "geometric"): (0.1, 8.1),
                    ("duration", "geometric"): (1e-4, 7.9, 60.0, 150.0)}


@pytest.mark.parametrize("quantity,end", list(DERIVATIVE_CASES))
def test_derivative_matches_reference(quantity, end):
    # 1e-10 relative is the issue's target; measured <= 9e-13 over these classes
    b = DERIVATIVE_CASES[quantity, end]
    got = np.asarray(jax.vmap(jax.grad(_fn(quantity, end)))(jnp.asarray(b)))
    want = np.array([float(derivative(x, quantity, end, digits=30)) for x in b])
    assert np.abs(got / want - 1).max() <= 1e-10, (got, want)


@pytest.mark.parametrize("end", ["force", "geometric"])
def test_derivative_at_zero(end):
    # e = 1 - c1 b + O(b^2) at both ends, c1 = (4/5) B(3/5, 3/2) in closed form
    assert abs(float(jax.grad(_fn("e", end))(0.0)) / -C1 - 1) < 1e-12
    # tau_c'(0): the two ends differ by x_end / e = (4/5) b, so their slopes by 4/5
    d_f = float(jax.grad(_fn("duration", "force"))(0.0))
    d_g = float(jax.grad(_fn("duration", "geometric"))(0.0))
    assert abs(d_g - d_f - 0.8) < 1e-12


# --- transformations ---------------------------------------------------------------
@pytest.mark.parametrize("quantity", ["e", "duration"])
@pytest.mark.parametrize("end", ["force", "geometric"])
def test_jit_vmap_agree_with_numpy(quantity, end):
    b = np.concatenate([[0.0], np.geomspace(1e-9, 1e8, 60)])
    want = _fn(quantity, end)(b)
    got = jax.jit(jax.vmap(_fn(quantity, end)))(jnp.asarray(b))
    assert got.dtype == jnp.float64  # never float32 under jit
    # XLA's log and pow differ from NumPy's by an ulp or two; the tails (e ~ b^-5)
    # multiply that by their exponent: measured <= 5.1e-15
    assert np.allclose(np.asarray(got), want, rtol=2e-14, atol=0)


def test_float64_under_jit_with_a_python_float():
    out = jax.jit(col.restitution)(0.1)
    assert out.dtype == jnp.float64 and float(out) == col.restitution(0.1)


def test_numpy_in_numpy_out():
    assert isinstance(col.restitution(0.1), float)
    assert isinstance(col.duration(1e5), float)
    assert isinstance(col.restitution_for(1.0, "chute", 0.05), float)
    b = np.linspace(0, 50, 12).reshape(3, 4)
    for fn in (col.restitution, col.duration):
        out = fn(b)
        assert isinstance(out, np.ndarray) and out.shape == (3, 4)
    assert col.restitution_for(np.ones((2, 1)), "chute", 0.05).shape == (2, 1)
    assert isinstance(col.restitution(jnp.asarray(0.1)), jax.Array)  # jax in, jax out


def test_grad_of_the_public_functions():
    # each public function: jax.grad against a central difference of its NumPy twin
    def numeric(f, x, h):
        return (f(x + h) - f(x - h)) / (2 * h)

    cases = [
        (lambda A: col.restitution_for(1.0, "chute", 0.05, A=A), 2e-5),
        (lambda g: col.restitution_for(g, "chute", 0.05), 0.7),
        (lambda r: col.restitution_for(1.0, "chute", r), 0.05),
        (lambda r: col.restitution_for(1.0, "chute", 0.05, "steel", r, A=1e-5), 0.02),
        (lambda g: col.damping_parameter(g, "chute", 0.05), 3.0),
        (lambda A: col.collision_for(1.0, "chute", 0.05, A=A)["duration_s"], 2e-5),
        (lambda g: col.collision_for(g, "chute", 1e-6)["duration"], 1.0),
    ]
    for f, x in cases:
        got = float(jax.grad(f)(x))
        want = numeric(f, x, 1e-4 * x)
        assert abs(got / want - 1) < 1e-7, (got, want)  # difference error ~ (1e-4)^2


def test_restitution_si_is_differentiable_in_every_constant():
    base = dict(Y=8e9, nu=0.2, rho=2000.0, A=2e-5, radius_1=0.05, radius_2=0.03, Y_2=2e11,
                nu_2=0.3, rho_2=7800.0)

    def e(**kw):
        return col.restitution_si(1.0, **{**base, **kw})

    m1 = Material("one", Y=8e9, nu=0.2, rho=2000.0, A=2e-5)
    m2 = Material("two", Y=2e11, nu=0.3, rho=7800.0, A=2e-5)
    assert e() == pytest.approx(col.restitution_for(1.0, m1, 0.05, m2, 0.03), rel=1e-15)
    names = list(base)
    grads = jax.grad(lambda *v: e(**dict(zip(names, v))), argnums=tuple(range(len(names))))(
        *base.values())
    for name, got in zip(names, grads):
        x = base[name]
        h = 1e-4 * x
        want = (e(**{name: x + h}) - e(**{name: x - h})) / (2 * h)
        assert abs(float(got) / want - 1) < 1e-6, (name, got, want)
    # vmap over speeds; the wall: R_eff = R, m_eff = m (radius_2 = inf is the same)
    speeds = jnp.array([0.1, 1.0, 10.0])
    wall = jax.vmap(lambda g: col.restitution_si(g, Y=8e9, nu=0.0, rho=2000.0, A=2e-5,
                                                  radius_1=0.05, wall=True))(speeds)
    chute = material("chute")
    assert np.allclose(np.asarray(wall), col.restitution_for(np.asarray(speeds), chute, 0.05,
                                                             radius_2=math.inf), rtol=1e-15)


def test_traced_bad_input_raises():
    with pytest.raises(Exception, match="b is invalid"):
        jax.jit(col.restitution)(-1.0)
    with pytest.raises(collide.errors.InputError, match="b = -1.0"):
        col.restitution(jnp.asarray(-1.0))  # concrete: validated like NumPy
    with pytest.raises(Exception, match="A is invalid"):
        jax.jit(lambda A: col.restitution_for(1.0, "chute", 0.05, A=A))(-1e-5)


# --- durations for large b ------------------------------------------------------------
@pytest.mark.parametrize("b", [30.0, 1e2, 1e3, 1e4, 1e6, 1e8])
def test_force_duration_against_reference(b):
    want = float(reference(b, digits=30, geometric=False).duration_force)
    assert abs(col.duration(b) / want - 1) <= 1e-10
    assert abs(float(jax.jit(col.duration)(b)) / want - 1) <= 1e-10


@pytest.mark.parametrize("b", [300.0, 1000.0])
def test_geometric_duration_beyond_the_fit(b):
    # tau_g = tau_f + b T(Y_f) (the universal creep) against the full reference's values
    # (restitution_reference.json, made by scripts/fit_restitution.py at 30 digits)
    import json

    from collide.fast import DATA_PATH

    grid = {r["b"]: r for r in json.loads(DATA_PATH.with_name(
        "restitution_reference.json").read_text())["grid"]}
    want = float(grid[b]["duration_geometric"])
    assert abs(col.duration(b, end="geometric") / want - 1) <= 1e-12


def test_creep_identity_and_its_series():
    # the split tau_g = tau_f + b T(Y_f) is exact: check it against one full integration,
    # and the shipped series T(Y) against a direct integration at a Y it was not fitted at
    from collide.fast import table
    from collide.reference import creep

    b = 30.0
    r = reference(b, digits=30)
    y_f = b**2 * (0.8 * b * r.e_force) ** 0.5
    T, V = creep(y_f, digits=30)
    assert abs((r.duration_force + b * T) / r.duration_geometric - 1) < 1e-15
    assert abs(-V / b**5 / r.e_geometric - 1) < 1e-13
    c = table()["tails"]["geometric_creep"]
    Y = 5000.0
    series = 1.6 * math.log(Y) + c["D"] + sum(d * Y ** -(k + 1) for k, d in
                                               enumerate(c["coef"]))
    assert abs(series / float(creep(Y, digits=30)[0]) - 1) < 1e-13
    # at b = 1e8 the series is used at Y_f ~ 2.5e13; tau_g / b -> (8/3) ln b + const
    big = col.duration(np.array([1e7, 1e8]), end="geometric") / np.array([1e7, 1e8])
    slope = (big[1] - big[0]) / math.log(10.0)
    assert abs(slope - 8 / 3) < 1e-9


def test_issue_examples():
    # issue 9: tau_c(1e4) was printed as 1.059 (correct 0.0581); collision_for(1, chute,
    # 1e-6) as 1.129 (correct 0.0646)
    assert abs(col.duration(1e4) / 0.0580821908302583 - 1) < 1e-12
    out = col.collision_for(1.0, "chute", 1e-6)
    want = float(reference(float(out["b"]), digits=30, geometric=False).duration_force)
    assert abs(out["duration"] / want - 1) < 1e-10


def test_ode_method_is_differentiable():
    # method="ode": jax.grad through the diffrax solve (custom JVP from a forward-mode
    # solve, the event differentiated implicitly) against the fast path's derivative
    # (itself within 1e-12 of the reference); the ODE's own error at rtol = 1e-12 is
    # measured <= 6e-10 relative for de/db and dtau_c/db
    b = jnp.array([0.1, 30.0])
    got = jax.vmap(jax.grad(lambda x: col.restitution(x, method="ode")))(b)
    want = jax.vmap(jax.grad(col.restitution))(b)
    assert np.abs(np.asarray(got) / np.asarray(want) - 1).max() < 1e-8
    e = jax.jit(lambda x: col.restitution(x, method="ode"))(b)
    assert np.abs(np.asarray(e) / col.restitution(np.asarray(b)) - 1).max() < 1e-11
