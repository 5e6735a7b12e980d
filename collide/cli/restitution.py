"""``collide restitution``: e and the collision duration, from b or from an SI impact."""

from __future__ import annotations

from . import print_json


def register(sub):
    p = sub.add_parser("restitution", help="coefficient of restitution e(b) and duration",
                       description="e and tau_c of eq. (6), from --b or from --material/--radius/"
                                   "--speed (SI).")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--b", type=float, nargs="+", help="dimensionless damping b >= 0")
    src.add_argument("--material", help="material name (see `collide materials`)")
    p.add_argument("--radius", type=float, help="sphere radius [m]")
    p.add_argument("--material2", default=None, help="second material (default: --material)")
    p.add_argument("--radius2", type=float, default=None, help="second radius [m] (inf: a wall)")
    p.add_argument("--A", type=float, default=None, help="dissipative constant A [s]")
    p.add_argument("--speed", type=float, nargs="+", help="impact speeds [m/s] > 0")
    p.add_argument("--end", default="force", choices=["force", "geometric"],
                   help="end of the collision (default: force)")
    p.add_argument("--method", default="fast", choices=["fast", "ode"],
                   help="shipped approximant or diffrax (default: fast)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


#: flags that describe an SI impact: meaningless with --b
_SI_FLAGS = ("radius", "material2", "radius2", "A", "speed")


def run(args):
    import numpy as np

    from .. import collision as col
    from ..errors import InputError

    if args.b is not None:
        given = [f for f in _SI_FLAGS if getattr(args, f) is not None]
        if given:
            flag = given[0]
            raise InputError(f"{flag} = {getattr(args, flag)!r} is invalid: --{flag} conflicts "
                             "with --b (it describes an SI impact: use --material with "
                             "--radius and --speed instead of --b)")
        b = np.asarray(args.b, dtype=np.float64)
        if args.method == "ode":
            res = col.collision(b, end=args.end)
            e, tau = res.e, res.duration
        else:
            e = col.restitution(b, end=args.end, method="fast")
            tau = col.duration(b, end=args.end, method="fast")
        rows = [{"b": float(bi), "e": float(ei), "duration": float(ti)}
                for bi, ei, ti in zip(b, e, tau)]
    else:
        if args.radius is None:
            raise InputError("radius = None is invalid: --material needs --radius [m] > 0")
        if args.speed is None:
            raise InputError("speed = None is invalid: --material needs --speed [m/s] > 0")
        out = col.collision_for(np.asarray(args.speed, dtype=np.float64), args.material,
                                args.radius, args.material2, args.radius2, A=args.A,
                                end=args.end, method=args.method)
        rows = [{"speed": float(g), "b": float(bi), "e": float(ei), "duration": float(ti),
                 "duration_s": float(ts)}
                for g, bi, ei, ti, ts in zip(out["speed"], out["b"], out["e"], out["duration"],
                                             out["duration_s"])]
    if args.json:
        print_json(rows)
        return 0
    head = ("speed [m/s]  " if args.b is None else "") + "b             e                  tau_c"
    print(f"end = {args.end}, method = {args.method}")
    print(head + ("          duration [s]" if args.b is None else ""))
    for r in rows:
        line = (f"{r['speed']:<12.4g} " if "speed" in r else "") \
            + f"{r['b']:<13.6g} {r['e']:<18.15g} {r['duration']:.12g}"
        if "duration_s" in r:
            line += f"  {r['duration_s']:.6g}"
        print(line)
    return 0
