"""Speed against error for the DEM: collide and LAMMPS, two-sphere restitution and chute.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_work_precision.py [--out DIR]
        [--steps-per-collision 10 14 20 28 40 57 80 113 160] [--speeds 0.1 1 10]
        [--chute] [--throughput benchmarks/out/dem_throughput.json]

Two-sphere collision (the chute's material and size, head-on, no friction): the error
of the coefficient of restitution against ``collide.restitution(b, end="force")``
(accurate to 1e-12) for time steps dt = tau_c / k. collide: the worst over three onset
phases (the contact starts 0, 0.37 and 0.81 of a step after a step). LAMMPS:
``collide.export.two_sphere_restitution`` (the same pair, ``fix nve/sphere``,
``limit_damping``; the onset phase its deck fixes).

Cost. Both engines step a pair in microseconds, so the cost axis is the cost of the
1000-sphere dense chute per simulated second at that dt: ``N / (dt * rate)``, with
each engine's CPU-time rate measured side by side by ``dem_throughput.py`` (read
from its ``--throughput`` JSON; without one the x axis is steps per collision).
At equal dt the cost ratio is the rate ratio; at equal error (e error 1e-4) it
is the rate ratio times k_LAMMPS(1e-4) / k_collide(1e-4), each k interpolated
log-log in the sweep. This is also the measurement behind
``collide.dem.suggest_timestep`` (target error in e -> steps per collision).

``--chute`` adds a chaos-robust chute observable for collide: the time- and
ensemble-averaged kinetic energy per mass and mean height of a 200-sphere chute over
[0.1, 0.3] s from the same released start, five members with 1e-6 d jitter, against
the smallest dt (its standard error over the members is the noise level).

Writes ``<out>/dem_work_precision.json`` and ``.png``; the machine's load is in the JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def loadavg() -> str:
    try:
        return Path("/proc/loadavg").read_text().strip()
    except OSError:
        return "unknown"


def collide_e_errors(speeds, ks, phases=(0.0, 0.37, 0.81)):
    """{v: [worst |e - e_ref| over phases for each k]} and the reference e(v)."""
    from collide import contact
    from collide.collision import restitution
    from collide.dem import Scene, advance, collision_time, initial_state
    from collide.materials import material

    mat = material("chute")
    R = 0.05

    def scene(v, gap):
        return Scene(positions=[[0.5, 0.3], [0.5, 0.3 + 2 * R + gap]], radii=(R, R),
                     base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=mat,
                     mu=0.0, gravity=0.0, velocities=[[0.0, v / 2], [0.0, -v / 2]],
                     impact_speed=v, friction=False, rotation=False)

    out, ref = {}, {}
    m = contact.sphere_mass(mat.rho, R)
    kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, contact.effective_radius(R, R))
    for v in speeds:
        b = contact.damping_b(mat.A, kappa, contact.effective_mass(m, m), v)
        ref[v] = e_ref = float(restitution(b, end="force"))
        tau = collision_time(scene(v, 0.0))
        errs = []
        for k in ks:
            dt = tau / k
            worst = 0.0
            for ph in phases:
                s = scene(v, ph * v * dt)
                nsteps = int(1.6 * k) + 5 + int(math.ceil(ph))
                st = advance(s, initial_state(s), nsteps, dt)
                e = (st.velocities[1, 1] - st.velocities[0, 1]) / v
                worst = max(worst, abs(e - e_ref))
            errs.append(worst)
        out[v] = errs
    return out, ref


def lammps_e_errors(speeds, ks, ref):
    from collide.dem import Scene, collision_time
    from collide.materials import material

    mat = material("chute")
    R = 0.05
    out = {v: [] for v in speeds}
    for k in ks:
        for v in speeds:
            s = Scene(positions=[[0.5, 0.3], [0.5, 0.4]], radii=(R, R),
                      base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=mat,
                      mu=0.0, gravity=0.0, impact_speed=v, friction=False, rotation=False)
            dt = collision_time(s) / k
            out[v].append(abs(_lammps_e(v, mat, R, dt) - ref[v]))
    return out


def _lammps_e(v, mat, R, dt):
    """e of one head-on pair in LAMMPS: the deck of collide.export.two_sphere_deck
    without its contact-duration variable (the installed LAMMPS rejects that
    ``f_contact`` reference: "Mismatched fix in variable formula")."""
    import re
    import tempfile

    from collide.export import run_lammps, two_sphere_deck
    from collide.export.run import log_prints

    with tempfile.TemporaryDirectory(prefix="collide-wp-") as tmp:
        deck = two_sphere_deck(tmp, [v], mat, R, dt=dt)
        text = re.sub(r"^variable\s+d0 equal .*$", "variable        d0 equal 0", deck.read_text(),
                      flags=re.M)
        deck.write_text(text)
        run_lammps(Path(tmp))
        row = log_prints((Path(tmp) / "log.lammps").read_text(), "COLLIDE_PAIR")[0]
    va, vb = float(row[1]), float(row[2])
    return (vb - va) / v


def k_at_error(ks, errs, target):
    """Steps per collision at which the error falls to ``target`` (log-log interpolation
    between the first pair of sweep points that brackets it), or None."""
    ks, errs = np.asarray(ks, float), np.asarray(errs, float)
    for i in range(len(ks) - 1):
        a, b = errs[i], errs[i + 1]
        if a >= target >= b and a > 0 and b > 0:
            t = (math.log(a) - math.log(target)) / (math.log(a) - math.log(b))
            return float(math.exp(math.log(ks[i]) + t * (math.log(ks[i + 1]) - math.log(ks[i]))))
    if errs[0] <= target:
        return float(ks[0])
    return None


def chute_observable(ks, members=5, n=200):
    """Ensemble means of KE per mass and mean height over [0.1, 0.3] s, per k."""
    from collide.dem import advance, chute_scene, collision_time, initial_state

    base = chute_scene(n_particles=n, length=2.0, seed=1)
    tau = collision_time(base)
    rng = np.random.default_rng(0)
    d = float(2 * base.radii.mean())
    starts = [base.replace(positions=base.positions + rng.normal(0, 1e-6 * d, base.positions.shape))
              for _ in range(members)]
    out = []
    for k in ks:
        dt = tau / k
        vals = []
        cpu = 0.0
        for s in starts:
            st = initial_state(s)
            c0 = time.process_time()
            st = advance(s, st, int(round(0.1 / dt)), dt)
            ke, h = [], []
            for _ in range(20):
                st = advance(s, st, int(round(0.01 / dt)), dt)
                ke.append(0.5 * float(np.mean(np.sum(st.velocities**2, axis=1))))
                h.append(float(np.mean(st.positions[:, 1])))
            cpu += time.process_time() - c0
            vals.append((np.mean(ke), np.mean(h)))
        vals = np.array(vals)
        out.append({"k": k, "dt": dt, "ke_per_mass": float(vals[:, 0].mean()),
                    "ke_se": float(vals[:, 0].std(ddof=1) / math.sqrt(members)),
                    "mean_height": float(vals[:, 1].mean()),
                    "height_se": float(vals[:, 1].std(ddof=1) / math.sqrt(members)),
                    "cpu_s": cpu})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--steps-per-collision", type=float, nargs="+",
                    default=[10, 14, 20, 28, 40, 57, 80, 113, 160])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.1, 1.0, 10.0])
    ap.add_argument("--target", type=float, default=1e-4, help="e error for the cost ratio")
    ap.add_argument("--throughput", default=None, help="dem_throughput.py JSON (rates)")
    ap.add_argument("--chute", action="store_true", help="also the chute observable (collide)")
    ap.add_argument("--no-lammps", action="store_true")
    args = ap.parse_args(argv)

    from collide.export import find_lmp

    ks = list(args.steps_per_collision)
    res = {"load_before": loadavg(), "steps_per_collision": ks, "speeds": args.speeds,
           "target_e_error": args.target}
    c_err, ref = collide_e_errors(args.speeds, ks)
    res["e_reference"] = {str(v): e for v, e in ref.items()}
    res["collide_e_error"] = {str(v): e for v, e in c_err.items()}
    use_lammps = not args.no_lammps and find_lmp() is not None
    if use_lammps:
        l_err = lammps_e_errors(args.speeds, ks, ref)
        res["lammps_e_error"] = {str(v): e for v, e in l_err.items()}
    # worst over speeds: the error a user of the default scene gets
    worst_c = np.max([c_err[v] for v in args.speeds], axis=0)
    res["collide_worst"] = worst_c.tolist()
    res["collide_k_at_target"] = k_at_error(ks, worst_c, args.target)
    # second order: C = err * k^2 over the asymptotic range (k >= 40)
    big = [i for i, k in enumerate(ks) if k >= 40]
    res["collide_error_constant"] = float(max(worst_c[i] * ks[i] ** 2 for i in big)) if big \
        else None
    print(f"collide: worst e error over v and phase: " + ", ".join(
        f"k={k:g}: {e:.2e}" for k, e in zip(ks, worst_c)))
    print(f"collide: k at e error {args.target:g}: {res['collide_k_at_target']}; "
          f"max err*k^2 (k >= 40) = {res['collide_error_constant']}")
    if use_lammps:
        worst_l = np.max([l_err[v] for v in args.speeds], axis=0)
        res["lammps_worst"] = worst_l.tolist()
        res["lammps_k_at_target"] = k_at_error(ks, worst_l, args.target)
        print("LAMMPS: worst e error over v: " + ", ".join(
            f"k={k:g}: {e:.2e}" for k, e in zip(ks, worst_l)))
        print(f"LAMMPS: k at e error {args.target:g}: {res['lammps_k_at_target']}")
    rates = None
    if args.throughput and Path(args.throughput).exists():
        tp = json.loads(Path(args.throughput).read_text())
        row = next(r for r in tp["sizes"] if r["n"] == 1000)
        if "lammps_rate_cpu" in row:
            rates = {"collide": row["collide_rate_cpu"], "lammps": row["lammps_rate_cpu"],
                     "source": args.throughput, "load": row.get("load")}
    if rates:
        res["rates_cpu_n1000"] = rates
        ratio_dt = rates["collide"] / rates["lammps"]
        res["cost_ratio_equal_dt"] = ratio_dt
        if use_lammps and res["collide_k_at_target"] and res["lammps_k_at_target"]:
            res["cost_ratio_equal_error"] = ratio_dt * res["lammps_k_at_target"] \
                / res["collide_k_at_target"]
        print(f"LAMMPS cost / collide cost: {ratio_dt:.2f} at equal dt, "
              f"{res.get('cost_ratio_equal_error', float('nan')):.2f} at e error {args.target:g}")
    if args.chute:
        ck = [20, 30, 50, 80]
        res["chute"] = chute_observable(ck)
        ref_c = res["chute"][-1]
        for r in res["chute"]:
            r["ke_error"] = abs(r["ke_per_mass"] - ref_c["ke_per_mass"])
            r["height_error"] = abs(r["mean_height"] - ref_c["mean_height"])
        print("chute (collide): " + ", ".join(
            f"k={r['k']}: dKE {r['ke_error']:.2e} (se {r['ke_se']:.1e}), dh "
            f"{r['height_error']:.2e} (se {r['height_se']:.1e})" for r in res["chute"]))
    res["load_after"] = loadavg()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "dem_work_precision.json").write_text(json.dumps(res, indent=1))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.6))
        N = 1000
        from collide.dem import chute_scene, collision_time
        tau = collision_time(chute_scene())
        for name, errs, key in (("collide", worst_c, "collide"),
                                ("LAMMPS", res.get("lammps_worst"), "lammps")):
            if errs is None:
                continue
            x = np.asarray(ks, float)
            if rates:  # CPU s per simulated s of the 1000-sphere chute
                x = N * x / tau / rates[key]
            ax.loglog(x, errs, "o-", label=name)
        ax.axhline(args.target, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel("CPU s per simulated s, 1000-sphere chute" if rates
                      else "steps per collision")
        ax.set_ylabel("|e - e_ref| (worst over v, phase)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "dem_work_precision.png", dpi=150)
    except ImportError:
        pass
    return res


if __name__ == "__main__":
    main()
