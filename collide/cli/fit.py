"""``collide fit``: the dissipative constant A (with uncertainty) from measured e(v)."""

from __future__ import annotations

from pathlib import Path

from . import print_json


def register(sub):
    p = sub.add_parser(
        "fit", help="fit A (and Y or e0) to measured restitution e(v)",
        description="Fit the dissipative constant A of eq. (3) to a CSV of measured e(v) "
                    "(columns impact_speed [m/s], restitution, optional sigma and duration "
                    "[s]; '#' lines are comments).")
    p.add_argument("data", help="CSV file")
    p.add_argument("--radius", type=float, required=True, help="sphere radius R [m]")
    geo = p.add_mutually_exclusive_group()
    geo.add_argument("--radius2", type=float, default=None,
                     help="radius of the free partner sphere [m] (default: --radius)")
    geo.add_argument("--wall", action="store_true",
                     help="a sphere on a fixed flat wall (R_eff = R, m_eff = m)")
    p.add_argument("--material", default=None, help="material name (see `collide materials`)")
    p.add_argument("--Y", type=float, default=None, help="Young modulus [Pa] (with --nu, --rho)")
    p.add_argument("--nu", type=float, default=None, help="Poisson ratio")
    p.add_argument("--rho", type=float, default=None, help="density [kg/m^3]")
    p.add_argument("--material2", default=None,
                   help="the partner's (or wall's) material (default: the sphere's)")
    p.add_argument("--materials", default=None, help="extra materials file (TOML or JSON)")
    p.add_argument("--fit", default="A",
                   help="parameters: A (default), A,e0 (empirical e = e0 e_visco) or A,Y "
                        "(needs a duration column)")
    p.add_argument("--sigma", type=float, default=None,
                   help="one uncertainty of e for every point (overrides the column)")
    p.add_argument("--end", default="force", choices=["force", "geometric"],
                   help="end of the collision (default: force)")
    p.add_argument("--yield-stress", type=float, default=None,
                   help="yield stress [Pa]: warn when speeds approach the yield speed")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--plot", default=None, help="write a figure (data, fit, band, residuals)")
    p.add_argument("--save-material", default=None, metavar="NAME",
                   help="save the fitted material under NAME (needs --out)")
    p.add_argument("--out", default=None, help="materials file to write (.toml or .json)")
    p.set_defaults(func=run)


def _material(args, table):
    from ..errors import InputError
    from ..materials import Material, material

    own = [args.Y, args.nu, args.rho]
    if args.material is not None:
        if any(v is not None for v in own):
            raise InputError("material = %r is invalid with --Y/--nu/--rho: give one or the "
                             "other" % args.material)
        return material(args.material, table)
    if any(v is None for v in own):
        raise InputError("material = None is invalid: give --material NAME or all of --Y, "
                         "--nu, --rho")
    return Material(name="custom", Y=args.Y, nu=args.nu, rho=args.rho,
                    source="collide fit --Y --nu --rho")


def run(args):
    import numpy as np

    from .. import calibrate
    from ..errors import InputError
    from ..materials import load_materials, material, save_materials

    if (args.save_material is None) != (args.out is None):
        raise InputError("save_material is invalid without --out (and --out without "
                         "--save-material): give both")
    for opt, value in (("plot", args.plot), ("out", args.out)):
        if value is not None and not Path(value).resolve().parent.is_dir():
            raise InputError(f"{opt} = {value!r} is invalid: its folder does not exist")
    table = load_materials(args.materials) if args.materials else None
    m1 = _material(args, table)
    m2 = material(args.material2, table) if args.material2 else None
    names = tuple(s.strip() for s in args.fit.split(",") if s.strip())
    g, e, sigma, tau, tau_sigma = calibrate.read_csv(args.data, with_durations=True)
    if args.sigma is not None:
        sigma = np.full(g.shape, args.sigma)
    import warnings

    with warnings.catch_warnings(record=True):
        warnings.simplefilter("ignore")
        res = calibrate.fit_restitution(
            g, e, sigma, material_1=m1, radius_1=args.radius, material_2=m2,
            radius_2=args.radius2, wall=args.wall, fit=names, end=args.end,
            durations=tau if "Y" in names else None,
            duration_sigma=tau_sigma if "Y" in names else None,
            yield_stress=args.yield_stress, warn=False)
    out = res.to_dict()
    out["data_file"] = str(args.data)
    if args.plot:
        title = f"{Path(args.data).name}: {m1.name}, R = {args.radius:g} m" \
            + (", wall" if args.wall else "")
        calibrate.plot_fit(res, args.plot, title=title)
        out["plot"] = str(args.plot)
    if args.save_material:
        mat = res.as_material(args.save_material, m1)
        save_materials(args.out, mat)
        out["saved_material"] = {"name": mat.name, "file": str(args.out)}
    if args.json:
        print_json(out)
        return 0
    _print(res, out, m1)
    return 0


def _fmt_interval(iv):
    return f"[{iv[0]:.6g}, {iv[1]:.6g}]"


def _print(res, out, m1):
    print(f"{out['data_file']}: {res.n_points} points, {res.speeds.min():.3g}-"
          f"{res.speeds.max():.3g} m/s; {m1.name} (Y = {m1.Y:.4g} Pa, nu = {m1.nu:g}, "
          f"rho = {m1.rho:g} kg/m^3), end = {res.end}")
    geo = res.geometry
    print(f"  {'on a fixed wall' if geo['wall'] else 'against a free sphere'} of "
          f"{geo['material_2']}: R_eff = {geo['r_eff']:.4g} m, m_eff = {geo['m_eff']:.4g} kg")
    units = {"A": "s", "Y": "Pa", "e0": ""}
    for k in res.parameters:
        print(f"  {k:<3}= {res.estimate[k]:.6g} {units[k]}  +- {res.stderr[k]:.2g} (1 sigma, "
              f"Jacobian)  95 % {_fmt_interval(res.interval[k])}")
    if len(res.parameters) > 1:
        print(f"  correlation({res.parameters[0]}, {res.parameters[1]}) = "
              f"{res.correlation[0, 1]:+.4f}")
    if res.extension:
        print(f"  EXTENSION USED: {res.extension}")
    print(f"  interval: {res.interval_method}")
    if res.sigma_estimated:
        print(f"  sigma estimated from the residuals: s = {res.sigma[0]:.3g} "
              "(chi2/dof = 1 by construction)")
    else:
        print(f"  chi2/dof = {res.chi2_dof:.4g} (dof {res.dof}, p = {res.chi2_pvalue:.3g})")
    t = res.trend
    print(f"  rms residual {res.rms:.3g}; b = {res.b_range[0]:.4g}-{res.b_range[1]:.4g}")
    print(f"  trend of residuals vs speed: Spearman rho = {t['spearman_rho']:+.3f} "
          f"(p = {t['spearman_p']:.3g}); runs {t['runs']} vs {t['runs_expected']:.1f} expected "
          f"(p = {t['runs_p']:.3g})")
    if res.misfit:
        print("  MISFIT: the viscoelastic model" + (" with e0" if res.extension else "")
              + " does not describe these data:")
        for r in res.residual_runs:
            if r["n"] >= 2 or abs(r["mean_z"]) > 2:
                where = "above" if r["sign"] > 0 else "below"
                print(f"    {r['from']:.3g}-{r['to']:.3g} m/s: data {where} the fit "
                      f"({r['n']} points, mean {r['mean_z']:+.2f} sigma)")
        if not res.extension:
            print("    a velocity-independent loss (e(v->0) < 1) is common: try --fit A,e0 "
                  "(an empirical extension, labelled as such)")
    else:
        print("  no significant misfit (chi2 and trend tests at 5 %)")
    if res.failing_speeds:
        print(f"  |residual| > 2 sigma at {', '.join(f'{v:.3g}' for v in res.failing_speeds)} m/s")
    for w in res.warnings:
        print(f"  warning: {w}")
    if "plot" in out:
        print(f"  plot: {out['plot']}")
    if "saved_material" in out:
        print(f"  saved material {out['saved_material']['name']!r} to "
              f"{out['saved_material']['file']}")
