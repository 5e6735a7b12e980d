"""``collide scale``: the faithful scaled properties and real analogues."""

from __future__ import annotations

from . import print_json


def register(sub):
    p = sub.add_parser("scale", help="scaled material properties and real analogues")
    p.add_argument("--material", required=True, help="material name (see `collide materials`)")
    p.add_argument("--alpha", type=float, required=True, help="length scale factor alpha > 0")
    p.add_argument("--time", type=float, default=None, help="an observation time t [s]")
    p.add_argument("--top", type=int, default=5, help="how many analogues to print (>= 1)")
    p.add_argument("--materials", default=None,
                   help="extra materials file (TOML/JSON, e.g. from `collide fit`)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def original_and_candidates(args):
    """The flags ``scale`` and ``design`` share: the original material (from the table or
    ``--materials``), alpha, top, and the candidates (the table without the paper's model
    "chute", plus ``--materials``, without the original itself)."""
    from .. import _validate as check
    from ..materials import MATERIALS, load_materials, material

    extra = load_materials(args.materials) if args.materials else {}
    mat = material(args.material, extra)
    alpha = check.positive("alpha", args.alpha)
    top = check.integer("top", args.top, 1)
    cands = {m.name: m for m in MATERIALS.values() if m.name != "chute"}
    cands.update(extra)
    cands.pop(mat.name, None)
    return mat, alpha, top, cands


def run(args):
    import math

    from .. import _validate as check
    from ..errors import InputError
    from ..scaling import find_analogue, scale, scale_factor

    mat, alpha, top, cands = original_and_candidates(args)
    target = scale(mat, alpha)
    time_factor = scale_factor((0, 1, 0), alpha)
    analogues = find_analogue(mat, alpha, cands)
    out = {
        "material": mat.name, "alpha": alpha,
        "elastic_constant": mat.elastic_constant,
        "required_elastic_constant": target.elastic_constant,
        "required_Y_at_same_rho_nu": target.Y,
        "A": mat.A, "required_A": target.A,
        "time_factor": time_factor,
        "analogues": [{"name": a.name, "elastic_constant": a.elastic_constant,
                       "relative_mismatch": a.relative_mismatch,
                       "required_A": a.required_A, "b_relative_change": a.b_relative_change,
                       "A": a.candidate_A, "A_mismatch": a.A_relative_mismatch,
                       "b_mismatch": a.b_mismatch,
                       "in_band": None if a.band is None else a.band.inside}
                      for a in analogues[:top]],
    }
    if args.time is not None:
        out["time"] = check.nonnegative("time", args.time)
        out["scaled_time"] = time_factor * out["time"]
        if not math.isfinite(out["scaled_time"]):
            raise InputError(f"time = {args.time!r} is invalid with alpha = {alpha:g}: the "
                             f"scaled time overflows (must be <= {1e308 / time_factor:.3g} s)")
    if args.json:
        print_json(out)
        return 0
    print(f"{mat.name}: Y/(rho(1-nu^2)) = {mat.elastic_constant:.3e} m^2/s^2")
    print(f"scaled by alpha = {alpha:g}: lengths x{alpha:g}, times x{time_factor:.4g}")
    print(f"  required Y/(rho(1-nu^2)) = {target.elastic_constant:.3e} m^2/s^2"
          f"  (alpha x original, eq. 15)")
    print("  required A = " + ("unknown (the material's A is not known)" if target.A is None
                               else f"{target.A:.3e} s (sqrt(alpha) x A)"))
    if args.time is not None:
        print(f"  a measurement at t = {out['time']:g} s is made at t' = {out['scaled_time']:.4g} s")
    print("best real analogues (mismatch in elastic constant; its effect on b at the required A):")
    for a in analogues[:top]:
        print(f"  {a.name:<14} {a.elastic_constant:.3e} m^2/s^2  mismatch {a.relative_mismatch:+.1%}"
              + (f"  b {a.b_relative_change:+.2%}" if a.b_mismatch is None else
                 f"  A {a.A_relative_mismatch:+.1%}  b {a.b_mismatch:+.2%} (both constants)"))
    return 0
