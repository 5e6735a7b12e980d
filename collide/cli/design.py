"""``collide design``: what the lab material of a scaled experiment must have.

Table II: (Y/(rho(1-nu^2)))' = alpha Y/(rho(1-nu^2)) and A' = sqrt(alpha) A, so that b
(eq. 6), hence e(v), is the same at the scaled speeds sqrt(alpha) g. Prints these
and how far each known material is from them (ranked by the mismatch in b when the
A of both is known, else by the elastic constant).
"""

from __future__ import annotations

from . import print_json


def register(sub):
    p = sub.add_parser("design", help="the lab material a scaled experiment needs",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--material", required=True, help="the original material")
    p.add_argument("--alpha", type=float, required=True, help="length scale factor alpha > 0")
    p.add_argument("--speeds", type=float, nargs="+", default=None,
                   help="impact speeds of the original experiment [m/s] (a range: lo hi)")
    p.add_argument("--radius", type=float, default=None,
                   help="particle radius of the original [m] (for b of two equal spheres and "
                        "the error in e(v))")
    p.add_argument("--A", type=float, default=None,
                   help="the original's dissipative constant A [s] (default: the material's)")
    p.add_argument("--materials", default=None,
                   help="extra materials (TOML/JSON, e.g. from `collide fit --save-material`)"
                        " as candidates and for --material")
    p.add_argument("--end", default="force", choices=["force", "geometric"])
    p.add_argument("--top", type=int, default=8, help="how many candidates to print")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args):
    import numpy as np

    from .. import _validate as check
    from ..collision import damping_parameter
    from ..scaling import find_analogue, scale, scale_factor
    from .scale import original_and_candidates

    mat, alpha, top, cands = original_and_candidates(args)
    if args.A is not None:
        mat = mat.replace(A=check.nonnegative("A", args.A), A_stderr=None,
                          A_source="given with --A")
    if args.radius is not None:
        check.positive("radius", args.radius)
    speeds = None
    if args.speeds is not None:
        speeds = check.positive("speeds", np.asarray(args.speeds, dtype=np.float64))
        if speeds.size == 2:  # a range: sample it
            speeds = np.geomspace(speeds.min(), speeds.max(), 5)
    target = scale(mat, alpha)
    ranking = find_analogue(mat, alpha, cands, speeds=speeds, radius=args.radius,
                            end=args.end)
    v_factor = scale_factor((1, -1, 0), alpha)
    out = {"material": mat.name, "alpha": alpha, "end": args.end,
           "elastic_constant": mat.elastic_constant,
           "required_elastic_constant": target.elastic_constant,
           "required_Y_at_same_rho_nu": target.Y, "A": mat.A, "A_stderr": mat.A_stderr,
           "required_A": target.A, "required_A_stderr": target.A_stderr,
           "time_factor": scale_factor((0, 1, 0), alpha), "speed_factor": v_factor,
           "speeds": None if speeds is None else speeds.tolist(),
           "lab_speeds": None if speeds is None else (speeds * v_factor).tolist(),
           "lab_radius": None if args.radius is None else args.radius * alpha}
    if speeds is not None and args.radius is not None and mat.A is not None:
        out["b"] = damping_parameter(speeds, mat, args.radius).tolist()
    out["candidates"] = [
        {"name": a.name, "elastic_constant": a.elastic_constant,
         "elastic_mismatch": a.relative_mismatch, "A": a.candidate_A,
         "A_mismatch": a.A_relative_mismatch, "b_mismatch_elastic_only": a.b_relative_change,
         "b_mismatch": a.b_mismatch, "e_error": None if a.e_error is None else list(a.e_error),
         "max_e_error": a.max_e_error, "ranked_by": a.ranked_by,
         "in_band": None if a.band is None else a.band.inside,
         "band_A_known": None if a.band is None else a.band.A_known} for a in ranking]
    if args.json:
        print_json(out)
        return 0
    print(f"original: {mat.name}, Y/(rho(1-nu^2)) = {mat.elastic_constant:.4e} m^2/s^2, A = "
          + ("unknown" if mat.A is None else f"{mat.A:.4g} s"
             + (f" +- {mat.A_stderr:.2g}" if mat.A_stderr else "")))
    print(f"scaled by alpha = {alpha:g}: lengths x{alpha:g}, times and speeds "
          f"x{v_factor:.4g}")
    print("the lab material must have:")
    print(f"  Y/(rho(1-nu^2)) = {target.elastic_constant:.4e} m^2/s^2 (alpha x original; "
          f"Y = {target.Y:.4g} Pa at rho = {mat.rho:g}, nu = {mat.nu:g})")
    if target.A is None:
        print("  A = unknown: the original's A is not known (give --A, or measure it with "
              "`collide fit`); ranking by the elastic constant only")
    else:
        print(f"  A = {target.A:.4g} s (sqrt(alpha) x original)"
              + (f" +- {target.A_stderr:.2g}" if target.A_stderr else ""))
    if "b" in out:
        print(f"  b (two equal spheres) = {min(out['b']):.4g}-{max(out['b']):.4g} over "
              f"{speeds.min():g}-"
              f"{speeds.max():g} m/s (lab: {speeds.min() * v_factor:.4g}-"
              f"{speeds.max() * v_factor:.4g} m/s, radius {out['lab_radius']:.4g} m)")
    elif target.A is not None:
        print("  (give --speeds and --radius for b and the error in e(v))")
    print("candidates (mismatch = candidate / required - 1):")
    print(f"  {'name':<18}{'Y/(rho(1-nu2))':>15}{'elastic':>10}{'A [s]':>11}{'A':>10}"
          f"{'b':>10}{'max|de|':>10}  band")
    for a in ranking[:top]:
        def pct(x):
            return "-" if x is None else f"{x:+.1%}"
        cand_a = "unknown" if a.candidate_A is None else f"{a.candidate_A:.3g}"
        b_txt = pct(a.b_mismatch) if a.b_mismatch is not None else \
            ("-" if target.A is None else f"({a.b_relative_change:+.1%})")
        de = "-" if a.max_e_error is None else f"{a.max_e_error:.2g}"
        print(f"  {a.name:<18}{a.elastic_constant:>15.4e}{pct(a.relative_mismatch):>10}"
              f"{cand_a:>11}{pct(a.A_relative_mismatch):>10}{b_txt:>10}{de:>10}  "
              + ("-" if a.band is None else ("inside" if a.band.inside else "outside")
                 + ("" if a.band.A_known else "*")))
    if target.A is not None and not any(a.b_mismatch is not None for a in ranking):
        print("  (no candidate has a known A; b in parentheses assumes it has the required A)")
    print("band: inside/outside the tolerance band measured for the paper's chute at "
          "alpha = 0.1 (collide.tolerance; * = A unknown, assumed as required)")
    return 0
