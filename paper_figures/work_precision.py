"""Work-precision diagram of the restitution evaluators: time per e(b) against its error.

Reuses ``benchmarks/work_precision.py`` when it provides ``measure(quick=...)``
(returning ``{"methods": {name: {"seconds_per_eval", "max_abs_error", ...}}}``);
otherwise measures here with the same ingredients: the mpmath reference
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
    return mod if hasattr(mod, "measure") else None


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


def main(out_dir=None, quick=False) -> dict:
    """Measure (or reuse the benchmark) and draw the diagram; ``quick``: 8 values of b."""
    out = _common.out_dir(out_dir)
    mod = _benchmark_module()
    d = mod.measure(quick=quick) if mod is not None else measure(quick)
    if mod is not None:
        d.setdefault("source", "benchmarks/work_precision.py")
    rows = [[name, m.get("end", ""), m["seconds_per_eval"], m["max_abs_error"]]
            for name, m in d["methods"].items()]
    params = {"quick": quick, "source": d["source"],
              "b_range": [float(np.min(d["b"])), float(np.max(d["b"]))] if "b" in d else None}
    _common.save_json(out, "work_precision", d, params)
    _common.save_csv(out, "work_precision", ["method", "end", "seconds_per_eval",
                                             "max_abs_error"], rows, params)
    for r in rows:
        print(f"{r[0]:<28} {r[2] * 1e6:10.2f} us/eval   max |error| {r[3]:.2e}")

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


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__))
