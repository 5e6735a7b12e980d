"""Table II of the paper: the scaling relations S -> S', derived by collide.symbolic.

Each factor is taken from the SymPy derivation (eqs. 10-18), not typed in, and
compared with the factor printed in the paper. Two rows the paper implies but
does not print are added: the friction coefficient mu (eq. 18) and the viscous
tangential coefficient gamma_t of collide's regularised friction law.
Writes ``table2_scaling.{json,tex,txt,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402


def rows():
    """[(name, original (LaTeX), derived factor (SymPy), paper factor or None)]."""
    import sympy as sp

    from collide import symbolic as s

    a = s.alpha
    return [
        ("all lengths", "x", a ** s.similarity_exponent(1, 0, 0), a),
        ("time", "t", a ** s.similarity_exponent(0, 1, 0), sp.sqrt(a)),
        ("elastic constant", r"\frac{Y}{\rho(1-\nu^2)}", s.elastic_constant_factor, a),
        ("dissipative constant", "A", s.A_factor, sp.sqrt(a)),
        ("friction coefficient (eq. 18)", r"\mu", s.mu_factor, None),
        ("tangential damping (collide)", r"\gamma_t", s.gamma_t_factor, None),
    ]


def main(out_dir=None, quick=False) -> dict:
    """Derive, print and save Table II. ``quick`` changes nothing (it is instant)."""
    import sympy as sp

    out = _common.out_dir(out_dir)
    table = []
    for name, orig, factor, paper in rows():
        agrees = None if paper is None else bool(sp.simplify(factor - paper) == 0)
        table.append({"quantity": name, "original": orig, "factor": str(factor),
                      "factor_latex": sp.latex(factor), "paper_factor": None if paper is None
                      else str(paper), "agrees_with_paper": agrees})
    plain = {"x": "x", "t": "t", r"\frac{Y}{\rho(1-\nu^2)}": "Y/(rho(1-nu^2))", "A": "A",
             r"\mu": "mu", r"\gamma_t": "gamma_t"}
    for r in table:
        r["original_plain"] = plain[r["original"]]
    w = max(len(r["quantity"]) for r in table) + 2
    text = ["Table II (factors derived by collide.symbolic)",
            "quantity".ljust(w) + "original".ljust(26) + "scaled"]
    for r in table:
        mark = "" if r["agrees_with_paper"] is None else (
            "  (= paper)" if r["agrees_with_paper"] else f"  (paper: {r['paper_factor']})")
        text.append(r["quantity"].ljust(w) + r["original_plain"].ljust(26)
                    + f"{r['factor']} * {r['original_plain']}{mark}")
    text = "\n".join(text) + "\n"
    tex = [r"\begin{tabular}{l|ll}", r" & original system & scaled system \\ \hline"]
    for r in table:
        tex.append(f"{r['quantity']} & ${r['original']}$ & "
                   f"${r['factor_latex']}\\,{r['original']}$ \\\\")
    tex.append(r"\end{tabular}")
    tex = "\n".join(tex) + "\n"
    _common.save_text(out, "table2_scaling.txt", text)
    _common.save_text(out, "table2_scaling.tex", tex)
    _common.save_json(out, "table2_scaling", {"rows": table},
                      {"source": "collide.symbolic (eqs. 10-18 of the paper)",
                       "rule": "L^a T^b M^c scales as alpha^(a + b/2 + 3c)"})
    print(text)

    plt = _common.pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 2.4))
    ax.axis("off")
    for i, r in enumerate(table):
        y = 1 - (i + 1) / (len(table) + 1)
        ax.text(0.0, y, r["quantity"], va="center")
        ax.text(0.48, y, f"${r['original']}$", va="center")
        ax.text(0.72, y, f"${r['factor_latex']}\\,{r['original']}$", va="center")
    ax.text(0.48, 1.0, "original", weight="bold", va="center")
    ax.text(0.72, 1.0, "scaled", weight="bold", va="center")
    ax.set_title("Table II, derived by collide.symbolic", fontsize=9)
    _common.save_figure(fig, out, "table2_scaling")
    return {"rows": table}


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__))
