"""Work-precision diagram for e(b): diffrax, scipy, the fast evaluator, published series.

    python benchmarks/work_precision.py            # a few minutes
    python benchmarks/work_precision.py --quick    # smoke run, ~1 minute

For tolerances rtol = atol = 1e-3 ... 1e-13 (force end, the default):

* diffrax Tsit5, Dopri5, Dopri8, Kvaerno5: a single value (jitted scalar solve, looped
  over the sample b) and a vmapped batch of 10^4 values of b;
* scipy ``solve_ivp`` RK45, DOP853, LSODA, Radau in a Python loop, on the same
  regularised system (x = y^2, dtau = 2y dsigma) with a terminal event;

time per restitution value against the max error versus the reference (the
mpmath values of collide/data/restitution_reference.json for single values and
scipy; for the batch the fast evaluator, itself within 1e-15 of the reference).
Compile time is reported apart. Also timed: the fast evaluator and the published
series (Ramírez et al. 1999, Müller & Pöschel 2011 Padé) at their errors.

Writes benchmarks/out/work_precision.json and benchmarks/out/work_precision.png.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import collide  # noqa: E402,F401  (float64)
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from collide import fast, ode  # noqa: E402
from collide.collision import pade_restitution, ramirez_series  # noqa: E402

OUT = ROOT / "benchmarks" / "out"
END = "force"


def reference_sample():
    with open(fast.DATA_PATH.with_name("restitution_reference.json")) as fh:
        grid = json.load(fh)["grid"]
    b = np.array([r["b"] for r in grid if 0 < r["b"] <= 1e3])
    e = np.array([float(r[f"e_{END}"]) for r in grid if 0 < r["b"] <= 1e3])
    return b, e


def _maxerr(e, ref):
    err = np.abs(np.asarray(e) - ref)
    return float("inf") if not np.all(np.isfinite(err)) else float(err.max())


def timed(fn, repeat=3):
    """Best of ``repeat`` runs (one run when a run takes over half a second)."""
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t)
        if best > 0.5:
            break
    return best


def bench_diffrax(solver, tols, b_ref, e_ref, b_batch, e_batch, repeat, budget=120.0):
    rows = []
    t_start = time.perf_counter()
    # the force end needs < 2000 steps at rtol 1e-13; a capped failure is counted as such
    single = ode.tolerance_solver(END, solver, batched=False, max_steps=1 << 13)
    batch = ode.tolerance_solver(END, solver, batched=True, max_steps=1 << 13)
    bj = [jnp.asarray(b) for b in b_ref]
    bb = jnp.asarray(b_batch)
    tol0 = jnp.asarray(tols[0])
    t = time.perf_counter()
    jax.block_until_ready(single(bj[0], tol0, tol0))
    compile_single = time.perf_counter() - t
    t = time.perf_counter()
    jax.block_until_ready(batch(bb, tol0, tol0))
    compile_batch = time.perf_counter() - t
    for tol in tols:
        r = jnp.asarray(tol)
        outs = [single(b, r, r) for b in bj]
        e = np.array([float(o["e"]) if bool(o["ok"]) else np.nan for o in outs])
        t_single = timed(lambda: [single(b, r, r)["e"] for b in bj], repeat) / len(bj)
        t = time.perf_counter()
        out = jax.block_until_ready(batch(bb, r, r))
        t_batch = time.perf_counter() - t
        if t_batch < 0.5:
            t_batch = min(t_batch, timed(lambda: batch(bb, r, r)["e"], repeat - 1 or 1))
        t_batch /= bb.size
        eb = np.asarray(out["e"])
        ok = np.asarray(out["ok"])
        eb = np.where(ok, eb, np.nan)  # a missed event counts as an infinite error
        rows.append({"tol": tol, "err_single": _maxerr(e, e_ref),
                     "time_single": t_single, "err_batch": _maxerr(eb, e_batch),
                     "time_batch": t_batch, "ok": bool(np.all(out["ok"]))})
        print(f"  diffrax {solver:8s} tol {tol:.0e}: single {rows[-1]['err_single']:.1e} "
              f"{t_single * 1e6:9.1f} us | batch {rows[-1]['err_batch']:.1e} "
              f"{t_batch * 1e6:8.2f} us", flush=True)
        if time.perf_counter() - t_start > budget:
            print(f"  diffrax {solver}: time budget of {budget:.0f} s spent after tol {tol:.0e}",
                  flush=True)
            break
    return {"compile_single_s": compile_single - rows[0]["time_single"],
            "compile_batch_s": compile_batch - rows[0]["time_batch"] * bb.size, "rows": rows}


def _scipy_one(b, method, tol):
    def rhs(s, u):
        y, v = u[0], u[1]
        return [v, -2 * y * y * (b * v + 1.25 * y * y)]

    def vmax(s, u):
        return u[1]

    vmax.terminal, vmax.direction = True, -1
    s1 = solve_ivp(rhs, (0, 10.0), [0.0, 1.0], method=method, rtol=tol, atol=tol, events=vmax)
    if not s1.t_events[0].size:  # sigma at v = 0 is <= 1.26: a missed event is a failure
        return np.nan
    u = s1.y_events[0][0]

    def force(s, u):
        y, v = u[0], u[1]
        return (b * v + 1.25 * y * abs(y)) / (1 + b)

    force.terminal, force.direction = True, -1
    # sigma_end <= 2.51 for the force end (see collide/ode.py): a missed event is a failure
    s2 = solve_ivp(rhs, (s1.t_events[0][0], 10.0), u, method=method, rtol=tol, atol=tol,
                   events=force)
    if not s2.t_events[0].size:
        return np.nan
    y, v = s2.y_events[0][0]
    return -v


def bench_scipy(method, tols, b_ref, e_ref, max_seconds):
    rows = []
    for tol in tols:
        t = time.perf_counter()
        e = np.array([_scipy_one(b, method, tol) for b in b_ref])
        dt = (time.perf_counter() - t) / len(b_ref)
        rows.append({"tol": tol, "err": _maxerr(e, e_ref), "time": dt})
        print(f"  scipy {method:6s} tol {tol:.0e}: {rows[-1]['err']:.1e} {dt * 1e6:10.1f} us",
              flush=True)
        if dt * len(b_ref) > max_seconds:
            break
    return {"rows": rows}


def bench_closed_forms(b_ref, e_ref, n):
    rng = np.random.default_rng(0)
    b = rng.uniform(0, 1e3, n)
    out = {}
    fast.restitution(b[:10], END)  # load the table
    t = timed(lambda: fast.restitution(b, END))
    checks = json.load(open(fast.DATA_PATH.with_name("restitution_reference.json")))["checks"]
    err = {}
    for end in ("force", "geometric"):
        pts = [(r[0], float(r[3])) for r in checks["rows"] if r[2] == "e" and r[1] == end]
        bs, es = np.array(pts).T
        err[end] = float(np.abs(fast.restitution(bs, end) - es).max())
    out["fast"] = {"time": t / n, "values_per_s": n / t, "err": max(err.values()),
                   "err_by_end": err, "n": n}
    small = b_ref <= 1.0
    for name, fn in [("pade_3/6", lambda x: pade_restitution(x, "3/6")),
                     ("pade_1/4", lambda x: pade_restitution(x, "1/4")),
                     ("ramirez_series", ramirez_series)]:
        t = timed(lambda: fn(b))
        ref = e_ref if name.startswith("pade") else np.array(
            [float(r["e_geometric"]) for r in json.load(open(
                fast.DATA_PATH.with_name("restitution_reference.json")))["grid"]
             if 0 < r["b"] <= 1e3])
        e = fn(b_ref)
        out[name] = {"time": t / n, "err": float(np.abs(e - ref).max()),
                     "err_b_le_1": float(np.abs(e - ref)[small].max()),
                     "compared_with": "force" if name.startswith("pade") else "geometric"}
    return out


def at_error(rows, err_key, time_key, target=1e-10):
    """Time per value at error ``target``, log-log interpolated (None if not reached)."""
    pts = sorted((r[err_key], r[time_key]) for r in rows if 0 < r[err_key] < np.inf)
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= target <= e1:
            w = (np.log(target) - np.log(e0)) / (np.log(e1) - np.log(e0))
            return float(np.exp(np.log(t0) + w * (np.log(t1) - np.log(t0))))
    reached = [t for e, t in pts if e <= target]
    return min(reached) if reached else None


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for name, res in result["diffrax"].items():
        rows = res["rows"]
        ax.loglog([r["err_single"] for r in rows], [r["time_single"] for r in rows], "o-",
                  label=f"diffrax {name} (single)")
        ax.loglog([r["err_batch"] for r in rows], [r["time_batch"] for r in rows], "s--",
                  label=f"diffrax {name} (batch {res.get('n_batch', 0):.0e})")
    for name, res in result["scipy"].items():
        rows = res["rows"]
        ax.loglog([r["err"] for r in rows], [r["time"] for r in rows], "^:",
                  label=f"scipy {name} (loop)")
    for name, res in result["closed_forms"].items():
        ax.loglog([max(res["err"], 1e-17)], [res["time"]], "*", ms=12, label=name)
    ax.axvline(1e-10, color="grey", lw=0.5)
    ax.set_xlabel("max |e - e_ref|")
    ax.set_ylabel("time per value [s]")
    ax.set_title(f"restitution e(b), end = {END}, b in [1e-8, 1e3]")
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    args = p.parse_args(argv)
    tols = [10.0**-k for k in range(3, 14)] if not args.quick else [1e-3, 1e-7, 1e-11, 1e-13]
    n_batch = 10**3 if args.quick else 10**4
    b_ref, e_ref = reference_sample()
    b_batch = np.logspace(-8, 3, n_batch)
    e_batch = fast.restitution(b_batch, END)
    solvers = ["Tsit5", "Dopri8"] if args.quick else ["Tsit5", "Dopri5", "Dopri8", "Kvaerno5"]
    methods = ["DOP853", "LSODA"] if args.quick else ["RK45", "DOP853", "LSODA", "Radau"]
    t0 = time.perf_counter()
    result = {"end": END, "tolerances": tols, "n_batch": n_batch, "n_single": int(b_ref.size),
              "b_single": b_ref.tolist(), "device": str(jax.devices()[0]),
              "diffrax": {}, "scipy": {}}
    for s in solvers:
        # the implicit Kvaerno5 is ~30x slower per value: a batch of 1e3 keeps the run short
        nb = n_batch if s != "Kvaerno5" else n_batch // 10
        result["diffrax"][s] = bench_diffrax(s, tols, b_ref, e_ref, b_batch[::n_batch // nb],
                                             e_batch[::n_batch // nb], 1 if args.quick else 3)
        result["diffrax"][s]["n_batch"] = nb
    for m in methods:
        result["scipy"][m] = bench_scipy(m, tols, b_ref, e_ref, 10 if args.quick else 40)
    result["closed_forms"] = bench_closed_forms(b_ref, e_ref, 10**6 if args.quick else 10**7)
    best_batch = {s: at_error(r["rows"], "err_batch", "time_batch")
                  for s, r in result["diffrax"].items()}
    best_single = {s: at_error(r["rows"], "err_single", "time_single")
                   for s, r in result["diffrax"].items()}
    best_scipy = {m: at_error(r["rows"], "err", "time") for m, r in result["scipy"].items()}
    db = min(v for v in best_batch.values() if v)
    sp = min(v for v in best_scipy.values() if v)
    result["at_1e-10"] = {"diffrax_batch": best_batch, "diffrax_single": best_single,
                          "scipy": best_scipy, "ratio_best_scipy_over_best_diffrax_batch": sp / db}
    result["wall_s"] = time.perf_counter() - t0
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "work_precision.json").write_text(json.dumps(result, indent=1))
    plot(result, OUT / "work_precision.png")
    cf = result["closed_forms"]
    print(f"at error 1e-10: best diffrax batch {db * 1e6:.2f} us/value, best scipy loop "
          f"{sp * 1e6:.1f} us/value: ratio {sp / db:.0f}x")
    print(f"fast evaluator: {cf['fast']['values_per_s']:.3g} values/s, max error "
          f"{cf['fast']['err']:.1e}; Padé 3/6 error {cf['pade_3/6']['err']:.1e}, "
          f"Ramírez series error (b <= 1) {cf['ramirez_series']['err_b_le_1']:.1e}")
    print(f"wrote {OUT / 'work_precision.json'} and .png ({result['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
