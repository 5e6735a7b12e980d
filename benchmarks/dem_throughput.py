"""DEM throughput: collide's numba kernel against LAMMPS on the same chute, one core.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_throughput.py [--sizes 1000 4000 16000]
        [--steps 20000] [--repeats 3] [--no-lammps] [--json out.json]

For each size N the paper's chute (``chute_scene``, Table I, slope 15 degrees,
length 10 m per 1000 spheres, so the flow depth stays the same) is first
released and settled with collide for ``--settle`` simulated seconds, so both
engines time the same dense, flowing state. Then the same scene runs for the
same number of steps at the same dt:

- collide: ``collide.dem.advance`` (after a warm-up call; compile time is
  measured apart, in a fresh process with an empty numba cache);
- LAMMPS: the deck of ``collide.export.lammps(scene, folder)`` (``pair_style
  granular``, ``hertz/material``, ``damping viscoelastic`` with eta_n0 per size
  class, ``tangential linear_nohistory``, ``limit_damping``, ``fix nve/sphere``,
  ``fix enforce2d``), serial ``lmp``, timed by its ``Loop time``.

Speeds are mobile-sphere steps per second (the base spheres, about 10 % more
atoms, are not integrated by either engine), in wall time and in CPU time
(ours: ``time.process_time``; LAMMPS: ``Loop time`` times its "% CPU use"):
on a shared machine the CPU-time ratio is the fairer one. The best of
``--repeats`` runs counts for each engine. Timings are printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from collide.dem import advance, chute_scene, initial_state, suggest_timestep

_COMPILE_SNIPPET = """
import time
t0 = time.perf_counter()
from collide.dem import chute_scene, initial_state, advance, suggest_timestep
s = chute_scene(n_particles=200, length=2.0)
st = initial_state(s)
t1 = time.perf_counter()
advance(s, st, 1, suggest_timestep(s))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def compile_times() -> dict:
    """Seconds for the first step of a fresh process: cold (empty numba cache) and cached."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "cached"):
            res = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env,
                                 capture_output=True, text=True, check=True)
            setup, first = map(float, res.stdout.split())
            out[label] = {"import_and_setup_s": setup, "first_step_s": first}
    return out


def settled_scene(n: int, settle: float):
    s = chute_scene(n_particles=n, length=10.0 * n / 1000)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), int(round(settle / dt)), dt)
    flowing = s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins, dt=dt)
    return flowing, dt


def time_collide(scene, dt, steps, repeats):
    st = initial_state(scene)
    advance(scene, st, 10, dt)  # warm-up: load the compiled kernel
    wall, cpu = np.inf, np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        advance(scene, st, steps, dt)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def time_lammps(scene, dt, steps, repeats, workdir):
    from collide.export import lammps, run_lammps

    s = scene.replace(output_interval=steps * dt)  # dumps at the start and the end only
    wall, cpu, info = np.inf, np.inf, None
    for k in range(repeats):
        exp = lammps(s, Path(workdir) / f"n{scene.n}", duration=steps * dt, dt=dt)
        if k == 0:
            info = {"dt": exp.dt, "n_steps": exp.n_steps, "size_classes": exp.n_classes,
                    "A_error": exp.a_error}
        run = run_lammps(exp.folder)
        if run.steps != exp.n_steps:
            raise RuntimeError(f"LAMMPS ran {run.steps} steps, expected {exp.n_steps}")
        use = re.search(r"([\d.]+)% CPU use", run.log)
        wall = min(wall, run.loop_time)
        cpu = min(cpu, run.loop_time * (float(use.group(1)) / 100 if use else 1.0))
    return wall, cpu, info


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 4000, 16000])
    p.add_argument("--steps", type=int, default=20000, help="steps at N = 1000 (fewer for "
                   "larger N, the same particle-steps)")
    p.add_argument("--settle", type=float, default=0.5, help="simulated seconds of settling")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--no-lammps", action="store_true")
    p.add_argument("--no-compile", action="store_true", help="skip the compile-time measurement")
    p.add_argument("--json", default=None, help="also write the results here")
    args = p.parse_args(argv)

    from collide.export import find_lmp

    use_lammps = not args.no_lammps and find_lmp() is not None
    results = {"omp_num_threads": os.environ.get("OMP_NUM_THREADS"), "sizes": []}
    if not args.no_compile:
        results["compile"] = compile_times()
        c = results["compile"]
        for k in ("cold", "cached"):
            print(f"compile ({k}{', empty numba cache' if k == 'cold' else ''}): import + scene + "
                  f"initial forces {c[k]['import_and_setup_s']:.2f} s, first step "
                  f"{c[k]['first_step_s']:.2f} s")
    print("particle-steps per second (mobile spheres), wall time | CPU time")
    print(f"{'N':>6} {'steps':>7} {'dt [s]':>10} {'collide':>9} {'LAMMPS':>9} {'ratio':>6} | "
          f"{'collide':>9} {'LAMMPS':>9} {'ratio':>6}  size classes, A error")
    with tempfile.TemporaryDirectory() as work:
        for n in args.sizes:
            steps = max(200, int(args.steps * 1000 / n))
            scene, dt = settled_scene(n, args.settle)
            ours, ours_cpu = time_collide(scene, dt, steps, args.repeats)
            row = {"n": n, "n_base": scene.n_base, "steps": steps, "dt": dt,
                   "collide_s": ours, "collide_cpu_s": ours_cpu,
                   "collide_particle_steps_per_s": n * steps / ours,
                   "collide_particle_steps_per_cpu_s": n * steps / ours_cpu}
            line = (f"{n:>6} {steps:>7} {dt:>10.3e} {n * steps / ours:>9.3g} ")
            if use_lammps:
                theirs, theirs_cpu, info = time_lammps(scene, dt, steps, args.repeats, work)
                row.update(lammps_s=theirs, lammps_cpu_s=theirs_cpu,
                           lammps_particle_steps_per_s=n * steps / theirs,
                           lammps_particle_steps_per_cpu_s=n * steps / theirs_cpu,
                           ratio=theirs / ours, ratio_cpu=theirs_cpu / ours_cpu, lammps=info)
                line += (f"{n * steps / theirs:>9.3g} {theirs / ours:>6.2f} | "
                         f"{n * steps / ours_cpu:>9.3g} {n * steps / theirs_cpu:>9.3g} "
                         f"{theirs_cpu / ours_cpu:>6.2f}  {info['size_classes']}, "
                         f"{info['A_error']:.1e}")
            else:
                line += f"{'-':>9} {'-':>6} | {n * steps / ours_cpu:>9.3g}"
            results["sizes"].append(row)
            print(line, flush=True)
    if not use_lammps:
        print("LAMMPS (lmp) not found or disabled: only collide was timed")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()
