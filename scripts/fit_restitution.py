"""Generate the fast evaluator's coefficients from the high-precision reference.

    python scripts/fit_restitution.py            # about 3-5 minutes
    python scripts/fit_restitution.py --quick    # coarse, for a smoke test

Writes ``collide/data/restitution_fast.json`` (piecewise-polynomial coefficients
of log e and log tau_c, and the large-b tails; see :mod:`collide.fast`) and
``collide/data/restitution_reference.json`` (reference values at the check points,
which the fit does not use, and on the grid b in {0, 1e-8 ... 1e3}).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mpmath
import numpy as np
from numpy.polynomial import chebyshev as cheb

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from collide.reference import reference  # noqa: E402

DATA = ROOT / "collide" / "data"
DIGITS = 30
#: (piece name, end, quantity, B, c, M, deg)
PIECES = [
    ("e_force", "force", "e", 1e3, 4.0, 32, 12),
    ("duration_force", "force", "duration", 1e3, 4.0, 32, 12),
    ("e_geometric", "geometric", "e", 8.0, 1.0, 32, 12),
    ("duration_geometric", "geometric", "duration", 100.0, 4.0, 32, 12),
]
#: where the reference is tabulated for the tests (the issue's grid)
GRID = [0.0] + [float(f"{m}e{k}") for k in range(-8, 3) for m in (1, 3)] + [1e3]
CHECK_T = (-0.83, -0.31, 0.22, 0.67)  # local points of each interval, none a node


def b_of_u(u, B, c):
    W = np.sqrt(B) / (np.sqrt(B) + c)
    w = u * W
    return (c * w / (1.0 - w)) ** 2


def nodes(B, c, M, deg):
    t = np.cos(np.pi * (np.arange(deg + 1) + 0.5) / (deg + 1))[::-1]
    return [b_of_u((k + (t + 1) / 2) / M, B, c) for k in range(M)], t


def checks(B, c, M):
    t = np.array(CHECK_T)
    return np.concatenate([b_of_u((k + (t + 1) / 2) / M, B, c) for k in range(M)])


class Cache:
    """Reference results by (b, end), computed once."""

    def __init__(self):
        self.store = {}

    def get(self, b, end):
        key = (float(b), end)
        if key not in self.store:
            r = reference(float(b), digits=DIGITS, geometric=(end == "geometric"))
            self.store[key] = r
        return self.store[key]


def value(r, end, quantity):
    return r.e(end) if quantity == "e" else r.duration(end)


def fit_piece(cache, name, end, quantity, B, c, M, deg):
    grid, t = nodes(B, c, M, deg)
    coef = []
    for bs in grid:
        logs = [float(mpmath.log(value(cache.get(b, end), end, quantity))) for b in bs]
        ch = cheb.chebfit(t, logs, deg)
        coef.append(cheb.cheb2poly(ch).tolist())
    return {"end": end, "quantity": quantity, "B": B, "c": c, "M": M, "coef": coef}


def fit_force_tail(cache):
    """e b^(5/3) = K + eps (a1 ln b + a0) + eps^2 (b2 ln^2 b + b1 ln b + b0), eps = b^(-5/3)."""
    bs = 10.0 ** np.arange(3.0, 8.01, 0.25)
    with mpmath.workdps(DIGITS):
        rows, rhs = [], []
        for b in bs:
            r = cache.get(b, "force")
            bm = mpmath.mpf(b)
            eps, lb = bm ** (-mpmath.mpf(5) / 3), mpmath.log(bm)
            rows.append([1, eps * lb, eps, eps**2 * lb**2, eps**2 * lb, eps**2])
            rhs.append(r.e_force / eps)
        A, y = mpmath.matrix(rows), mpmath.matrix(rhs)
        sol = mpmath.lu_solve(A.T * A, A.T * y)
        K, a1, a0, b2, b1, b0 = (float(s) for s in sol)
        resid = max(abs(float((A * sol)[i] - y[i]) / float(y[i])) for i in range(len(bs)))
    return {"K": K, "a1": a1, "a0": a0, "b2": b2, "b1": b1, "b0": b0,
            "max_relative_residual_1e3_1e8": resid}


#: small-b series: log q = sum_k a_k z^k, z = sqrt(b) / SMALL_S (a_1 = 0), on b <= SMALL_S^2
SMALL_S, SMALL_DEG, SMALL_N = 0.05, 14, 40


def fit_small(cache_digits=40):
    """log e and log tau_c near b = 0 as power series in z = sqrt(b)/SMALL_S (a_1 = 0).

    The piecewise fit in w(b) is accurate in value but its derivative d/db =
    (dw/db) d/dw carries 1/sqrt(b): the series gives de/db and dtau_c/db to
    full accuracy down to b = 0 (where d log e/db = -c1). Fitted by least squares
    at 40 digits on Chebyshev points; no z^1 term (the expansions start
    1 + O(b), Schwager & Pöschel 2008).
    """
    with mpmath.workdps(60):
        ss = mpmath.mpf(SMALL_S)
        zs = [(1 - mpmath.cos(mpmath.pi * (k + mpmath.mpf(1) / 2) / SMALL_N)) / 2
              for k in range(SMALL_N)]
        refs = []
        for z in zs:
            b = float((z * ss) ** 2)
            refs.append((mpmath.sqrt(mpmath.mpf(b)) / ss, reference(b, digits=cache_digits)))
        out = {}
        for end in ("force", "geometric"):
            for quantity in ("e", "duration"):
                powers = [k for k in range(SMALL_DEG + 1) if k != 1]
                A = mpmath.matrix([[z**k for k in powers] for z, _ in refs])
                y = mpmath.matrix([mpmath.log(value(r, end, quantity)) for _, r in refs])
                Q, R = mpmath.qr(A)
                sol = mpmath.lu_solve(R[:A.cols, :A.cols], (Q.T * y)[:A.cols])
                resid = max(abs((A * sol)[i] - y[i]) for i in range(A.rows))
                coef = [0.0] * (SMALL_DEG + 1)
                for k, c in zip(powers, sol):
                    coef[k] = float(c)
                out[f"{quantity}_{end}"] = {"s_max": SMALL_S, "coef": coef,
                                            "max_residual_log": float(resid)}
    return out


#: force-end duration for large b: tau b^(2/3) = alpha ln b + sum_j eps^j P_j(ln b)
TAU_TAIL_J = 3


def tau_tail_alpha():
    """alpha = 10 / (3 lambda), lambda = (3/2)^(1/3) (see :mod:`collide.fast`)."""
    return 10 / (3 * mpmath.cbrt(mpmath.mpf(3) / 2))


def _tau_tail_basis(b):
    bm = mpmath.mpf(b)
    eps, lb = bm ** (-mpmath.mpf(5) / 3), mpmath.log(bm)
    row = [mpmath.mpf(1)]
    for j in range(1, TAU_TAIL_J + 1):
        row += [eps**j * lb**k for k in range(j + 2)]
    return row


def fit_force_duration_tail(cache):
    """tau_c b^(2/3) - alpha ln b = beta + sum_{j<=3} b^(-5j/3) sum_{k<=j+1} c_jk ln^k b.

    Relative fit on b in [10^2.5, 1e8]; the residual at points between the fit
    points is reported (not used in the fit).
    """
    fit_b = 10.0 ** np.arange(2.5, 8.01, 0.125)
    check_b = 10.0 ** (np.arange(2.5, 8.0, 0.25) + 0.0625)
    with mpmath.workdps(100):
        alpha = tau_tail_alpha()

        def scaled(b):
            return cache.get(b, "force").duration_force * mpmath.mpf(b) ** (mpmath.mpf(2) / 3)

        T = {b: scaled(b) for b in list(fit_b) + list(check_b)}
        A = mpmath.matrix([[x / T[b] for x in _tau_tail_basis(b)] for b in fit_b])
        y = mpmath.matrix([1 - alpha * mpmath.log(b) / T[b] for b in fit_b])
        Q, R = mpmath.qr(A)
        sol = mpmath.lu_solve(R[:A.cols, :A.cols], (Q.T * y)[:A.cols])

        def model(b):
            return alpha * mpmath.log(b) + sum(c * x for c, x in zip(sol, _tau_tail_basis(b)))

        resid = max(abs(model(b) / T[b] - 1) for b in check_b)
    coef = [float(c) for c in sol]
    return {"alpha": float(alpha), "beta": coef[0], "coef": coef[1:], "J": TAU_TAIL_J,
            "max_relative_check_error_316_1e8": float(resid)}


#: creep after the force end (geometric end, large b): T(Y) = (8/5) ln Y + D + sum d_k Y^-k
CREEP_K = 4


def fit_creep():
    """T(Y) of :func:`collide.reference.creep` as (8/5) ln Y + D + sum_{k<=4} d_k Y^-k.

    Fitted at 30 digits on Y in [300, 3e4] (every other point; the others check it).
    Used for b > 100, where Y_f(b) > 2400. The fit gives d_1 = 2, d_2 = 15/8,
    d_3 = 75/16 to 1e-9 (not imposed).
    """
    from collide.reference import creep

    Ys = np.geomspace(300.0, 3e4, 13)
    with mpmath.workdps(60):
        data = {float(Y): creep(float(Y), digits=DIGITS) for Y in Ys}
        fit, chk = Ys[::2], Ys[1::2]

        def basis(Y):
            Ym = mpmath.mpf(Y)
            return [mpmath.mpf(1)] + [Ym ** -k for k in range(1, CREEP_K + 1)]

        A = mpmath.matrix([basis(Y) for Y in fit])
        y = mpmath.matrix([data[Y][0] - mpmath.mpf(8) / 5 * mpmath.log(Y) for Y in fit])
        Q, R = mpmath.qr(A)
        sol = mpmath.lu_solve(R[:A.cols, :A.cols], (Q.T * y)[:A.cols])
        err = max(abs((mpmath.mpf(8) / 5 * mpmath.log(Y) + sum(c * x for c, x in
                                                              zip(sol, basis(Y))))
                      / data[Y][0] - 1) for Y in chk)
        k_g = max(abs(data[Y][1] / data[Ys[-1]][1] - 1) for Y in Ys)
    return {"log_coefficient": 1.6, "D": float(sol[0]), "coef": [float(c) for c in sol[1:]],
            "Y_range_fit": [float(Ys[0]), float(Ys[-1])],
            "max_relative_check_error": float(err),
            "exit_speed_relative_spread": float(k_g)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarse pieces, no file written")
    parser.add_argument("--keep-pieces", action="store_true",
                        help="reuse the shipped piecewise coefficients; refit series and tails")
    args = parser.parse_args(argv)
    pieces = [(n, e, q, B, c, 8 if args.quick else M, 8 if args.quick else d)
              for n, e, q, B, c, M, d in PIECES]
    t0 = time.time()
    cache = Cache()
    out = {"generated_by": "scripts/fit_restitution.py", "reference_digits": DIGITS,
           "pieces": {}, "tails": {}, "max_check_error": {}}
    if args.keep_pieces:
        out["pieces"] = json.loads((DATA / "restitution_fast.json").read_text())["pieces"]
    else:
        for spec in pieces:
            out["pieces"][spec[0]] = fit_piece(cache, *spec)
            print(f"{spec[0]}: fitted ({time.time() - t0:.0f} s)", flush=True)
    out["small"] = fit_small()
    print("small-b series:", {k: v["max_residual_log"] for k, v in out["small"].items()},
          flush=True)
    out["tails"]["force"] = fit_force_tail(cache)
    out["tails"]["force"]["duration"] = fit_force_duration_tail(cache)
    out["tails"]["geometric_creep"] = fit_creep()
    print("creep:", out["tails"]["geometric_creep"], flush=True)
    kg = cache.get(100.0, "geometric").e_geometric * mpmath.mpf(100) ** 5
    kg2 = cache.get(30.0, "geometric").e_geometric * mpmath.mpf(30) ** 5
    out["tails"]["geometric"] = {"K": float(kg), "relative_change_30_100": float(kg2 / kg - 1)}
    print("tails:", out["tails"], flush=True)

    # check points, not used in the fit
    if not args.quick:
        DATA.mkdir(exist_ok=True)
        (DATA / "restitution_fast.json").write_text(json.dumps(out, indent=1))
    from collide import fast

    fast.DATA_PATH = DATA / "restitution_fast.json"
    fast.table.cache_clear()
    check_rows = []
    for name, end, quantity, B, c, M, _ in pieces:
        bs = checks(B, c, M)
        ref = np.array([float(value(cache.get(b, end), end, quantity)) for b in bs])
        if args.quick:
            continue
        got = (fast.restitution if quantity == "e" else fast.duration)(bs, end)
        err = np.abs(got - ref) if quantity == "e" else np.abs(got / ref - 1)
        out["max_check_error"][name] = float(err.max())
        print(f"{name}: max {'abs' if quantity == 'e' else 'rel'} error at "
              f"{bs.size} check points {err.max():.2e} (b = {bs[err.argmax()]:.4g})", flush=True)
        check_rows += [[float(b), end, quantity, mpmath.nstr(value(cache.get(b, end), end,
                                                                   quantity), 25)] for b in bs]
    grid_rows = []
    for b in GRID:
        r = cache.get(b, "geometric")
        grid_rows.append({"b": b, "e_force": mpmath.nstr(r.e_force, 25),
                          "e_geometric": mpmath.nstr(r.e_geometric, 25),
                          "duration_force": mpmath.nstr(r.duration_force, 25),
                          "duration_geometric": mpmath.nstr(r.duration_geometric, 25),
                          "max_compression": mpmath.nstr(r.max_compression, 25)})
        print(f"grid b = {b:g} done ({time.time() - t0:.0f} s)", flush=True)
    if not args.quick:
        (DATA / "restitution_fast.json").write_text(json.dumps(out, indent=1))
        (DATA / "restitution_reference.json").write_text(json.dumps(
            {"generated_by": "scripts/fit_restitution.py", "digits": DIGITS,
             "grid": grid_rows,
             "checks": {"columns": ["b", "end", "quantity", "value"], "rows": check_rows}},
            indent=0))
    print(f"done in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
