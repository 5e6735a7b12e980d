"""How exact must a lab analogue be? The chute scaled by alpha = 0.1 with a mismatched material.

The paper's recipe (Table II): Y/(rho(1-nu^2)) -> alpha Y/(rho(1-nu^2)), A -> sqrt(alpha) A.
A real analogue misses both by factors f_E (elastic constant) and f_A. Each is swept
over ``FACTORS`` with the other exact, plus combinations, on bases ``TOL_BASES``; every
run is compared paired with the original of its base against the original ensemble
(``_ensemble``: replica - original over >= 4 bases) with the tests of
``scaling_validation``. Theory: the two-body collision of the scaled system depends on
b (eq. 6), b ∝ A E^(2/5) (E = Y/(rho(1-nu^2))), so a mismatch changes b by
f_b = f_A f_E^(2/5) (restitution e(b) at a typical impact) and the elastic time scale
tau_0 ∝ E^(-2/5) by f_E^(-2/5). Combinations with f_b = 1 but f_E != 1 test whether the
collapse depends on b alone (hard, short contacts: the time scale should not matter).

Outputs: ``analogue_tolerance{_size}.{json,md,png,pdf}``; the measured band goes to
``analogue_band{_size}.json`` in the output folder (the shipped copy is
``collide/data/analogue_band.json``, read by :mod:`collide.tolerance`).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
import _ensemble as E  # noqa: E402

from collide.tolerance import b_exponent  # noqa: E402

ALPHA = 0.1
FACTORS = (0.5, 0.8, 0.9, 1.0, 1.1, 1.25, 2.0)
# (f_E, f_A): b kept (f_A = f_E^(-2/5)) with E off by 2x, and both constants off together
_P = b_exponent()  # 2/5: b ∝ A E^(2/5) (eq. 6), tau_0 ∝ E^(-2/5) (eq. 7)
COMBOS = ((2.0, 2.0 ** -_P), (0.5, 0.5 ** -_P), (2.0, 2.0), (0.5, 0.5), (1.25, 0.8),
          (0.8, 1.25))
TOL_BASES = (0, 1)
IMPACT_SPEED = 1.0  #: original's units [m/s] for e(b) (scaled by sqrt(alpha))
P_DISTINGUISHABLE = 0.01


def points(size: str) -> list[tuple]:
    """(f_E, f_A) of the mismatch runs; ``quick`` (the CI test) keeps 0.5, 1 and 2 and the
    two b-preserving combinations."""
    fs = (0.5, 1.0, 2.0) if size == "quick" else FACTORS
    combos = COMBOS[:2] if size == "quick" else COMBOS
    return [(f, 1.0) for f in fs] + [(1.0, f) for f in fs if f != 1.0] + list(combos)


def specs(size: str, tol_bases=TOL_BASES) -> list[E.Spec]:
    bases = E.SIZES[size]["bases"]
    out = [E.Spec(base=b) for b in bases] + [E.Spec(base=b, replica=1) for b in bases]
    pts = points(size)
    for b in tol_bases:
        out += [E.Spec("correct", ALPHA, b, elastic_factor=fe, A_factor=fa) for fe, fa in pts]
    return out


def theory(fe: float, fa: float, size: str) -> dict:
    """b, e and tau_0 mismatch of a material mismatch at the chute's mean sphere."""
    from collide import collision, materials

    mat = materials.material("chute")
    r = 0.5 * 0.1 * ALPHA  # mean radius of the scaled chute [m]
    from collide.scaling import scale

    m = scale(mat, ALPHA)
    v = IMPACT_SPEED * math.sqrt(ALPHA)
    import dataclasses

    mm = dataclasses.replace(m, Y=m.Y * fe, A=m.A * fa)
    b0 = float(collision.damping_parameter(v, m, r))
    b1 = float(collision.damping_parameter(v, mm, r))
    e0 = float(collision.restitution(b0))
    e1 = float(collision.restitution(b1))
    return {"b": b1, "b_ratio": b1 / b0, "e": e1, "e_exact": e0, "delta_e": e1 - e0,
            "tau0_ratio": fe ** -_P}


def analyse(recs, size, tol_bases=TOL_BASES):
    bases = E.SIZES[size]["bases"]
    originals = [E.Spec(base=b) for b in bases]
    band = E.bulk_band([recs[s.key] for s in originals])
    noise = E.ensemble_noise(recs, originals, band)
    pts = {}
    for s in specs(size, tol_bases):
        if s.kind != "correct" or s.key not in recs:
            continue
        pts.setdefault((s.elastic_factor, s.A_factor), []).append(s)
    out = []
    for (fe, fa), grp in pts.items():
        c = E.compare(recs, grp, noise, band)
        ps = {q: v["paired"]["p"] for q, v in c["observables"].items()}
        zs = {q: v["paired"]["z"] for q, v in c["observables"].items()}
        out.append({"elastic_factor": fe, "A_factor": fa, **theory(fe, fa, size),
                    "bases": [s.base for s in grp], "z": zs, "p": ps,
                    "D": c["D_paired"]["D"], "D_ratio": c["D_paired"]["ratio"],
                    "max_abs_z": max(abs(z) for z in zs.values()),
                    "min_p": min(ps.values()),
                    "distinguishable": bool(min(ps.values()) < P_DISTINGUISHABLE),
                    "stopped": c["stopped"]})
    inside = [p for p in out if not p["distinguishable"]]
    outside = [p for p in out if p["distinguishable"]]
    # the band in b: the widest interval around 1 that holds no distinguishable point
    lo = max([p["b_ratio"] for p in outside if p["b_ratio"] < 1] or [0.0])
    hi = min([p["b_ratio"] for p in outside if p["b_ratio"] > 1] or [math.inf])
    inb = [p["b_ratio"] for p in inside if lo < p["b_ratio"] < hi]
    band_b = [min(inb + [1.0]), max(inb + [1.0])]

    def axis(key, other):
        pts1 = sorted((p for p in out if p[other] == 1.0), key=lambda p: p[key])
        ok = [p[key] for p in pts1 if not p["distinguishable"]]
        bad_lo = [p[key] for p in pts1 if p["distinguishable"] and p[key] < 1]
        bad_hi = [p[key] for p in pts1 if p["distinguishable"] and p[key] > 1]
        lo_ = max(bad_lo or [0.0])
        hi_ = min(bad_hi or [math.inf])
        ok = [x for x in ok if lo_ < x < hi_]
        return {"tested_inside": [min(ok), max(ok)] if ok else [1.0, 1.0],
                "first_distinguishable": [lo_ if bad_lo else None, hi_ if bad_hi else None]}

    result = {
        "alpha": ALPHA, "size": size, "parameters": E.SIZES[size],
        "points": sorted(out, key=lambda p: (p["elastic_factor"], p["A_factor"])),
        "noise": {q: v["initial_state_sd"] for q, v in noise["observables"].items()},
        "noise_D_within_base": noise["D_within_base"],
        "band": {"elastic_factor": axis("elastic_factor", "A_factor"),
                 "A_factor": axis("A_factor", "elastic_factor"),
                 "b_ratio": {"tested_inside": band_b,
                             "first_distinguishable": [lo or None,
                                                       hi if math.isfinite(hi) else None]}},
        "test": "paired Student t per observable on bases %s (null: replica - original over "
                "%d bases); distinguishable when min p < %g" % (list(tol_bases), len(bases),
                                                                P_DISTINGUISHABLE),
    }
    # does b alone explain it? compare points of equal b ratio
    pairs = []
    for p in out:
        for q in out:
            if p is not q and abs(math.log(p["b_ratio"] / q["b_ratio"])) < 0.02 \
                    and p["elastic_factor"] < q["elastic_factor"]:
                pairs.append({"a": [p["elastic_factor"], p["A_factor"]],
                              "b": [q["elastic_factor"], q["A_factor"]],
                              "b_ratio": p["b_ratio"],
                              "z_a": p["z"], "z_b": q["z"]})
    result["equal_b_pairs"] = pairs
    return result


def markdown(s):
    lines = [f"Analogue tolerance, chute scaled by α = {s['alpha']:g}, {s['size']} size "
             f"({s['parameters']['n_particles']} spheres, runs of {s['parameters']['duration']:g} s,"
             f" averages over {s['parameters']['t_avg']:g}–{s['parameters']['duration']:g} s). "
             f"f_E multiplies Y/(ρ(1−ν²)), f_A multiplies A, against Table II's values; "
             f"f_b = f_A f_E^(2/5); e at {IMPACT_SPEED:g}·√α m/s (exact: "
             f"{s['points'][0]['e_exact']:.3f}).", "",
             "| f_E | f_A | f_b | e | paired z: bulk φ, h95, z_cm, ⟨v⟩, T | D (/replica) "
             "| min p | distinguishable |", "|---|---|---|---|---|---|---|---|"]
    for p in s["points"]:
        z = ", ".join(f"{p['z'][q]:+.1f}" for q in E.OBSERVABLES)
        lines.append(f"| {p['elastic_factor']:g} | {p['A_factor']:.3g} | {p['b_ratio']:.3f} | "
                     f"{p['e']:.3f} | {z} | {np.mean(p['D']):.4f} ({p['D_ratio']:.1f}×) | "
                     f"{p['min_p']:.2g} | {'**yes**' if p['distinguishable'] else 'no'} |")
    b = s["band"]
    lines += ["", f"Band (tested points inside / first distinguishable point): "
              f"f_E {b['elastic_factor']['tested_inside']} / "
              f"{b['elastic_factor']['first_distinguishable']}; "
              f"f_A {b['A_factor']['tested_inside']} / {b['A_factor']['first_distinguishable']};"
              f" f_b {[round(x, 3) for x in b['b_ratio']['tested_inside']]} / "
              f"{b['b_ratio']['first_distinguishable']}.", "", "Test: " + s["test"] + "."]
    return "\n".join(lines) + "\n"


def plot(s, out, stem):
    plt = _common.pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2))
    for p in s["points"]:
        c = "tab:red" if p["distinguishable"] else "tab:green"
        ax[0].scatter(p["elastic_factor"], p["A_factor"], s=30 + 25 * min(p["max_abs_z"], 8),
                      c=c, edgecolor="k", zorder=3)
        ax[0].annotate(f"{p['max_abs_z']:.1f}", (p["elastic_factor"], p["A_factor"]),
                       fontsize=6, xytext=(4, 4), textcoords="offset points")
    fe = np.logspace(np.log10(0.45), np.log10(2.2), 50)
    for fb in (0.8, 0.9, 1.0, 1.1, 1.25):
        ax[0].plot(fe, fb * fe ** -_P, "k:", lw=0.6)
        ax[0].text(2.2, fb * 2.2 ** -_P, f"f_b={fb:g}", fontsize=6)
    ax[0].set(xscale="log", yscale="log", xlabel="f_E (elastic constant / required)",
              ylabel="f_A (A / required)",
              title=f"α = {s['alpha']:g}: green = within noise, red = distinguishable\n"
                    "(label: largest |paired z|)")
    ax[1].axhspan(-2, 2, color="0.9", zorder=0)
    for p in s["points"]:
        c = "tab:red" if p["distinguishable"] else "tab:green"
        mk = "o" if p["A_factor"] == 1.0 else ("s" if p["elastic_factor"] == 1.0 else "^")
        ax[1].plot([p["b_ratio"]], [p["z"]["h95"]], mk, color=c, mec="k", zorder=3)
        ax[1].plot([p["b_ratio"]], [p["z"]["granular_temperature"]], mk, color=c, mec="b",
                   alpha=0.5, zorder=3)
    ax[1].set(xscale="log", xlabel="f_b = f_A f_E^(2/5)", ylabel="paired z",
              title="z against the b mismatch (black edge: h95, blue: T;\n"
                    "o: E varied, s: A varied, ^: both)")
    fig.tight_layout()
    return _common.save_figure(fig, out, stem)


def main(out_dir=None, quick=False, full=False, jobs=None, size=None, tol_bases=None,
         only_finished=False):
    size = E.resolve_size(size, quick, "reduced")
    out = _common.out_dir(out_dir)
    tol_bases = TOL_BASES if tol_bases is None else tuple(tol_bases)
    s, _, stem = E.run_and_summarise("analogue_tolerance", "reduced", size,
                                     specs(size, tol_bases),
                                     lambda r: analyse(r, size, tol_bases), markdown, out, jobs,
                                     only_finished)
    band = {"alpha": ALPHA, "size": size, "n_particles": s["parameters"]["n_particles"],
            "duration_s": s["parameters"]["duration"], "test": s["test"], **s["band"],
            "points": [{k: p[k] for k in ("elastic_factor", "A_factor", "b_ratio",
                                           "max_abs_z", "distinguishable")}
                       for p in s["points"]]}
    _common.save_json(out, "analogue_band" + ("" if size == "reduced" else f"_{size}"), band,
                      {"script": "paper_figures/analogue_tolerance.py", "size": size})
    plot(s, out, stem)
    print(markdown(s))
    return s


def _extra(p):
    E.add_arguments(p, "same as the default (reduced) size")
    p.add_argument("--tol-bases", type=int, nargs="+", default=None, dest="tol_bases",
                   help=f"bases of the mismatch runs (default {list(TOL_BASES)})")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
