"""Fast evaluator of e(b) and tau_c(b) for eq. (6): shipped piecewise polynomials.

e(b) depends on one number, so it is tabulated once. For each end criterion
and quantity q (e or tau_c), ``log q`` is a piecewise polynomial of degree
``deg`` on ``M`` equal intervals of

.. math:: u = \\frac{w(b)}{w(B)},\\qquad w(b) = \\frac{\\sqrt b}{\\sqrt b + c},

on b in [0, B]. The variable sqrt(b) makes the small-b expansions analytic (the
force criterion has half-integer powers of b, Schwager & Pöschel 2008). Beyond
B, the large-b asymptotics are built in (derived in ``scripts/fit_restitution.py``
from the reference):

* ``end="force"``: e = b^(-5/3) (K_f + (a ln b + a') b^(-5/3) + ...): with
  x = b^(-2/3) X, tau = b^(-2/3) T, eq. (6) becomes X'' + sqrt(X) X' +
  (5/4) eps X^(3/2) = 0 with eps = b^(-5/3), and the force ends (at the
  inflection of the return) when X' = -(5/4) eps X. The duration: for eps -> 0,
  X' = 1 - (2/3) X^(3/2) relaxes to X_inf = (3/2)^(2/3) at the rate
  lambda = sqrt(X_inf) = (3/2)^(1/3); the velocity vanishes when the fast mode
  has decayed to O(eps) and the force when it has decayed to O(eps^2) (where it
  balances the creep acceleration (25/16) eps^2 X), so

  .. math:: \\tau_c b^{2/3} = \\frac{10}{3\\lambda}\\ln b + \\beta
            + \\sum_{j=1}^{3} \\varepsilon^j \\sum_{k=0}^{j+1} c_{jk} \\ln^k b

  (fitted on b in [10^2.5, 1e8]; the leading coefficient, fixed, agrees with a
  free fit to 1e-15);
* ``end="geometric"``: e = K_g b^(-5): for large b the return creeps along the
  force-free manifold b v + (5/4) x = 0, which forgets the start; in the scaled
  variables y = Y/b^2, v = V/b^5, sigma = b^3 S (eq. 6 without b, V(0) = b^5)
  the exit speed is universal, V_end = K_g. The approach is faster than
  exponential (|e b^5/K_g - 1| < 1e-13 for b > 7).

Near b = 0 the derivatives come from power series of log q in sqrt(b) (the
``small`` entries; the piecewise fit's derivative carries 1/sqrt(b)).

The coefficients live in ``collide/data/restitution_fast.json`` (one home for
both back ends), generated from :mod:`collide.reference` by
``scripts/fit_restitution.py``; max |e - e_ref| is below 1e-12 on b in [0, 1e3]
(checked at points not used in the fit).

Two back ends read the same table:

* NumPy (:func:`restitution`, :func:`duration`): in-place, chunked, a float64
  array in, an array of its shape out;
* jax.numpy (:func:`restitution_jax`, :func:`duration_jax`): works under
  ``jax.jit``, ``jax.vmap`` and ``jax.grad`` (derivatives from a custom JVP:
  the derivative of the fitted polynomial, of the tails, and of the small-b
  series near 0).

Geometric durations beyond their fitted range (b > 100): the force end followed by
the universal creep of :func:`collide.reference.creep`, tau_g = tau_f + b T(Y_f) with
T(Y) = (8/5) ln Y + D + sum_k d_k Y^-k (fitted; d_1 = 2, d_2 = 15/8, d_3 = 75/16 come
out of the fit to 1e-9).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["restitution", "duration", "restitution_jax", "duration_jax", "table",
           "DATA_PATH"]

DATA_PATH = Path(__file__).with_name("data") / "restitution_fast.json"
_CHUNK = 1 << 14


@lru_cache(maxsize=None)
def table():
    """The shipped coefficients (dict), read once."""
    with open(DATA_PATH) as fh:
        raw = json.load(fh)
    for piece in raw["pieces"].values():
        piece["array"] = np.array(piece["coef"], dtype=np.float64)  # (M, deg + 1)
        piece["rows"] = [np.ascontiguousarray(row) for row in piece["array"].T]
        piece["W"] = np.sqrt(piece["B"]) / (np.sqrt(piece["B"]) + piece["c"])
    for series in raw["small"].values():
        series["array"] = np.array(series["coef"], dtype=np.float64)
    return raw


def _piecewise(b, piece):
    """exp(piecewise polynomial) at b in [0, B] (1-D float64 array).

    In-place NumPy on chunks that stay in cache; the coefficients are gathered
    one power at a time (``np.take``) inside Horner's scheme.
    """
    out = np.empty_like(b)
    rows, M, c = piece["rows"], piece["M"], piece["c"]
    scale = M / piece["W"]
    n = min(_CHUNK, b.size)
    s, u, t, r, tmp = (np.empty(n) for _ in range(5))
    k = np.empty(n, dtype=np.intp)
    for lo in range(0, b.size, _CHUNK):
        bb = b[lo:lo + _CHUNK]
        m = bb.size
        ss, uu, tt, rr, tp, kk = s[:m], u[:m], t[:m], r[:m], tmp[:m], k[:m]
        np.sqrt(bb, out=ss)
        np.add(ss, c, out=uu)
        np.divide(ss, uu, out=uu)
        uu *= scale  # u M in [0, M]
        np.minimum(uu, M - 1, out=tt)
        kk[...] = tt  # interval index (truncation, u >= 0)
        np.subtract(uu, kk, out=tt)
        tt *= 2.0
        tt -= 1.0  # local variable in [-1, 1]
        np.take(rows[-1], kk, out=rr)
        for row in rows[-2::-1]:
            rr *= tt
            np.take(row, kk, out=tp)
            rr += tp
        np.exp(rr, out=out[lo:lo + m])
    return out


# --- large-b tails: written once for both back ends (xp = numpy or jax.numpy) -----
def _tail_e(b, end, xp=np):
    tail = table()["tails"][end]
    if end == "geometric":
        return tail["K"] * b ** -5.0
    lb, eps = xp.log(b), b ** (-5.0 / 3.0)
    poly = tail["K"] + eps * (tail["a1"] * lb + tail["a0"]) \
        + eps**2 * (tail["b2"] * lb**2 + tail["b1"] * lb + tail["b0"])
    return eps * poly


def _tail_duration_force(b, xp=np):
    """tau_c for b > B (force end): see the module docstring."""
    tail = table()["tails"]["force"]["duration"]
    lb, eps = xp.log(b), b ** (-5.0 / 3.0)
    total = tail["alpha"] * lb + tail["beta"]
    coef, epsj = iter(tail["coef"]), 1.0
    for j in range(1, tail["J"] + 1):
        epsj = epsj * eps
        poly = 0.0
        cs = [next(coef) for _ in range(j + 2)]
        for c in cs[::-1]:
            poly = poly * lb + c
        total = total + epsj * poly
    return total * b ** (-2.0 / 3.0)


def _tail_duration_geometric(b, xp=np):
    """tau_c for b > B (geometric end): the force end, then the universal creep.

    After the force end the state lies on V + (5/4) Y^2 = 0 in the universal variables
    of :func:`collide.reference.creep` (eq. 6 with b = 1; tau = b T), so tau_geometric =
    tau_force + b T(Y_f), with Y_f = b^2 sqrt(x_end), x_end = (4/5) b e_force (exact).
    T(Y) = (8/5) ln Y + D + sum_k d_k Y^-k, fitted for Y >= 300 (Y_f(100) = 2458).
    """
    creep = table()["tails"]["geometric_creep"]
    if xp is np:
        e_f, tau_f = restitution(b, "force"), duration(b, "force")
    else:
        e_f, tau_f = _jax_function("e", "force")(b), _jax_function("duration", "force")(b)
    Y = b**2 * xp.sqrt(0.8 * b * e_f)
    inv, T = 1.0 / Y, 0.0
    for c in creep["coef"][::-1]:
        T = (T + c) * inv
    T = T + creep["log_coefficient"] * xp.log(Y) + creep["D"]
    return tau_f + b * T


def restitution(b, end="force"):
    """e(b) from the shipped approximant (b: float64 array >= 0, already checked)."""
    b = np.asarray(b, dtype=np.float64)
    flat = b.reshape(-1)
    piece = table()["pieces"][f"e_{end}"]
    inside = flat <= piece["B"]
    if inside.all():
        return _piecewise(flat, piece).reshape(b.shape)
    out = np.empty_like(flat)
    out[inside] = _piecewise(flat[inside], piece)
    out[~inside] = _tail_e(flat[~inside], end)
    return out.reshape(b.shape)


def duration(b, end="force"):
    """tau_c(b) from the shipped approximant (b: float64 array >= 0, already checked).

    Beyond the fitted range: the force end's large-b series; the geometric end's
    diffrax solve (a failed solve raises :class:`~collide.errors.SolverError`).
    """
    b = np.asarray(b, dtype=np.float64)
    flat = b.reshape(-1)
    piece = table()["pieces"][f"duration_{end}"]
    inside = flat <= piece["B"]
    if inside.all():
        return _piecewise(flat, piece).reshape(b.shape)
    out = np.empty_like(flat)
    out[inside] = _piecewise(flat[inside], piece)
    tail = _tail_duration_force if end == "force" else _tail_duration_geometric
    out[~inside] = tail(flat[~inside])
    return out.reshape(b.shape)


# --- jax.numpy back end ---------------------------------------------------------------
def _log_piece_jnp(b, piece):
    import jax.numpy as jnp

    coef = jnp.asarray(piece["array"])
    M, c = piece["M"], piece["c"]
    s = jnp.sqrt(b)
    u = s / (s + c) * (M / piece["W"])
    k = jnp.clip(jnp.floor(u), 0, M - 1)
    t = 2.0 * (u - k) - 1.0
    ck = coef[k.astype(jnp.int32)]
    r = ck[..., -1]
    for j in range(coef.shape[1] - 2, -1, -1):
        r = r * t + ck[..., j]
    return r


def _log_tail_jnp(b, quantity, end):
    import jax.numpy as jnp

    if quantity == "e":
        return jnp.log(_tail_e(b, end, jnp))
    tail = _tail_duration_force if end == "force" else _tail_duration_geometric
    return jnp.log(tail(b, jnp))


def _log_value_jnp(b, quantity, end):
    """log q(b) (elementwise, jnp), the fit inside [0, B] and the tail beyond."""
    import jax.numpy as jnp

    piece = table()["pieces"][f"{quantity}_{end}"]
    B = piece["B"]
    inside = b <= B
    b_in = jnp.where(inside, b, B)  # both branches stay finite (no NaN in a tangent)
    b_out = jnp.where(inside, 2.0 * B, b)
    return jnp.where(inside, _log_piece_jnp(b_in, piece), _log_tail_jnp(b_out, quantity, end))


def _dlog_small_jnp(b, series):
    """d log q / db from the series log q = sum a_k z^k, z = sqrt(b)/s (a_1 = 0)."""
    import jax.numpy as jnp

    a, s_max = series["array"], series["s_max"]
    z = jnp.sqrt(b) / s_max
    r = jnp.zeros_like(b)
    for k in range(a.size - 1, 1, -1):
        r = r * z + k * a[k]
    return r / (2.0 * s_max**2)


def _dlog_jnp(b, quantity, end):
    """d log q / db (elementwise): the series below s_max^2, else the fit's derivative."""
    import jax
    import jax.numpy as jnp

    series = table()["small"][f"{quantity}_{end}"]
    b_small = series["s_max"] ** 2
    small = b < b_small
    b_s = jnp.where(small, b, b_small)
    b_l = jnp.where(small, b_small, b)
    _, d_large = jax.jvp(lambda x: _log_value_jnp(x, quantity, end), (b_l,),
                         (jnp.ones_like(b_l),))
    return jnp.where(small, _dlog_small_jnp(b_s, series), d_large)


@lru_cache(maxsize=None)
def _jax_function(quantity, end):
    import jax
    import jax.numpy as jnp

    @jax.custom_jvp
    def q(b):
        return jnp.exp(_log_value_jnp(b, quantity, end))

    @q.defjvp
    def q_jvp(primals, tangents):
        (b,), (db,) = primals, tangents
        value = q(b)
        return value, value * _dlog_jnp(b, quantity, end) * db

    # jitted (inlined under an outer jit): eager calls compile once, not per primitive
    return jax.jit(q)


def restitution_jax(b, end="force"):
    """e(b) in jax.numpy (b: float64 jax array >= 0; jit/vmap/grad-able)."""
    return _jax_function("e", end)(b)


def duration_jax(b, end="force"):
    """tau_c(b) in jax.numpy (b: float64 jax array >= 0; jit/vmap/grad-able)."""
    return _jax_function("duration", end)(b)
