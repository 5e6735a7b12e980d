"""The two-body collision of eq. (6) integrated with diffrax.

Eq. (6) of Pöschel, Salueña & Schwager (2001), in dimensionless form,

.. math::

    x'' + \\tfrac54 x^{3/2} + b\\sqrt{x}\\,x' = 0,\\qquad x(0) = 0,\\; x'(0) = 1,

has a right-hand side that is not Lipschitz at x = 0 (the start, and the end when
the collision ends at x = 0). We integrate it in the regularised form derived in
:mod:`collide.symbolic` (``regularised_rhs_exprs``): with x = y^2 and
dtau = 2 y dsigma,

.. math::

    \\frac{dy}{d\\sigma} = v,\\quad
    \\frac{dv}{d\\sigma} = -2y^2\\left(b v + \\tfrac54 y^2\\right),\\quad
    \\frac{d\\tau}{d\\sigma} = 2y,

a polynomial system: the start (y = 0, v = 1) and the geometric end (y = 0,
v = -e) are ordinary points, no square root is ever taken, and x = y^2 >= 0.
Both ends are events located by a bisection root find on the dense output:

* ``end="force"``: the normal force b sqrt(x) v + (5/4) x^{3/2} = y (b v + (5/4) y^2)
  first falls to zero (Schwager & Pöschel 2008); the condition b v + (5/4) y |y| crosses
  zero simply there, and for b = 0 at y = 0 (the force then vanishes only at x = 0);
* ``end="geometric"``: y (hence x) returns to zero (Ramírez et al. 1999).

A first event, v = 0, gives the maximal compression y^2. At every event the
derivative of v in sigma vanishes, so e is insensitive to the event time. Where
e^2 > 1/2, e comes from the energy balance e^2 = 1 - 2 b D - x_end^{5/2} with the
dissipation D integrated alongside, so that 1 - e keeps its relative accuracy as
b -> 0; elsewhere e = -v.

The force end is located on the force F = b v + (5/4) y^2 carried as a fifth state
(scaled to O(1) near the end) for b > 1: computed from (y, v) it loses b |dv| to
cancellation, and near the end of a large-b collision F is only O(b^(-7/3)), so the old
event was off by 4e-8 (b >= 30) to 3e-5 (b = 1e3) in tau_c. The root find stops on the
width of its bracket alone, so that every tolerance gives an answer of its order.

Defaults: Tsit5, rtol = atol = 1e-12: max |e - e_ref| = 1.2e-12 (force) and 4.1e-12
(geometric) over b in [1e-8, 100] (``tests/test_collision.py``); at the force end e and
tau_c are right to 3e-13 (relative) for b up to 1e8. The geometric end of large b is
stiff for an explicit solver (4e4 steps at b = 300); the fast evaluator
(:mod:`collide.fast`) has its tails built in. A solve that misses its end raises
:class:`~collide.errors.SolverError` (:func:`solve_checked`) with diffrax's message;
:func:`differentiable` gives jit/vmap/grad-able functions of b.

References
----------
T. Schwager and T. Pöschel, Phys. Rev. E 78, 051304 (2008), doi:10.1103/PhysRevE.78.051304.
R. Ramírez, T. Pöschel, N. V. Brilliantov and T. Schwager, Phys. Rev. E 60, 4465 (1999),
doi:10.1103/PhysRevE.60.4465.
"""

from __future__ import annotations

import functools

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import sympy as sp

from . import symbolic
from .errors import SolverError

__all__ = ["SOLVERS", "END_CRITERIA", "solve", "solve_batch", "solve_scalar", "trajectory",
           "tolerance_solver", "DEFAULT_RTOL", "DEFAULT_ATOL", "DEFAULT_SOLVER"]

END_CRITERIA = ("force", "geometric")
SOLVERS = {"Tsit5": dfx.Tsit5, "Dopri5": dfx.Dopri5, "Dopri8": dfx.Dopri8,
           "Kvaerno5": dfx.Kvaerno5}
DEFAULT_SOLVER = "Tsit5"
DEFAULT_RTOL = 1e-12
DEFAULT_ATOL = 1e-12
_MAX_STEPS = 1 << 18
_SIGMA_MAX = 1e15  # events end the solve; this only bounds the interval
# The force end comes at sigma <= 2.51 for every b (b = 0 is the latest; e.g. 0.95 at
# b = 1e3). Bounding its interval turns a missed event into a cheap failure (ok = False):
# at loose tolerances (rtol >~ 1e-5) and b >~ 300 an explicit solver's trajectory runs
# along the force-free manifold b v + (5/4) y^2 ~ 0 without crossing it.
_SIGMA_MAX_FORCE = 10.0  # also bounds the first phase (v = 0 at sigma <= 1.26)

# The laws, lowered from their symbolic derivation (no law is typed here).
_ARGS = (symbolic.y_reg, symbolic.v, symbolic.b)
_drhs = tuple(sp.lambdify(_ARGS, e, modules="jax") for e in symbolic.regularised_rhs_exprs)
_force_over_y = sp.lambdify(_ARGS, symbolic.regularised_force_expr, modules="jax")
_dissipation = sp.lambdify(_ARGS, symbolic.regularised_dissipation_expr, modules="jax")
_twice_potential = sp.lambdify(_ARGS, symbolic.regularised_twice_potential_expr, modules="jax")
# The force over y, F = b v + (5/4) y^2, is carried as its own state: dF/dsigma =
# F_y y' + F_v v' with v' = -2 y^2 F (eq. 6: the acceleration is minus the force), so
#     dF/dsigma = F_y v - 2 y^2 F_v F,
# linear in F. Computed from (y, v), F would lose b |dv| to cancellation; near the force
# end F is O(b eps^2) (eps = b^(-5/3)) and its zero moves by dF / F', so that loss put
# tau_c off by 4e-8 (b = 30) to 3e-5 (b = 1e3). Carried, F keeps the relative accuracy
# of the step control.
_Fs = sp.Symbol("F")
assert sp.expand(symbolic.regularised_rhs_exprs[1]
                 + 2 * symbolic.y_reg**2 * symbolic.regularised_force_expr) == 0
_dforce = sp.lambdify(_ARGS + (_Fs,), sp.diff(symbolic.regularised_force_expr, symbolic.y_reg)
                      * symbolic.regularised_rhs_exprs[0]
                      - 2 * symbolic.y_reg**2 * sp.diff(symbolic.regularised_force_expr,
                                                        symbolic.v) * _Fs, modules="jax")


def force_scale(b):
    """S(b) = (1 + b)^(7/3): the state F S is O(1) near the force end of large b, so
    that the step control's atol never limits F there (F ~ b^(-7/3))."""
    return (1.0 + b) ** (7.0 / 3.0)


#: above this b the force end is located on the carried F; below, on F computed from
#: (y, v), which has no cancellation there (b v is small) and whose root satisfies
#: x_end = (4/5) b e to rounding, while the carried F spans 5 y^2/(4 b) ~ 1/b at small b
_CARRIED_F_ABOVE = 1.0


def _vector_field(t, y, args):
    """d(y, v, tau, D, F S)/dsigma; D = dissipated energy / b (for e near 1)."""
    del t
    b, scale = args
    yy, v, _, _, fs = y
    rhs = tuple(jnp.asarray(f(yy, v, b), dtype=jnp.float64) + 0.0 * yy for f in _drhs)
    dfs = scale * _dforce(yy, v, b, fs / scale)
    return rhs + (_dissipation(yy, v, b), dfs)


# diffrax calls event conditions as cond(t, y, args, **kwargs): here t is sigma,
# y the state (y, v, tau, D, F S) and args (b, S).
def _cond_vmax(t, y, args, **kwargs):
    del t, args, kwargs
    return y[1]


def _cond_force(t, y, args, **kwargs):
    del t, kwargs
    # F = b v + (5/4) y^2 has the sign of the force while y > 0, but its continuation
    # turns positive again past y = 0 (within one step, for small b). F - (5/2) y^2
    # past y = 0, i.e. b v + (5/4) y |y| (C^1), keeps only the first sign change; for
    # b = 0 it is the geometric end. F S is O(1) near the end (force_scale), so the
    # root finder's |f| < atol test is scale-free.
    b, scale = args
    yy, fs = y[0], y[4]
    past = jnp.where(yy < 0, 2.0, 0.0) * _force_over_y(yy, 0.0 * yy, 0.0)  # (5/4) y^2
    f = jnp.where(b > _CARRIED_F_ABOVE, fs, scale * _force_over_y(yy, y[1], b))
    return f - scale * past


def _cond_contact(t, y, args, **kwargs):
    del t, args, kwargs
    return y[0]


class _Bisection(optx.Bisection):
    """Bisection that stops on the bracket's width alone.

    optimistix's also asks |f| < atol. Near a slow crossing (the force end of large b,
    or a loose tolerance whose dense output is flat there) that test is never met and
    the root find ran out of steps: an error where a loose answer was due.
    """

    def terminate(self, fn, y, args, options, state, tags):
        del fn, args, options, tags
        width = jnp.abs(state.lower - state.upper)
        return width < self.atol + self.rtol * jnp.abs(y), optx.RESULTS.successful


_COND = {"vmax": _cond_vmax, "force": _cond_force, "geometric": _cond_contact}


def _end_conds(end):
    return _COND[end]


def _solve_phase(solver, s0, state0, args, cond, rtol, atol, saveat, max_steps,
                 adjoint=None):
    # Bisection, not Newton: where the force crosses zero slowly (large b) the
    # Newton step is dominated by rounding and never meets its step-size test.
    # Every condition here falls through zero (flip=True: no sign detection, whose
    # check would fail on lanes of a vmapped batch without an event).
    root = _Bisection(rtol=1e-13, atol=1e-14, flip=True)
    s_max = _SIGMA_MAX_FORCE if cond in (_COND["force"], _COND["vmax"]) else _SIGMA_MAX
    return dfx.diffeqsolve(
        dfx.ODETerm(_vector_field), solver, t0=s0, t1=s_max, dt0=None, y0=state0, args=args,
        stepsize_controller=dfx.PIDController(rtol=rtol, atol=atol),
        event=dfx.Event(cond, root_finder=root), saveat=saveat, max_steps=max_steps,
        throw=False, **({} if adjoint is None else {"adjoint": adjoint}))


def _solve_one(b, end, solver_name, rtol, atol, max_steps, adjoint=None):
    """Scalar b -> (e, tau_c, x_max, n_steps, ok) with float64 leaves."""
    solver = SOLVERS[solver_name]()
    b = jnp.asarray(b, dtype=jnp.float64)
    args, state0 = _start(b)
    s1 = _solve_phase(solver, state0[1] * 0.0, state0, args, _COND["vmax"], rtol, atol,
                      dfx.SaveAt(t1=True), max_steps, adjoint)
    mid = _turn(s1)
    s2 = _solve_phase(solver, s1.ts[-1], mid, args, _end_conds(end), rtol, atol,
                      dfx.SaveAt(t1=True), max_steps, adjoint)
    y, v, tau, dis, _ = (a[-1] for a in s2.ys)
    ok1 = s1.result == dfx.RESULTS.event_occurred
    ok = ok1 & (s2.result == dfx.RESULTS.event_occurred)
    result = jnp.where(ok1, s2.result._value, s1.result._value)  # diffrax's RESULTS code
    steps = s1.stats["num_steps"] + s2.stats["num_steps"]
    return {"e": _restitution(y, v, dis, b), "duration": tau, "max_compression": mid[0] ** 2,
            "end_compression": y**2, "sigma_end": s2.ts[-1], "num_steps": steps, "ok": ok,
            "result": result}


def _start(b):
    """(args, state) at contact: y = 0, v = 1, tau = D = 0, F S = b S."""
    scale = force_scale(b)
    zero, one = jnp.zeros_like(b), jnp.ones_like(b)
    return (b, scale), (zero, one, zero, zero, _force_over_y(zero, one, b) * scale)


def _turn(sol):
    """The state at maximal compression, with v = 0 exactly."""
    mid = jax.tree.map(lambda a: a[-1], sol.ys)
    return (mid[0], jnp.zeros_like(mid[1]), mid[2], mid[3], mid[4])


def _restitution(y, v, dis, b):
    """e at the end event: from the energy balance where e is near 1, else -v.

    e^2 = 1 - 2 b D - 2 U(x_end) (E = v^2/2 + U, E(0) = 1/2): the loss 2 b D is
    integrated with a relative error, so 1 - e stays accurate as b -> 0 (and b = 0
    gives e = 1 exactly at the geometric end). Where e^2 < 1/2 the subtraction
    would cancel, and -v is used.
    """
    loss = 2.0 * b * dis + _twice_potential(jnp.abs(y), v, b)
    e2 = 1.0 - loss
    by_energy = loss / (1.0 + jnp.sqrt(jnp.maximum(e2, 0.0)))  # 1 - e
    return jnp.where(e2 > 0.5, 1.0 - by_energy, -v)


@functools.lru_cache(maxsize=None)
def _compiled(end, solver_name, rtol, atol, batched, max_steps=_MAX_STEPS):
    fn = functools.partial(_solve_one, end=end, solver_name=solver_name, rtol=rtol, atol=atol,
                           max_steps=max_steps)
    return jax.jit(jax.vmap(fn) if batched else fn)


def solve(b, end="force", *, solver=DEFAULT_SOLVER, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """Integrate one collision per value of ``b`` (float64 NumPy array, any shape).

    Returns a dict of NumPy arrays of the shape of ``b``: ``e``, ``duration``
    (tau_c), ``max_compression``, ``end_compression``, ``sigma_end``, ``num_steps``,
    ``ok``. Vmapped inside; the batch is padded to the next power of two, so there is
    one compilation per size bucket (end, solver, tolerances), not per shape.
    """
    b = np.asarray(b, dtype=np.float64)
    flat = b.reshape(-1)
    n = flat.size
    size = 1 << max(0, (n - 1).bit_length())
    padded = np.concatenate([flat, np.full(size - n, flat[0])]) if size > n else flat
    fn = _compiled(end, solver, float(rtol), float(atol), True)
    out = fn(jnp.asarray(padded))
    return {k: np.asarray(a)[:n].reshape(b.shape) for k, a in out.items()}


def failure_message(code):
    """diffrax's message for a RESULTS code (``solve(...)["result"]``)."""
    code = int(code)
    if code == dfx.RESULTS.successful._value:
        return ("the integration reached its bound on the regularised time without the end "
                "event (sigma_max)")
    try:
        return str(dfx.RESULTS._index_to_message[code])
    except (AttributeError, IndexError):  # equinox internals moved
        return f"diffrax RESULTS code {code}"


def solve_checked(b, end="force", **kwargs):
    """:func:`solve`, raising :class:`~collide.errors.SolverError` (with diffrax's
    message) where a collision did not reach its end event."""
    out = solve(b, end, **kwargs)
    ok = np.asarray(out["ok"]).reshape(-1)
    if not ok.all():
        flat = np.asarray(b, dtype=np.float64).reshape(-1)
        i = int(np.argmin(ok))
        message = failure_message(np.asarray(out["result"]).reshape(-1)[i])
        raise SolverError(f"the collision at b = {float(flat[i])!r} ({end} end) did not reach its "
                          f"end event: diffrax: {message}")
    return out


@functools.lru_cache(maxsize=None)
def differentiable(field="e", end="force", *, solver=DEFAULT_SOLVER, rtol=DEFAULT_RTOL,
                   atol=DEFAULT_ATOL):
    """A jax function b -> ``field`` ("e", "duration", "max_compression", ...) for any
    shape of b, under jit/vmap/grad.

    The derivative is a custom JVP: dq/db from one forward-mode solve
    (``diffrax.ForwardMode``: the tangent of the trajectory is integrated with it, and
    the event's root find is differentiated by the implicit function theorem,
    dsigma*/db = -(dg/db)/(dg/dsigma) at the event g = 0). The tangent it returns is
    (dq/db) db, linear in db, so ``jax.grad`` works too (and compiles in seconds, where
    reverse mode through the checkpointed solve took minutes). A solve that misses its
    end raises at run time (``equinox.branched_error_if``) with diffrax's message.
    """
    messages = [failure_message(k) for k in range(_n_results())]
    rtol, atol = float(rtol), float(atol)

    def value(b):
        out = _solve_one(b, end, solver, rtol, atol, _MAX_STEPS, dfx.ForwardMode())
        code = jnp.where(out["ok"], 0, out["result"])
        return eqx.branched_error_if(out[field], ~out["ok"], code, messages)

    @jax.custom_jvp
    def one(b):
        return value(b)

    @one.defjvp
    def one_jvp(primals, tangents):
        (b,), (db,) = primals, tangents
        q, dq = jax.jvp(value, (b,), (jnp.ones_like(b),))
        return q, dq * db

    return jax.jit(jnp.vectorize(one))


def _n_results():
    try:
        return len(dfx.RESULTS._index_to_message)
    except AttributeError:  # equinox internals moved
        return 32


def solve_batch(end="force", *, solver=DEFAULT_SOLVER, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """The jitted, vmapped solver itself: 1-D float64 jax array of b -> dict (benchmarks)."""
    return _compiled(end, solver, float(rtol), float(atol), True)


def solve_scalar(end="force", *, solver=DEFAULT_SOLVER, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """The jitted scalar solver: float64 scalar b -> dict (benchmarks)."""
    return _compiled(end, solver, float(rtol), float(atol), False)


@functools.lru_cache(maxsize=None)
def tolerance_solver(end="force", solver=DEFAULT_SOLVER, batched=True, max_steps=_MAX_STEPS):
    """Jitted ``fn(b, rtol, atol) -> dict`` with the tolerances traced (one compilation
    for all tolerances; used by ``benchmarks/work_precision.py``)."""

    def fn(b, rtol, atol):
        return _solve_one(b, end, solver, rtol, atol, max_steps)

    return jax.jit(jax.vmap(fn, in_axes=(0, None, None)) if batched else fn)


def trajectory(b, end="force", n=201, *, solver=DEFAULT_SOLVER, rtol=DEFAULT_RTOL,
               atol=DEFAULT_ATOL):
    """(tau, x, v) at ``n`` points of the collision, uniform in the regularised time sigma."""
    fn = _compiled_trajectory(end, solver, float(rtol), float(atol), int(n))
    tau, x, v = fn(jnp.asarray(b, dtype=jnp.float64))
    return np.asarray(tau), np.asarray(x), np.asarray(v)


@functools.lru_cache(maxsize=None)
def _compiled_trajectory(end, solver_name, rtol, atol, n):
    def run(b):
        solver = SOLVERS[solver_name]()
        save = dfx.SaveAt(t1=True, dense=True)
        args, state0 = _start(b)
        s1 = _solve_phase(solver, state0[1] * 0.0, state0, args, _COND["vmax"], rtol, atol,
                          save, _MAX_STEPS)
        mid = _turn(s1)
        s2 = _solve_phase(solver, s1.ts[-1], mid, args, _end_conds(end), rtol, atol, save,
                          _MAX_STEPS)
        s_mid, s_end = s1.ts[-1], s2.ts[-1]
        grid = jnp.linspace(0.0, 1.0, n) * s_end

        def at(s):
            a = s1.evaluate(jnp.minimum(s, s_mid))
            c = s2.evaluate(jnp.clip(s, s_mid, s_end))
            return jax.tree.map(lambda p, q: jnp.where(s <= s_mid, p, q), a, c)

        y, v, tau, _, _ = jax.vmap(at)(grid)
        return tau, y**2, v

    return jax.jit(run)

