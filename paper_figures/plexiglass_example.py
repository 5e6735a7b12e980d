"""The paper's worked example: steel spheres scaled by alpha = 0.1 -> plexiglass, t' = 31.6 s.

Steel (Y = 20.6e10 Pa, nu = 0.29, rho = 7700 kg/m^3) has Y/(rho(1-nu^2)) = 2.92e7 m^2/s^2;
at alpha = 0.1 the scaled system needs 0.29e7 m^2/s^2, which the paper meets with
plexiglass (0.30e7), and a measurement at t = 100 s is made at t' = sqrt(0.1) 100 s = 31.6 s.

Also shown honestly: collide's analogue finder ranks every material of its table by
the mismatch |log(E_candidate/E_required)|; with the textbook values of the table nylon
(2.92e6) meets the target more closely than the paper's plexiglass (3.04e6). What a
mismatch leaves: b (eq. 6) depends on the material through A E^(2/5), so with the
required A' = sqrt(alpha) A the candidate's b is off by (E_c/E_req)^(2/5) - 1, or,
equivalently, its A must differ from sqrt(alpha) A by (E_req/E_c)^(2/5) - 1 to give
the original b exactly. Steel's A is not known, so A is given in units of A_steel.
Writes ``plexiglass_example.{json,csv,txt,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402

#: the numbers printed in the paper
PAPER = {"steel": 2.92e7, "target": 0.29e7, "plexiglass": 0.30e7, "t": 100.0, "t_scaled": 31.6,
         "alpha": 0.1, "L": 10.0, "L_scaled": 1.0, "R": 0.10}


def compute(alpha=PAPER["alpha"], t=PAPER["t"]):
    from collide.materials import material
    from collide.scaling import System, find_analogue, scale, scale_factor

    steel = material("steel")
    original = System(material=steel, radius=PAPER["R"], length=PAPER["L"], time=t)
    scaled = scale(original, alpha)
    ranking = find_analogue(steel, alpha)
    rows = []
    for rank, a in enumerate(ranking, 1):
        ratio = 1.0 + a.relative_mismatch
        rows.append({"rank": rank, "name": a.name, "elastic_constant": a.elastic_constant,
                     "relative_mismatch": a.relative_mismatch,
                     "b_relative_change_at_required_A": a.b_relative_change,
                     "A_needed_over_A_steel": scale_factor((0, 1, 0), alpha) * ratio ** -0.4,
                     "A_relative_change_needed": ratio ** -0.4 - 1.0})
    return {
        "alpha": alpha,
        "steel_elastic_constant": steel.elastic_constant,
        "required_elastic_constant": scaled.material.elastic_constant,
        "required_A_over_A_steel": scale_factor((0, 1, 0), alpha),
        "length": original.length, "scaled_length": scaled.length,
        "radius": original.radius, "scaled_radius": scaled.radius,
        "time": original.time, "scaled_time": scaled.time,
        "plexiglass": next(r for r in rows if r["name"] == "plexiglass"),
        "best": rows[0],
        "ranking": rows,
    }


def render_text(d) -> str:
    p = d["plexiglass"]
    lines = [
        f"steel: Y/(rho(1-nu^2)) = {d['steel_elastic_constant']:.3e} m^2/s^2   "
        f"(paper {PAPER['steel']:.2e})",
        f"scaled by alpha = {d['alpha']:g}: L = {d['length']:g} m -> {d['scaled_length']:g} m, "
        f"R = {d['radius']:g} m -> {d['scaled_radius']:g} m",
        f"required Y'/(rho'(1-nu'^2)) = {d['required_elastic_constant']:.3e} m^2/s^2   "
        f"(paper ~{PAPER['target']:.2e})",
        f"required A' = {d['required_A_over_A_steel']:.4f} A_steel",
        f"plexiglass: {p['elastic_constant']:.3e} m^2/s^2 (paper {PAPER['plexiglass']:.2e}); "
        f"mismatch {p['relative_mismatch']:+.2%}, b {p['b_relative_change_at_required_A']:+.2%} "
        f"at the required A, or A must be {p['A_relative_change_needed']:+.2%} off "
        "sqrt(alpha) A_steel",
        f"t = {d['time']:g} s -> t' = {d['scaled_time']:.1f} s   (paper {PAPER['t_scaled']} s)",
        "",
        "analogue ranking (collide.scaling.find_analogue):",
        f"{'rank':>4}  {'material':<14}{'E [m^2/s^2]':>12}{'mismatch':>10}{'b change':>10}"
        f"{'A needed/A_steel':>18}",
    ]
    for r in d["ranking"]:
        lines.append(f"{r['rank']:>4}  {r['name']:<14}{r['elastic_constant']:>12.3e}"
                     f"{r['relative_mismatch']:>+10.1%}"
                     f"{r['b_relative_change_at_required_A']:>+10.1%}"
                     f"{r['A_needed_over_A_steel']:>18.4f}")
    if d["best"]["name"] != "plexiglass":
        lines += ["", f"note: with the textbook values in collide's table, {d['best']['name']} "
                      f"(mismatch {d['best']['relative_mismatch']:+.2%}) meets the target more "
                      f"closely than the paper's plexiglass (rank {p['rank']}, "
                      f"{p['relative_mismatch']:+.2%})."]
    return "\n".join(lines) + "\n"


def main(out_dir=None, quick=False) -> dict:
    """Compute, print and save the worked example. ``quick`` changes nothing."""
    out = _common.out_dir(out_dir)
    d = compute()
    params = {"alpha": d["alpha"], "material": "steel", "R": PAPER["R"], "L": PAPER["L"],
              "t": PAPER["t"], "paper": PAPER}
    _common.save_json(out, "plexiglass_example", d, params)
    _common.save_csv(out, "plexiglass_example", list(d["ranking"][0]),
                     [list(r.values()) for r in d["ranking"]], params)
    text = render_text(d)
    _common.save_text(out, "plexiglass_example.txt", text)
    print(text)

    plt = _common.pyplot()
    rows = d["ranking"][:10]
    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    y = range(len(rows))
    colors = ["tab:red" if r["name"] == "plexiglass" else "tab:blue" for r in rows]
    ax.barh(list(y), [r["elastic_constant"] for r in rows], color=colors)
    ax.axvline(d["required_elastic_constant"], color="k", ls="--",
               label=f"required α E_steel = {d['required_elastic_constant']:.3g} m²/s²")
    ax.axvline(d["steel_elastic_constant"], color="0.5", ls=":",
               label=f"steel {d['steel_elastic_constant']:.3g} m²/s²")
    ax.set_yticks(list(y), [f"{r['name']} ({r['relative_mismatch']:+.1%})" for r in rows])
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("Y/(ρ(1−ν²))  [m²/s²]")
    ax.set_title(f"steel at α = {d['alpha']:g}: analogues ranked by mismatch; "
                 f"t = 100 s → t′ = {d['scaled_time']:.1f} s", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    _common.save_figure(fig, out, "plexiglass_example")
    return d


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__))
