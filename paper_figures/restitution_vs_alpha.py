"""Coefficient of restitution against the scale factor alpha, correct against naive scaling.

The chute's material (Table I: rho = 2 g/cm^3, Y/(1-nu^2) = 8 GPa, A = 2e-5 s), two
spheres of the mean radius 5 cm colliding at a typical impact speed of 1 m/s
(about sqrt(G d) = 0.99 m/s in the flow), scaled by alpha in [1e-2, 1e2] with the
impact speed scaled as sqrt(alpha) (eq. 10):

* correct scaling (Table II): b, hence e, does not change (a flat line);
* naive scaling (lengths only): b -> alpha^(-9/10) b, e changes;

both for the force end (Schwager & Pöschel 2008) and the geometric end (Ramírez
et al. 1999) of a collision. A second panel draws the published approximations,
the series of Ramírez et al. (1999) and the Padé approximants [1/4], [3/6] of
Müller & Pöschel (PRE 84, 021302, 2011), against the exact e(b) over the range of b
that the naive scalings cover; a third their absolute errors.
Writes ``restitution_vs_alpha.{json,csv,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402

IMPACT_SPEED = 1.0  # m/s
RADIUS = 0.05  # m, the chute's mean radius
PAPER_ALPHAS = {"1/16": 1 / 16, "16": 16.0, "49": 49.0}


def compute(n_alpha=81, n_b=121, method="fast"):
    from collide import collision as col
    from collide.materials import material
    from collide.scaling import System

    system = System(material=material("chute"), radius=RADIUS, length=10.0,
                    impact_speed=IMPACT_SPEED, mu=0.1)
    alphas = np.logspace(-2, 2, n_alpha)
    b0 = float(col.damping_parameter(IMPACT_SPEED, system.material, RADIUS))
    curves = {}
    for end in col.END_CRITERIA:
        for correct in (True, False):
            key = f"{'correct' if correct else 'naive'}_{end}"
            curves[key] = np.asarray(col.restitution_vs_alpha(system, alphas, correct=correct,
                                                              end=end, method=method))
    b_naive = b0 * alphas ** -0.9
    # approximations against the exact curve over the b range of the naive scalings
    b = np.logspace(np.log10(b_naive.min()), np.log10(b_naive.max()), n_b)
    exact = {end: np.asarray(col.restitution(b, end=end, method=method))
             for end in col.END_CRITERIA}
    approx = {"Ramirez series (2nd order)": np.asarray(col.ramirez_series(b, order=2)),
              "Pade [1/4]": np.asarray(col.pade_restitution(b, order="1/4")),
              "Pade [3/6]": np.asarray(col.pade_restitution(b, order="3/6"))}
    errors = {name: {end: np.abs(v - exact[end]) for end in exact} for name, v in approx.items()}
    marks = {}
    for label, a in PAPER_ALPHAS.items():
        bn = b0 * a ** -0.9
        marks[label] = {"alpha": a, "b_naive": bn,
                        "e_naive_force": float(col.restitution(bn, end="force", method=method)),
                        "e_naive_geometric": float(col.restitution(bn, end="geometric",
                                                                   method=method))}
    return {"alphas": alphas, "b0": b0, "b_naive": b_naive, "curves": curves,
            "b": b, "exact": exact, "approx": approx, "errors": errors, "paper_alphas": marks,
            "e0": {end: float(col.restitution(b0, end=end, method=method))
                   for end in col.END_CRITERIA}}


def main(out_dir=None, quick=False, method="fast") -> dict:
    """Compute and plot e(alpha); ``quick`` uses 17 alphas and 41 b values."""
    out = _common.out_dir(out_dir)
    n_alpha, n_b = (17, 41) if quick else (81, 121)
    d = compute(n_alpha, n_b, method)
    c = d["curves"]
    flat = {k: float(np.ptp(v)) for k, v in c.items() if k.startswith("correct")}
    max_err = {name: {end: float(np.max(v)) for end, v in e.items()}
               for name, e in d["errors"].items()}
    summary = {"b0": d["b0"], "e0": d["e0"], "correct_scaling_spread": flat,
               "naive_range_force": [float(c["naive_force"].min()), float(c["naive_force"].max())],
               "paper_alphas": d["paper_alphas"], "approximation_max_abs_error": max_err,
               "b_range": [float(d["b"].min()), float(d["b"].max())]}
    params = {"material": "chute (Table I original)", "radius_m": RADIUS,
              "impact_speed_m_per_s": IMPACT_SPEED, "alpha_range": [1e-2, 1e2],
              "n_alpha": n_alpha, "n_b": n_b, "method": method,
              "naive": "lengths x alpha, impact speed x sqrt(alpha), material kept"}
    data = {"summary": summary, "alphas": d["alphas"], "curves": c, "b": d["b"],
            "exact": d["exact"], "approx": d["approx"]}
    _common.save_json(out, "restitution_vs_alpha", data, params)
    _common.save_csv(out, "restitution_vs_alpha", ["alpha", "b_naive"] + list(c),
                     zip(d["alphas"], d["b_naive"], *c.values()), params)
    print(f"b0 = {d['b0']:.6f}, e0 = {d['e0']}; correct-scaling spread {flat}")
    for lab, m in d["paper_alphas"].items():
        print(f"naive alpha = {lab}: b = {m['b_naive']:.4f}, e = {m['e_naive_force']:.4f} (force)")
    for name, e in max_err.items():
        print(f"{name}: max |error| vs force end {e['force']:.2e}, vs geometric end "
              f"{e['geometric']:.2e} over b in [{d['b'].min():.2g}, {d['b'].max():.2g}]")

    plt = _common.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.6))
    ax = axes[0]
    a = d["alphas"]
    ax.plot(a, c["correct_force"], "k-", lw=2, label="correct scaling, force end")
    ax.plot(a, c["correct_geometric"], "0.5", ls="--", lw=1.5, label="correct, geometric end")
    ax.plot(a, c["naive_force"], "tab:red", label="naive scaling, force end")
    ax.plot(a, c["naive_geometric"], "tab:orange", ls="--", label="naive, geometric end")
    for lab, m in d["paper_alphas"].items():
        ax.plot(m["alpha"], m["e_naive_force"], "o", color="tab:red", ms=4)
        ax.annotate(f"α={lab}", (m["alpha"], m["e_naive_force"]), textcoords="offset points",
                    xytext=(4, -10), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("scale factor α")
    ax.set_ylabel("coefficient of restitution e")
    ax.set_title(f"chute material, R = {RADIUS * 100:g} cm, g = {IMPACT_SPEED:g} m/s at α = 1",
                 fontsize=8)
    ax.legend(fontsize=7, loc="lower right")

    ax = axes[1]
    b = d["b"]
    ax.plot(b, d["exact"]["force"], "k-", lw=2, label="exact, force end")
    ax.plot(b, d["exact"]["geometric"], "0.5", ls="--", lw=1.5, label="exact, geometric end")
    styles = {"Ramirez series (2nd order)": ("tab:green", ":"), "Pade [1/4]": ("tab:blue", "-."),
              "Pade [3/6]": ("tab:purple", "-")}
    for name, v in d["approx"].items():
        col, ls = styles[name]
        ax.plot(b, v, color=col, ls=ls, lw=1, label=name)
    ax.set_xscale("log")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("damping b (eq. 6)")
    ax.set_ylabel("e")
    ax.set_title("published approximations against the exact e(b)", fontsize=8)
    ax.legend(fontsize=7, loc="lower left")

    ax = axes[2]
    for name, e in d["errors"].items():
        col, ls = styles[name]
        ax.plot(b, np.maximum(e["force"], 1e-17), color=col, ls=ls, label=f"{name} vs force end")
        ax.plot(b, np.maximum(e["geometric"], 1e-17), color=col, ls=ls, lw=0.6, alpha=0.6,
                label=f"{name} vs geometric end")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("damping b")
    ax.set_ylim(1e-10, 10)
    ax.set_ylabel("|approximation − exact|")
    ax.set_title("their errors", fontsize=8)
    ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    _common.save_figure(fig, out, "restitution_vs_alpha")
    return {"summary": summary, **d}


def _extra(p):
    p.add_argument("--method", default="fast", choices=["fast", "ode"],
                   help="e(b) evaluator (default: the shipped fast approximant)")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
