"""Table I of the paper: the original chute, its correct scalings I (alpha = 1/16), II (16).

The scaled columns are computed by :func:`collide.scaling.scale` from the original
column (``collide.scaling.table1``) and compared with the numbers printed in the paper.
Writes ``table1_materials.{json,csv,tex,txt,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402

from collide.scaling import PAPER_TABLE1  # noqa: E402

#: Table I as printed in the paper, converted to SI (m, kg/m^3, Pa, s).
PAPER = PAPER_TABLE1
ALPHA = {"original": 1.0, "scaled I": 1 / 16, "scaled II": 16.0}
ROWS = ["plane length", "particle diameter", "rho", "Y/(1-nu^2)", "A", "mu"]
#: display unit and factor for each row (value_SI / factor)
UNITS = {"plane length": ("m", 1.0), "particle diameter": ("cm", 1e-2),
         "rho": ("g/cm^3", 1e3), "Y/(1-nu^2)": ("GPa", 1e9), "A": ("s", 1.0), "mu": ("", 1.0)}
LATEX_ROWS = {"plane length": "plane length", "particle diameter": "particle diameter",
              "rho": r"$\rho$", "Y/(1-nu^2)": r"$Y/(1-\nu^2)$", "A": "$A$", "mu": r"$\mu$"}


def _fmt(row, value):
    unit, f = UNITS[row]
    v = value / f
    s = f"{v:.3g}" if row != "A" else f"{v:.3g}"
    return f"{s} {unit}".strip()


def compute() -> dict:
    from collide.scaling import table1

    return table1()


def render_text(table) -> str:
    cols = list(table)
    w = 20
    lines = ["Table I (computed by collide.scaling.scale; paper values in brackets when different)",
             "alpha".ljust(w) + "".join(f"{ALPHA[c]:<18g}" for c in cols),
             "samples".ljust(w) + "".join(f"{c:<18}" for c in cols)]
    for r in ROWS:
        cells = []
        for c in cols:
            s = _fmt(r, table[c][r])
            if abs(table[c][r] / PAPER[c][r] - 1) > 1e-12:
                s += f" [{_fmt(r, PAPER[c][r])}]"
            cells.append(f"{s:<18}")
        lines.append(r.ljust(w) + "".join(cells))
    return "\n".join(lines) + "\n"


def render_latex(table) -> str:
    cols = list(table)
    out = [r"\begin{tabular}{l" + "l" * len(cols) + "}", r"\hline",
           "samples & " + " & ".join(cols) + r" \\", r"\hline"]
    for r in ROWS:
        unit, f = UNITS[r]
        unit_tex = {"g/cm^3": r"g/cm$^3$"}.get(unit, unit)
        cells = [f"{table[c][r] / f:.3g}~{unit_tex}".rstrip("~") for c in cols]
        out.append(LATEX_ROWS[r] + " & " + " & ".join(cells) + r" \\")
    out += [r"\hline", r"\end{tabular}"]
    return "\n".join(out) + "\n"


def main(out_dir=None, quick=False) -> dict:
    """Compute, print and save Table I. ``quick`` changes nothing (it is instant)."""
    out = _common.out_dir(out_dir)
    table = compute()
    rel = {c: {r: table[c][r] / PAPER[c][r] - 1.0 for r in ROWS} for c in table}
    max_rel = max(abs(v) for c in rel.values() for v in c.values())
    params = {"alpha": ALPHA, "source": "collide.scaling.table1 (scale of the 'chute' material)",
              "units": "SI: m, kg/m^3, Pa, s"}
    _common.save_json(out, "table1_materials",
                      {"table": table, "paper": PAPER, "relative_difference": rel,
                       "max_relative_difference": max_rel}, params)
    _common.save_csv(out, "table1_materials", ["row"] + list(table),
                     [[r] + [table[c][r] for c in table] for r in ROWS], params)
    text = render_text(table)
    _common.save_text(out, "table1_materials.txt", text)
    _common.save_text(out, "table1_materials.tex", render_latex(table))
    print(text + f"max relative difference from the paper: {max_rel:.1e}")

    plt = _common.pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 2.2))
    ax.axis("off")
    cells = [[_fmt(r, table[c][r]) for c in table] for r in ROWS]
    tab = ax.table(cellText=cells, rowLabels=ROWS,
                   colLabels=[f"{c} (α={ALPHA[c]:g})" for c in table], loc="center")
    tab.scale(1, 1.3)
    ax.set_title("Table I, computed by collide.scaling.scale", fontsize=9)
    _common.save_figure(fig, out, "table1_materials")
    return {"table": table, "paper": PAPER, "max_relative_difference": max_rel}


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__))
