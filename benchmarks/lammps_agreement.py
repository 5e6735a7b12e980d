"""Agreement of collide's DEM and LAMMPS on the paper's 1000-sphere chute (issue 6).

Runs, for the same simulated time and the same time step:

- ``ours``: :func:`collide.dem.run` on :func:`collide.dem.chute_scene`;
- ``lammps``: the same scene exported with :func:`collide.export.lammps` and run by ``lmp``;
- ``lammps_a1_16``, ``lammps_a16``: the faithfully scaled scenes (alpha = 1/16, 16, Table I);
- with ``--naive``: the naively scaled ones too (which must *not* collapse).

and compares the time-averaged density (solid fraction) profiles over
[t_avg, duration] (heights / alpha, times / sqrt(alpha)). The statistical noise of a
profile is the spread between ``--windows`` consecutive time windows (standard error
of the mean; :func:`collide.export.profile_noise`); two profiles agree where
|delta phi| <= 3 sigma, sigma combining both runs' noise in quadrature.

Writes ``<out>/agreement.json`` and ``<out>/agreement.png``. Runs are kept in
``<out>/runs/`` (our DEM resumes; a finished LAMMPS run is only read back).

    python benchmarks/lammps_agreement.py                 # ~10 min on 2 cores
    python benchmarks/lammps_agreement.py --quick         # 200 spheres, ~1 min
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def compare(a, b):
    """Agreement numbers of two (z, phi, sigma) profiles on the same bins."""
    z, pa, sa = a
    _, pb, sb = b
    sigma = np.hypot(sa, sb)
    body = (pa + pb) > 0.1  # bins inside the flow
    d = (pa - pb)[body]
    zs = np.abs(d) / np.maximum(sigma[body], 1e-4)
    return {"bins": int(body.sum()), "rms_dphi": float(np.sqrt(np.mean(d**2))),
            "max_abs_dphi": float(np.abs(d).max()),
            "median_sigma": float(np.median(sigma[body])),
            "frac_within_2sigma": float(np.mean(zs <= 2)),
            "frac_within_3sigma": float(np.mean(zs <= 3)),
            "mean_z2": float(np.mean(zs**2))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="mobile spheres")
    ap.add_argument("--length", type=float, default=10.0, help="plane length [m]")
    ap.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    ap.add_argument("--t-avg", type=float, default=10.0, help="start of the averaging [s]")
    ap.add_argument("--windows", type=int, default=5, help="time windows for the noise")
    ap.add_argument("--steps-per-collision", type=float, default=24.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--np", type=int, default=1, help="MPI ranks for LAMMPS")
    ap.add_argument("--naive", action="store_true", help="also run the naively scaled scenes")
    ap.add_argument("--quick", action="store_true", help="200 spheres on 2 m, 6 s, avg from 2 s")
    ap.add_argument("--out", default=str(HERE / "out" / "lammps_agreement"))
    args = ap.parse_args(argv)
    if args.quick:
        args.n, args.length, args.duration, args.t_avg = 200, 2.0, 6.0, 2.0

    from collide.dem import chute_scene, run, suggest_timestep
    from collide.export import lammps, lammps_frames, profile_noise, run_lammps, write_results
    from collide.scaling import naive_scale, scale

    out = Path(args.out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    base = chute_scene(args.n, length=args.length, seed=args.seed, duration=args.duration,
                       output_interval=0.1, checkpoint_interval=5.0)
    base = base.replace(dt=suggest_timestep(base, args.steps_per_collision))
    cases = {"lammps": (1.0, base), "lammps_a1_16": (1 / 16, scale(base, 1 / 16)),
             "lammps_a16": (16.0, scale(base, 16.0))}
    if args.naive:
        for a, key in ((1 / 16, "naive_a1_16"), (16.0, "naive_a16")):
            sc = naive_scale(base, a).replace(dt=None)
            sc = sc.replace(dt=suggest_timestep(sc, args.steps_per_collision))
            cases["lammps_" + key] = (a, sc)

    r = float(np.mean(base.radii))
    bin_width, height = 0.4 * r, None
    records, frames = {}, {}
    for key, (alpha, sc) in cases.items():
        folder = out / "runs" / key
        done = folder / "frames" / "frames_00000.npz"
        t0 = time.perf_counter()
        ex = lammps(sc, folder)
        digest = hashlib.sha256((folder / "in.lammps").read_bytes()
                                + (folder / "data.lammps").read_bytes()).hexdigest()
        old = json.loads((folder / "bench.json").read_text()) \
            if (folder / "bench.json").exists() else {}
        if done.exists() and old.get("deck_sha256") == digest:
            records[key] = old
        else:
            res = run_lammps(folder, np=args.np)
            write_results(folder)
            records[key] = {"loop_time_s": res.loop_time, "steps": res.steps,
                            "deck_sha256": digest}
        records[key].update(alpha=alpha, dt=ex.dt, n_classes=ex.n_classes, a_error=ex.a_error,
                            wall_s=time.perf_counter() - t0)
        (folder / "bench.json").write_text(json.dumps(records[key]))
        frames[key] = (alpha, lammps_frames(folder))
        print(key, records[key], flush=True)
    t0 = time.perf_counter()
    # the same step as the LAMMPS run (the export makes it divide the output interval)
    res = run(base, out=out / "runs" / "ours", dt=records["lammps"]["dt"], progress=False)
    records["ours"] = {"alpha": 1.0, "dt": res.dt, "wall_s": time.perf_counter() - t0,
                       "particle_steps_per_second": res.particle_steps_per_second}
    frames["ours"] = (1.0, res.frames)
    print("ours", records["ours"], flush=True)

    # profiles in original units: heights / alpha, times / sqrt(alpha)
    height = 1.2 * max(float(np.max(f.positions[..., 1] / a)) for a, f in frames.values())
    profs = {}
    for key, (alpha, fr) in frames.items():
        z, phi, sig = profile_noise(fr, t_min=args.t_avg * math.sqrt(alpha),
                                    windows=args.windows, bin_width=bin_width * alpha,
                                    height=height * alpha)
        profs[key] = (z / alpha, phi, sig)
    summary = {"parameters": vars(args), "runs": records,
               "noise": f"spread between {args.windows} time windows of [t_avg, duration] "
                        "(standard error of the mean), combined in quadrature",
               "ours_vs_lammps": compare(profs["ours"], profs["lammps"])}
    for key in profs:
        if key.startswith("lammps_"):
            summary[f"{key}_vs_lammps"] = compare(profs[key], profs["lammps"])
    (out / "agreement.json").write_text(json.dumps(summary, indent=1))
    np.savez(out / "profiles.npz", **{f"{k}_{n}": v for k, p in profs.items()
                                      for n, v in zip(("z", "phi", "sigma"), p)})
    print(json.dumps({k: v for k, v in summary.items() if k.endswith("_vs_lammps")}, indent=1))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for key, (z, phi, sig) in profs.items():
            style = "-." if "naive" in key else ("--" if "_a" in key else "-")
            ax.plot(z / (2 * r), phi, style, label=key, lw=2 if key in ("ours", "lammps") else 1)
            ax.fill_between(z / (2 * r), phi - 3 * sig, phi + 3 * sig, alpha=0.15)
        ax.set_xlabel("height above base / mean diameter (scaled back by 1/alpha)")
        ax.set_ylabel("solid fraction")
        ax.set_title(f"{args.n} spheres, avg {args.t_avg:g}-{args.duration:g} s (3 sigma bands)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "agreement.png", dpi=120)
    except ImportError:  # pragma: no cover
        pass
    return summary


if __name__ == "__main__":
    main()
