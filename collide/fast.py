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
  (5/4) b^(-5/3) X^(3/2) = 0, and the force ends (at the inflection of the
  return) when X' = -(5/4) b^(-5/3) X;
* ``end="geometric"``: e = K_g b^(-5): for large b the return creeps along the
  force-free manifold b v + (5/4) x = 0, which forgets the start; in the scaled
  variables y = Y/b^2, v = V/b^5, sigma = b^3 S (eq. 6 without b, V(0) = b^5)
  the exit speed is universal, V_end = K_g. The approach is faster than
  exponential (|e b^5/K_g - 1| < 1e-13 for b > 7).

The coefficients live in ``collide/data/restitution_fast.json``, generated from
:mod:`collide.reference` by ``scripts/fit_restitution.py``; max |e - e_ref| is
below 1e-12 on b in [0, 1e3] (checked at points not used in the fit).
Durations beyond their fitted range fall back to the diffrax solve.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["restitution", "duration", "table", "DATA_PATH"]

DATA_PATH = Path(__file__).with_name("data") / "restitution_fast.json"
_CHUNK = 1 << 14


@lru_cache(maxsize=None)
def table():
    """The shipped coefficients (dict), read once."""
    with open(DATA_PATH) as fh:
        raw = json.load(fh)
    for piece in raw["pieces"].values():
        coefT = np.array(piece["coef"], dtype=np.float64).T  # (deg + 1, M)
        piece["rows"] = [np.ascontiguousarray(row) for row in coefT]
        piece["W"] = np.sqrt(piece["B"]) / (np.sqrt(piece["B"]) + piece["c"])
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


def _tail_e(b, end):
    tail = table()["tails"][end]
    if end == "geometric":
        return tail["K"] * b ** -5.0
    lb, eps = np.log(b), b ** (-5.0 / 3.0)
    poly = tail["K"] + eps * (tail["a1"] * lb + tail["a0"]) \
        + eps**2 * (tail["b2"] * lb**2 + tail["b1"] * lb + tail["b0"])
    return eps * poly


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
    """tau_c(b) from the shipped approximant; beyond its range, the diffrax solve."""
    b = np.asarray(b, dtype=np.float64)
    flat = b.reshape(-1)
    piece = table()["pieces"][f"duration_{end}"]
    inside = flat <= piece["B"]
    out = np.empty_like(flat)
    out[inside] = _piecewise(flat[inside], piece)
    if not inside.all():
        from . import ode

        out[~inside] = ode.solve(flat[~inside], end)["duration"]
    return out.reshape(b.shape)
