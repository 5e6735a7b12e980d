"""Work-precision diagram of the restitution evaluators: time per e(b) against its error.

Runs ``benchmarks/work_precision.py`` (its functions: diffrax solvers single and
batched over tolerances, scipy ``solve_ivp`` loops, the fast evaluator and the
published closed forms, against the mpmath reference grid) at a size set here:
``--quick`` one diffrax and one scipy solver at three tolerances; the default the
benchmark's own quick set; ``--full`` its full set. ``--quick`` (and any failure of
the benchmark) makes a smaller measurement here with the same ingredients: the mpmath reference
(:func:`collide.reference.reference`) on a grid of b, and each evaluator of e(b):
the shipped fast approximant and the diffrax ODE solve (:func:`collide.restitution`),
the Padé approximants [1/4], [3/6] of Müller & Pöschel (2011) and the series of
Ramírez et al. (1999). Errors are the largest |e - e_ref| over the grid, against
the end criterion each evaluator targets. Writes ``work_precision.{json,csv,png,pdf}``.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402

BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "work_precision.py"


def _benchmark_module():
    if not BENCHMARK.is_file():
        return None
    spec = importlib.util.spec_from_file_location("benchmarks_work_precision", BENCHMARK)
    mod = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(mod)
    except Exception as exc:  # a broken benchmark must not stop the reproduction
        print(f"work_precision: benchmarks/work_precision.py failed to import ({exc}); "
              "measuring here")
        return None
    need = ("reference_sample", "bench_diffrax", "bench_scipy", "bench_closed_forms", "plot")
    return mod if all(hasattr(mod, n) for n in need) else None


#: (diffrax solvers, scipy methods, tolerances, batch size, closed-form sample, scipy cap [s])
BENCH_SIZES = {
    "quick": (["Tsit5"], ["DOP853"], [1e-5, 1e-9, 1e-13], 200, 10**5, 3),
    "default": (["Tsit5", "Dopri8"], ["DOP853", "LSODA"], [1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13],
                10**3, 10**6, 10),
    "full": (["Tsit5", "Dopri5", "Dopri8", "Kvaerno5"], ["RK45", "DOP853", "LSODA", "Radau"],
             [1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13], 10**4, 10**7, 40),
}


def run_benchmark(mod, size):
    """The benchmark's measurement at ``size`` (its result dict, as its main() builds it)."""
    solvers, methods, tols, n_batch, n_closed, cap = BENCH_SIZES[size]
    b_ref, e_ref = mod.reference_sample()
    b_batch = np.logspace(-8, 3, n_batch)
    from collide import fast

    e_batch = fast.restitution(b_batch, mod.END)
    res = {"end": mod.END, "tolerances": tols, "n_batch": n_batch, "n_single": int(b_ref.size),
           "diffrax": {}, "scipy": {}, "size": size}
    for sv in solvers:
        res["diffrax"][sv] = mod.bench_diffrax(sv, tols, b_ref, e_ref, b_batch, e_batch,
                                               1 if size == "quick" else 3)
    for m in methods:
        res["scipy"][m] = mod.bench_scipy(m, tols, b_ref, e_ref, cap)
    res["closed_forms"] = mod.bench_closed_forms(b_ref, e_ref, n_closed)
    # one row per method for the table: its most accurate point
    methods_out = {}
    for sv, r in res["diffrax"].items():
        best = min(r["rows"], key=lambda x: x["err_batch"])
        methods_out[f"diffrax {sv} (batch)"] = {"seconds_per_eval": best["time_batch"],
                                               "max_abs_error": best["err_batch"],
                                               "end": mod.END}
        best = min(r["rows"], key=lambda x: x["err_single"])
        methods_out[f"diffrax {sv} (single)"] = {"seconds_per_eval": best["time_single"],
                                                "max_abs_error": best["err_single"],
                                                "end": mod.END}
    for m, r in res["scipy"].items():
        best = min(r["rows"], key=lambda x: x["err"])
        methods_out[f"scipy {m}"] = {"seconds_per_eval": best["time"],
                                     "max_abs_error": best["err"], "end": mod.END}
    for name, r in res["closed_forms"].items():
        methods_out[name] = {"seconds_per_eval": r["time"], "max_abs_error": r["err"],
                             "end": r.get("compared_with", "both")}
    res["methods"] = methods_out
    res["source"] = "benchmarks/work_precision.py"
    return res


def _timed(fn, b, repeat):
    fn(b)  # warm-up (compilation)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(b)
        best = min(best, time.perf_counter() - t0)
    return np.asarray(out, dtype=np.float64), best / np.size(b)


def measure(quick=False) -> dict:
    """Time and error of each evaluator on a grid of b in [1e-3, 1e2]."""
    from collide import collision as col
    from collide.reference import reference

    n = 8 if quick else 25
    b = np.logspace(-3, 2, n)
    refs = [reference(float(x), digits=25, geometric=bool(x <= 30.0)) for x in b]
    ref = {"force": np.array([float(r.e_force) for r in refs]),
           "geometric": np.array([np.nan if r.e_geometric is None else float(r.e_geometric)
                                  for r in refs])}
    methods = {
        "fast (force end)": (lambda x: col.restitution(x, method="fast"), "force", 20),
        "fast (geometric end)": (lambda x: col.restitution(x, end="geometric", method="fast"),
                                 "geometric", 20),
        "ODE, diffrax (force end)": (lambda x: col.restitution(x, method="ode"), "force", 2),
        "Padé [1/4]": (lambda x: col.pade_restitution(x, "1/4"), "force", 20),
        "Padé [3/6]": (lambda x: col.pade_restitution(x, "3/6"), "force", 20),
        "Ramírez series, 2nd order": (lambda x: col.ramirez_series(x, 2), "geometric", 20),
    }
    out = {}
    for name, (fn, end, repeat) in methods.items():
        e, sec = _timed(fn, b, 1 if quick and "ODE" in name else repeat)
        err = np.abs(e - ref[end])
        out[name] = {"end": end, "seconds_per_eval": sec,
                     "max_abs_error": float(np.nanmax(err)),
                     "max_abs_error_b_le_0.1": float(np.nanmax(err[b <= 0.1])),
                     "errors": err}
    return {"b": b, "reference": ref, "methods": out, "source": "paper_figures/work_precision.py"}


def main(out_dir=None, quick=False, full=False) -> dict:
    """Run the benchmark at a size (or measure here) and draw the diagram."""
    out = _common.out_dir(out_dir)
    size = "quick" if quick else ("full" if full else "default")
    # the quick size (a CI test) measures here: the benchmark's compile times alone exceed it
    mod = None if quick else _benchmark_module()
    d = None
    if mod is not None:
        try:
            d = run_benchmark(mod, size)
        except Exception as exc:  # the benchmark broke: say so, measure here
            print(f"work_precision: benchmarks/work_precision.py failed ({type(exc).__name__}: "
                  f"{str(exc).splitlines()[0][:200]}); measuring here")
            mod = None
    if d is None:
        d = measure(quick)
    rows = [[name, m.get("end", ""), m["seconds_per_eval"], m["max_abs_error"]]
            for name, m in d["methods"].items()]
    params = {"size": size, "source": d["source"],
              "benchmark_size": BENCH_SIZES[size] if mod is not None else None}
    _common.save_json(out, "work_precision", d, params)
    _common.save_csv(out, "work_precision", ["method", "end", "seconds_per_eval",
                                             "max_abs_error"], rows, params)
    for r in rows:
        print(f"{r[0]:<28} {r[2] * 1e6:10.2f} us/eval   max |error| {r[3]:.2e}")

    if mod is not None:  # the benchmark's own diagram
        for ext in ("png", "pdf"):
            mod.plot(d, out / f"work_precision.{ext}")
        _common.pyplot().close("all")
        return d
    plt = _common.pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for name, m in d["methods"].items():
        ax.loglog(max(m["max_abs_error"], 1e-17), m["seconds_per_eval"], "o", ms=6, label=name)
    ax.set_xlabel("max |e − e_ref| over b ∈ [1e-3, 1e2]")
    ax.set_ylabel("seconds per evaluation of e(b)")
    ax.set_title("work-precision of the restitution evaluators", fontsize=9)
    ax.legend(fontsize=7)
    _common.save_figure(fig, out, "work_precision")
    return d


def _extra(p):
    p.add_argument("--full", action="store_true", help="the benchmark's full set")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
