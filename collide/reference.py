"""High-precision reference for the collision of eq. (6): a Taylor-series integrator.

Independent of diffrax. It integrates the regularised form of eq. (6)
(:data:`collide.symbolic.regularised_rhs_exprs`; x = y^2, dtau = 2 y dsigma),

.. math::

    y' = v,\\qquad v' = -2y^2\\,(b v + \\tfrac54 y^2),\\qquad \\tau' = 2y,

whose right-hand side is a polynomial, so the solution is analytic in sigma at
the start (y = 0) and at the geometric end. The Taylor coefficients follow
from the exact recursion of the products S = y^2, P = S v, Q = S^2 (automatic
differentiation of polynomials); the series is evaluated in fixed-point
integer arithmetic with ``bits`` binary digits (Python integers, exact sums
of products, one rounding per coefficient). The step is chosen from the tail
of the series (the last three normalised coefficients below 2^-(bits-32)),
and the events are roots of the step polynomials, located with mpmath:

* v = 0: maximal compression y^2;
* b v + (5/4) y^2 = 0: the normal force y (b v + (5/4) y^2) falls to zero (``end="force"``;
  for b = 0 it coincides with the geometric end);
* y = 0: the geometric end.

One integration gives both ends (the force end comes first). With the default
``digits=40`` the results agree with ``digits=60`` to better than 1e-30
(``tests/test_reference.py``); float64 rounding of the outputs is the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import mpmath

from . import _validate as check

__all__ = ["ReferenceResult", "reference", "derivative", "creep", "ORDER"]

ORDER = 40  #: Taylor order per step


@dataclass(frozen=True)
class ReferenceResult:
    """Reference values for one b (mpmath numbers at the working precision)."""

    b: float
    e_force: mpmath.mpf
    e_geometric: mpmath.mpf | None
    duration_force: mpmath.mpf
    duration_geometric: mpmath.mpf | None
    max_compression: mpmath.mpf
    steps: int

    def e(self, end="force"):
        return self.e_force if end == "force" else self.e_geometric

    def duration(self, end="force"):
        return self.duration_force if end == "force" else self.duration_geometric


def _fixed(value, bits):
    return round(Fraction(value) * (1 << bits))


def _series(y0, v0, t0, b, h, n_order, bits):
    """Normalised Taylor coefficients Y_n = y_n h^n (and V, T) of one step, fixed point."""
    Y, V, T, S, Pv = [y0], [v0], [t0], [], []
    b2 = 2 * b
    for n in range(n_order):
        S.append(sum(Y[k] * Y[n - k] for k in range(n + 1)) >> bits)
        Pv.append(sum(S[k] * V[n - k] for k in range(n + 1)) >> bits)
        Qn = sum(S[k] * S[n - k] for k in range(n + 1)) >> bits
        dv = -((b2 * Pv[n]) >> bits) - (5 * Qn >> 1)
        Y.append(((h * V[n]) >> bits) // (n + 1))
        V.append(((h * dv) >> bits) // (n + 1))
        T.append(((h * 2 * Y[n]) >> bits) // (n + 1))
    return Y, V, T


def _poly(coeffs, bits):
    scale = mpmath.mpf(2) ** (-bits)
    return [c * scale for c in coeffs]


def _root(poly_fn, lo=0, hi=1):
    """Root of poly_fn in [lo, hi] (sign change), by bisection then Newton (mpmath)."""
    lo, hi = mpmath.mpf(lo), mpmath.mpf(hi)
    flo = poly_fn(lo)
    for _ in range(40):
        mid = (lo + hi) / 2
        fm = poly_fn(mid)
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return mpmath.findroot(poly_fn, (lo + hi) / 2, tol=mpmath.mpf(2) ** (-2 * mpmath.mp.prec // 2))


def reference(b, *, digits=40, geometric=True, order=ORDER, max_steps=10**6) -> ReferenceResult:
    """Integrate eq. (6) for one b to about ``digits`` significant digits.

    Parameters
    ----------
    b : float, str or Fraction
        Damping, >= 0 (a float is taken exactly).
    digits : int
        Working precision in decimal digits (fixed point: absolute precision of y, v).
    geometric : bool
        Continue to the geometric end after the force end (costly for b >~ 100:
        the creeping return is stiff).

    Returns
    -------
    ReferenceResult
    """
    bq = Fraction(b) if not isinstance(b, float) else Fraction(b)
    check.nonnegative("b", float(bq))
    # The force end is located by b v + (5/4) y^2 = 0, whose slope in sigma is only
    # (5/2) y v there: an absolute error dv moves tau_c by ~ b dv / v'. The fixed-point
    # precision is absolute, so large b needs more bits (4 digits per decade of b:
    # digits=30 vs 45 then agree to 1e-25 on tau_c at b = 1e8; without, 2.5e-12).
    extra = 4.0 * math.log10(float(bq)) if bq > 1 else 0.0
    bits = int((digits + extra) * 3.33) + 40
    tol = 1 << 40  # tail below 2^-(bits-40)
    one = 1 << bits
    B = _fixed(bq, bits)
    y, v, t = 0, one, 0
    h = one // 16
    s = mpmath.mpf(0)
    out = {}
    steps = 0
    with mpmath.workprec(bits + 20):
        five_quarters = mpmath.mpf(5) / 4
        bm = mpmath.mpf(bq.numerator) / bq.denominator
        while steps < max_steps:
            Y, V, T = _series(y, v, t, B, h, order, bits)
            tail = max(abs(c) for c in (Y[-3:] + V[-3:] + T[-3:]))
            if tail > tol:
                h = int(h * 0.8 * float(Fraction(tol, tail)) ** (1.0 / order))
                continue
            steps += 1
            y1, v1, t1 = sum(Y), sum(V), sum(T)
            py, pv, pt = (_poly(c, bits) for c in (Y, V, T))

            def ev(p, u):
                return mpmath.polyval(p[::-1], u)

            def force(u):
                return bm * ev(pv, u) + five_quarters * ev(py, u) ** 2

            hm = mpmath.mpf(h) / one
            if "max_compression" not in out and v1 <= 0 < v:
                u = _root(lambda u: ev(pv, u))
                out["max_compression"] = ev(py, u) ** 2
            u_geo = _root(lambda u: ev(py, u)) if y1 <= 0 else None
            # the force y (b v + 5/4 y^2) changes sign before y does; past y = 0 the
            # continuation has b v + 5/4 y^2 > 0 again, so look only up to u_geo
            u_end = 1 if u_geo is None else u_geo
            if "e_force" not in out and bq > 0 and force(u_end) <= 0:
                u = _root(force, 0, u_end)
                out["e_force"], out["duration_force"] = -ev(pv, u), ev(pt, u)
                if not geometric:
                    break
            if u_geo is not None:
                u = u_geo
                out["e_geometric"], out["duration_geometric"] = -ev(pv, u), ev(pt, u)
                if "e_force" not in out:  # b = 0: the force vanishes only at x = 0
                    out["e_force"], out["duration_force"] = out["e_geometric"], \
                        out["duration_geometric"]
                break
            y, v, t = y1, v1, t1
            s += hm
            h = int(h * min(2.0, 0.9 * float(Fraction(tol, max(tail, 1))) ** (1.0 / order)))
        else:
            raise RuntimeError(f"reference at b = {float(bq)!r} took more than {max_steps} steps")
    return ReferenceResult(b=float(bq), e_force=out["e_force"],
                           e_geometric=out.get("e_geometric"),
                           duration_force=out["duration_force"],
                           duration_geometric=out.get("duration_geometric"),
                           max_compression=out["max_compression"], steps=steps)


#: central-difference weights of order 8 for f'(b) (points b + k h, k = 1 .. 4)
_D8 = (mpmath.mpf(4) / 5, -mpmath.mpf(1) / 5, mpmath.mpf(4) / 105, -mpmath.mpf(1) / 280)


def derivative(b, quantity="e", end="force", *, digits=40, rel_step="1e-5"):
    """d q / db (q = e or the duration tau_c) at b > 0 from the reference: an 8th-order
    central difference with step h = rel_step * b, evaluated at ``digits`` digits.

    Truncation ~ (h/b)^8 relative (the nearest singularity of q(b) is b = 0) and
    rounding ~ 10^-digits / (h/b): 1e-40 and 1e-35 with the defaults, far below the
    float64 values it checks. Returns an mpmath number.
    """
    check.positive("b", float(b))
    with mpmath.workdps(digits + 10):
        bm = mpmath.mpf(b)
        h = bm * mpmath.mpf(rel_step)

        def q(x):
            r = reference(_exact(x), digits=digits,
                          geometric=(end == "geometric"))
            return r.e(end) if quantity == "e" else r.duration(end)

        total = mpmath.mpf(0)
        for k, w in enumerate(_D8, start=1):
            total += w * (q(bm + k * h) - q(bm - k * h))
        return total / h


def _exact(x):
    """An mpmath number as an exact Fraction (the reference's damping)."""
    m, e = mpmath.mpf(x).man_exp
    return Fraction(int(m)) * (Fraction(2) ** int(e))


def creep(Y, *, digits=30, order=ORDER, max_steps=10**6):
    """The geometric end's creep after the force end, in the universal variables.

    With y = Y/b^2, v = V/b^5, sigma = b^3 S, tau = b T, the regularised eq. (6) becomes
    the same system with b = 1. At the force end, V + (5/4) Y^2 = 0 (the force
    vanishes), so everything that follows depends on one number, Y_f = b^2 y_end
    (y_end^2 = x_end = (4/5) b e_force). This integrates the b = 1 system from
    (Y, -(5/4) Y^2) to Y = 0 and returns ``(T, V_end)``: tau_geometric = tau_force +
    b T(Y_f), e_geometric = -V_end(Y_f) / b^5. Y is a float or Fraction > 0.

    Cost: about Y steps (the creep is stiff: rate 2 Y^2 in S).
    """
    Yq = _exact(Y) if isinstance(Y, mpmath.mpf) else Fraction(Y)
    check.positive("Y", float(Yq))
    extra = 2.0 * math.log10(float(Yq)) if Yq > 1 else 0.0
    bits = int((digits + extra) * 3.33) + 40
    tol = 1 << 40
    one = 1 << bits
    y = _fixed(Yq, bits)
    v = -_fixed(Fraction(5, 4) * Yq * Yq, bits)
    t = 0
    h = max(one // (16 * (1 + int(Yq) ** 2)), 1)
    steps = 0
    with mpmath.workprec(bits + 20):
        while steps < max_steps:
            Ys, Vs, Ts = _series(y, v, t, one, h, order, bits)
            tail = max(abs(c) for c in (Ys[-3:] + Vs[-3:] + Ts[-3:]))
            if tail > tol:
                h = int(h * 0.8 * float(Fraction(tol, tail)) ** (1.0 / order))
                continue
            steps += 1
            y1 = sum(Ys)
            if y1 <= 0:
                py, pv, pt = (_poly(c, bits) for c in (Ys, Vs, Ts))
                u = _root(lambda u: mpmath.polyval(py[::-1], u))
                return mpmath.polyval(pt[::-1], u), mpmath.polyval(pv[::-1], u)
            y, v, t = y1, sum(Vs), sum(Ts)
            h = int(h * min(2.0, 0.9 * float(Fraction(tol, max(tail, 1))) ** (1.0 / order)))
    raise RuntimeError(f"creep at Y = {float(Yq)!r} took more than {max_steps} steps")
