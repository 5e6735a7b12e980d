"""``collide chute``: run the paper's chute, original or scaled, into a resumable folder."""

from __future__ import annotations

from . import print_json


def register(sub):
    p = sub.add_parser("chute", help="run the inclined-plane flow of the paper (2D DEM)")
    p.add_argument("--alpha", type=float, default=None,
                   help="length scale factor alpha > 0 (default: the original system)")
    p.add_argument("--naive", action="store_true",
                   help="with --alpha: scale lengths only and keep the material (incorrect "
                        "scaling)")
    p.add_argument("--particles", type=int, default=1000, help="mobile spheres (default 1000)")
    p.add_argument("--duration", type=float, default=20.0,
                   help="simulated time of the ORIGINAL system [s] (default 20); the scaled "
                        "run lasts sqrt(alpha) times as long")
    p.add_argument("--output-interval", type=float, default=0.1,
                   help="time between frames, original system [s] (default 0.1)")
    p.add_argument("--checkpoint-interval", type=float, default=2.0,
                   help="time between checkpoints, original system [s] (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial scene")
    p.add_argument("--out", default=None,
                   help="results folder (default runs/chute_a<alpha>[_naive]_n<N>); "
                        "a folder with a checkpoint resumes")
    p.add_argument("--dt", type=float, default=None,
                   help="time step [s] of the run as simulated (the scaled system's own "
                        "time); default: the largest step <= suggest_timestep (tau_c/38, a "
                        "1e-4 error in e) that divides the output interval")
    p.add_argument("--force", action="store_true",
                   help="with --dt: run even if dt > tau_c/20 (the run is still watched: a "
                        "failure check stops it, exit 3)")
    p.add_argument("--frame-every", type=int, default=1,
                   help="keep a frame at every K-th output only (default 1; a frame takes 40 "
                        "bytes per sphere)")
    p.add_argument("--threads", type=int, default=1,
                   help="threads of the DEM kernel (default 1, serial)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=run)


def run(args):
    import math

    from .. import _validate as check
    from ..dem import chute_scene, run as run_scene, summary
    from ..errors import InputError
    from ..scaling import naive_scale, scale

    if args.naive and args.alpha is None:
        raise InputError("naive = True is invalid without --alpha: give the scale factor")
    if args.force and args.dt is None:
        raise InputError("force = True is invalid without --dt: the default step is always safe")
    alpha = 1.0 if args.alpha is None else check.positive("alpha", args.alpha)
    duration = check.positive("duration", args.duration)
    interval = check.positive("output_interval", args.output_interval)
    if interval > duration:
        raise InputError(f"output_interval = {interval!r} is invalid: must be <= duration = "
                         f"{duration!r} s")
    ckpt = check.nonnegative("checkpoint_interval", args.checkpoint_interval)
    dt = None if args.dt is None else check.positive("dt", args.dt)
    base = chute_scene(n_particles=args.particles, seed=args.seed, duration=duration,
                       output_interval=interval, checkpoint_interval=ckpt)
    scaled = args.alpha is not None
    scene = (naive_scale if args.naive else scale)(base, alpha) if scaled else base
    # dt = None: suggest_timestep on the scaled scene (safe for naive scaling too)
    scene = scene.replace(dt=None, name=f"chute alpha={alpha:g}{' naive' if args.naive else ''}")
    out = args.out if args.out is not None else f"runs/chute_a{alpha:g}{'_naive' if args.naive else ''}_n{args.particles}"
    result = run_scene(scene, out=out, dt=dt, force=args.force, progress=not args.no_progress,
                       frame_every=args.frame_every, threads=args.threads)
    info = summary(result)
    info.update(alpha=alpha, naive=bool(args.naive), time_factor=math.sqrt(alpha),
                original_duration=duration)
    if args.json:
        print_json(info)
        return 0
    st = info["steady_state"]
    print(f"{scene.name}: {scene.n} spheres, {scene.n_base} base spheres, dt = {result.dt:.3e} s")
    print(f"  t = {info['time']:.4g} s ({info['steps']} steps"
          + (f", resumed from t = {info['resumed_from']:.4g} s" if info["resumed_from"] else "")
          + f"), {info['particle_steps_per_second']:.3g} particle-steps/s")
    print(f"  kinetic energy {info['final_kinetic_energy']:.4g} J, granular temperature "
          f"{info['final_temperature']:.4g} m^2/s^2, mean v_x {info['final_mean_vx']:.4g} m/s")
    if st is not None:
        print(f"  steady state over the last {st['window']:.3g} s: "
              f"{'yes' if st['steady'] else 'no'} (kinetic-energy trend {st['trend']:.3g} J, "
              f"noise {st['noise']:.3g} J)")
    print(f"  results in {out}")
    return 0
