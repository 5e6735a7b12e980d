"""``collide export lammps`` and ``collide lammps-run``: scale out on LAMMPS.

::

    collide export lammps --scene chute --alpha 0.0625 --out runs/lammps_a1_16
    collide lammps-run runs/lammps_a1_16 --np 2
    collide lammps-run runs/lammps_a1_16 --no-run --profile

The first builds ``chute_scene``, scales it and writes the deck; the second runs ``lmp``
(or ``mpirun -np N lmp``) in the folder and stores the dump as a collide results folder;
the third prints the time-averaged density profile, computed by
:mod:`collide.dem.observe`, the same code as for our own runs.
"""

from __future__ import annotations

from . import print_json
from ..errors import InputError

SCENES = ("chute",)


def register(sub):
    p = sub.add_parser("export", help="write a collide scene as a run for another engine")
    engines = p.add_subparsers(dest="engine", required=True)
    q = engines.add_parser("lammps", help="a LAMMPS input deck and data file (pair granular)")
    q.add_argument("--scene", default="chute", help="scene to build: chute (chute_scene)")
    q.add_argument("--alpha", type=float, default=None,
                   help="scale all lengths by alpha (faithfully, Table II) before export")
    q.add_argument("--naive", action="store_true",
                   help="with --alpha: scale naively (geometry and times only, same material)")
    q.add_argument("--out", required=True, help="folder for in.lammps, data.lammps, ...")
    q.add_argument("--particles", "--n-particles", dest="n_particles", type=int, default=1000,
                   help="mobile spheres (default 1000)")
    q.add_argument("--duration", type=float, default=None,
                   help="simulated time [s] of the original scene (scaled with it); "
                        "default the scene's")
    q.add_argument("--output-interval", type=float, default=None,
                   help="time between dumps [s] of the original scene (scaled with it)")
    q.add_argument("--seed", type=int, default=0, help="seed of chute_scene")
    q.add_argument("--tolerance", type=float, default=0.01,
                   help="bound on the error of the effective A from size classes (default 0.01)")
    q.add_argument("--json", action="store_true", help="machine-readable output")
    q.set_defaults(func=run_export)

    r = sub.add_parser("lammps-run", help="run an exported LAMMPS deck (needs lmp)")
    r.add_argument("folder", help="folder written by `collide export lammps`")
    r.add_argument("--np", type=int, default=1, help="MPI ranks (mpirun -np N lmp)")
    r.add_argument("--lmp", default=None, help="LAMMPS executable (default: lmp)")
    r.add_argument("--profile", action="store_true",
                   help="print the density profile averaged over the second half of the run")
    r.add_argument("--no-run", action="store_true",
                   help="do not run: read the finished run in the folder (with --profile)")
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=run_lammps_cli)


def build_scene(name, alpha=None, naive=False, n_particles=1000, duration=None,
                output_interval=None, seed=0):
    """The named scene, optionally scaled (the faces hold no physics: this only calls)."""
    from .. import _validate as check
    from ..dem import chute_scene
    from ..scaling import naive_scale, scale

    check.choice("scene", name, SCENES)
    if naive and alpha is None:
        raise InputError("naive = True is invalid without --alpha: give the scale factor")
    kw = {}
    if duration is not None:
        kw["duration"] = check.positive("duration", duration)
    if output_interval is not None:
        kw["output_interval"] = check.positive("output_interval", output_interval)
    scene = chute_scene(n_particles=n_particles, seed=seed, **kw)
    if alpha is not None:
        alpha = check.positive("alpha", alpha)
        scene = (naive_scale if naive else scale)(scene, alpha)
        if naive:  # the collision time of a naive scene does not scale as sqrt(alpha)
            scene = scene.replace(dt=None)
    return scene


def run_export(args):
    from ..export import lammps

    scene = build_scene(args.scene, args.alpha, args.naive, args.n_particles, args.duration,
                        args.output_interval, args.seed)
    ex = lammps(scene, args.out, tolerance=args.tolerance)
    out = {"folder": str(ex.folder), "deck": str(ex.deck), "n_free": scene.n,
           "n_base": scene.n_base, "size_classes": ex.n_classes, "a_error": ex.a_error,
           "x_gamma": ex.x_gamma, "tangential_overlap": ex.tangential_overlap, "dt": ex.dt,
           "n_steps": ex.n_steps, "output_every": ex.output_every}
    if args.json:
        print_json(out)
        return 0
    print(f"wrote {ex.deck} ({scene.n} + {scene.n_base} base spheres, {ex.n_steps} steps of "
          f"{ex.dt:.4g} s)")
    print(f"  {ex.n_classes} size classes: effective A within {ex.a_error:.2%} of A")
    print(f"  tangential: linear_nohistory, gamma_t matched at overlap "
          f"{ex.tangential_overlap:.3g} m (x_gamma = {ex.x_gamma:.4g})")
    print(f"run it: collide lammps-run {args.out}   (or: cd {args.out} && lmp -in in.lammps)")
    return 0


def run_lammps_cli(args):
    from pathlib import Path

    from ..export import density_profile_of, lammps_frames, run_lammps, write_results

    folder = Path(args.folder)
    if args.no_run and not args.profile:
        raise InputError("no_run = True is invalid without --profile: there is nothing to do")
    if not (folder / "in.lammps").is_file():
        raise InputError(f"folder = {args.folder!r} is invalid: it holds no in.lammps "
                         "(write one with `collide export lammps`)")
    out = {"folder": str(folder), "log": str(folder / "log.lammps")}
    if args.no_run:
        if not (folder / "traj.lammpstrj").is_file():
            raise InputError(f"folder = {args.folder!r} is invalid with --no-run: it holds no "
                             "finished run (traj.lammpstrj); run `collide lammps-run` first")
    else:
        res = run_lammps(folder, np=args.np, lmp=args.lmp)
        write_results(folder)  # frames/ and series.npz: collide.dem.observe reads the folder
        out.update(command=" ".join(res.command), loop_time=res.loop_time, steps=res.steps)
    if args.profile:
        prof = density_profile_of(lammps_frames(folder))
        out["profile"] = {"height": prof.height, "solid_fraction": prof.solid_fraction,
                          "n_frames": prof.n_frames}
    if args.json:
        print_json(out)
        return 0
    if not args.no_run:
        print(f"LAMMPS: {out['steps']} steps, loop time {out['loop_time']:.3f} s "
              f"({out['command']})")
        print(f"results folder: {folder} (frames/, series.npz; collide.dem.observe reads it)")
    if args.profile:
        prof = out["profile"]
        print(f"density profile, second half of the run ({prof['n_frames']} frames):")
        print("  height [m]   solid fraction")
        for h, phi in zip(prof["height"], prof["solid_fraction"]):
            print(f"  {h:10.4g}   {phi:.4f}")
    return 0
