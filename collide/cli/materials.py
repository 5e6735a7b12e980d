"""``collide materials``: the material table."""

from __future__ import annotations

from . import print_json


def register(sub):
    p = sub.add_parser("materials", help="list the material table")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args):
    from ..materials import MATERIALS

    rows = [{"name": m.name, "Y": m.Y, "nu": m.nu, "rho": m.rho, "A": m.A,
             "elastic_constant": m.elastic_constant, "source": m.source}
            for m in MATERIALS.values()]
    if args.json:
        print_json(rows)
        return 0
    print(f"{'name':<14}{'Y [Pa]':>11}{'nu':>7}{'rho [kg/m3]':>13}{'A [s]':>10}"
          f"{'Y/(rho(1-nu2)) [m2/s2]':>25}  source")
    for r in rows:
        a = "unknown" if r["A"] is None else f"{r['A']:.2e}"
        print(f"{r['name']:<14}{r['Y']:>11.3e}{r['nu']:>7.3f}{r['rho']:>13.0f}{a:>10}"
              f"{r['elastic_constant']:>25.4e}  {r['source']}")
    return 0
