"""DEM throughput: collide's numba kernel against LAMMPS on the same chute, per core.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_throughput.py [--sizes 1000 4000 16000 64000]
        [--collide-only 1000000] [--steps 20000] [--repeats 3] [--threads 2]
        [--no-lammps] [--json out.json]

The paper's chute (``chute_scene``, Table I, slope 15 degrees, 1000 spheres on
10 m) is released and settled with collide for ``--settle`` simulated seconds
(dense, flowing). Wider chutes of the same depth are that settled chute tiled
along the flow, k copies side by side (N = 1000 k, length 10 k m, the base tiled
with it): every size times the same dense flowing state. Each engine then runs
the same number of steps at the same dt:

- collide: ``collide.dem.advance`` from a state that carries its neighbour list
  (after a warm-up call), serial and with ``--threads`` numba threads;
- LAMMPS: the deck of ``collide.export.lammps(scene, folder)`` (``pair_style
  granular``, ``hertz/material``, ``damping viscoelastic`` with eta_n0 per size
  class, ``tangential linear_nohistory``, ``limit_damping``, ``fix nve/sphere``,
  ``fix enforce2d``), serial ``lmp``, timed by its ``Loop time`` (times its
  "% CPU use" for CPU time). LAMMPS at its best: the first round tries the
  neighbour skin at 0.5x, 1x and 2x the scene's (``neighbor``), ``atom_modify
  sort`` every 100 and 1000 steps, and ``newton on``/``off``, and keeps the
  fastest for the timed rounds (printed and in the JSON).

Threads use numba's default threading layer (OpenMP here; ``NUMBA_THREADING_LAYER``
overrides it, and the layer used is in the JSON). Measured on an idle machine at
N = 64 000: OpenMP 1.8-2.1x over serial, at 10^6 1.9-2.3x (session 12), workqueue 1.0x (session 3: its
threads sleep between the two parallel regions of every step and take longer to wake
than the region lasts). Under
load OpenMP's spin-waiting costs CPU time, so the CPU time of the threaded run against
the serial one (its parallel efficiency) is printed too.

Memory. Before timing, a STREAM-like triad (a = b + 1.5 c) measures the bandwidth of
one core and of two threads for working sets of 6, 96 and 384 MB (into the JSON): the
kernel's step streams its per-sphere arrays once, so where they outgrow the caches its
rate is bounded by bytes per sphere-step over this bandwidth, and two threads gain only
as much as the bandwidth does.

Rounds are interleaved (collide serial, collide threads, LAMMPS, then again), and
the median of ``--repeats`` rounds counts; the ratio printed is the median of the
rounds' own ratios (this machine's noise comes in bursts of seconds that slow both
engines of a round alike: the rates of one size spread by up to 1.5x, the ratios
less). Speeds are mobile-sphere steps per CPU
second (``time.process_time``; the base, about 10 % more spheres, is not
integrated by either engine); with threads, per wall second and per CPU second.
The machine's load (``/proc/loadavg``) before and after is in the JSON. Timings
are printed, never asserted. Sizes in ``--collide-only`` run collide only (the
LAMMPS deck of a million spheres takes longer to write than to time).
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

import numba
import numpy as np

from collide.dem import advance, chute_scene, initial_state, suggest_timestep

_COMPILE_SNIPPET = """
import time
t0 = time.perf_counter()
import numba
from collide.dem import chute_scene, initial_state, advance, suggest_timestep
@numba.njit(cache=True)
def trivial(x):
    return x + 1.0
s = chute_scene()
t1 = time.perf_counter()
trivial(1.0)  # numba's own first use of a cached function (its floor)
t2 = time.perf_counter()
st = initial_state(s)
advance(s, st, 1, suggest_timestep(s))
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def loadavg() -> str:
    try:
        return Path("/proc/loadavg").read_text().strip()
    except OSError:
        return "unknown"


def compile_times() -> dict:
    """Seconds from import to the first step of the default scene in a fresh process:
    cold (empty numba cache) and cached, wall and the child's CPU time."""
    import resource

    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        script = Path(cache) / "first_step.py"  # (numba caches functions of files only)
        script.write_text(_COMPILE_SNIPPET)
        for label in ("cold", "cached"):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            res = subprocess.run([sys.executable, str(script)], env=env,
                                 capture_output=True, text=True, check=True)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            setup, floor, first = map(float, res.stdout.split())
            out[label] = {"import_s": setup, "numba_first_use_s": floor, "first_step_s": first,
                          "process_cpu_s": (r1.ru_utime - r0.ru_utime)
                          + (r1.ru_stime - r0.ru_stime)}
    return out


@numba.njit(cache=True)
def _triad_range(a, b, c, lo, hi, reps):
    # (unsigned bounds: no wraparound of negative indices, so LLVM vectorizes the loop
    # whether lo is a constant 0 or known at run time only)
    for _ in range(reps):
        for i in range(np.uint64(lo), np.uint64(hi)):
            a[i] = b[i] + 1.5 * c[i]


@numba.njit(parallel=True, cache=True)
def _triad_threads(a, b, c, reps):
    n = a.size
    for t in numba.prange(2):
        _triad_range(a, b, c, t * n // 2, (t + 1) * n // 2, reps)


@numba.njit(cache=True)
def _triad(a, b, c, reps):
    _triad_range(a, b, c, 0, a.size, reps)


def bandwidth() -> list[dict]:
    """Triad bandwidth [GB/s] (24 bytes per element), one core and two threads, for
    working sets of 6, 96 and 384 MB (medians of 3). Both run the same compiled loop
    (:func:`_triad_range`). Until session 10 the threads' loop started at an index known
    at run time only, so numba checked every index for wraparound and LLVM did not
    vectorize it, while the one-core loop started at 0 and was vectorized: 6 MB gave
    53-74 GB/s on one core against 22-40 on two threads, a comparison of code, not of
    the machine."""
    out = []
    for n in (256_000, 4_000_000, 16_000_000):
        a, b, c = np.zeros(n), np.ones(n), np.ones(n)
        reps = max(1, int(2e8 // n))
        _triad(a, b, c, 1)
        _triad_threads(a, b, c, 1)
        one, two = [], []
        for _ in range(3):
            for f, acc in ((_triad, one), (_triad_threads, two)):
                t0 = time.perf_counter()
                f(a, b, c, reps)
                acc.append(24e-9 * n * reps / (time.perf_counter() - t0))
        out.append({"megabytes": 24 * n / 1e6, "one_core_GBps": float(np.median(one)),
                    "two_threads_GBps": float(np.median(two))})
    return out


def settled_base(settle: float):
    """The 1000-sphere chute after ``settle`` simulated seconds, and dt."""
    s = chute_scene(n_particles=1000, length=10.0)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), int(round(settle / dt)), dt)
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins,
                     dt=dt), dt


def tiled(scene, copies: int):
    """``copies`` copies of a chute side by side along the flow (same depth)."""
    if copies == 1:
        return scene
    L = scene.length
    shift = (np.arange(copies) * L)[:, None, None] * np.array([1.0, 0.0])

    def tile(a):
        return np.concatenate(a[None] + shift) if a.ndim == 2 else np.tile(a, copies)

    return scene.replace(positions=tile(scene.positions), velocities=np.tile(scene.velocities,
                         (copies, 1)), spins=np.tile(scene.spins, copies),
                         radii=np.tile(scene.radii, copies),
                         base_positions=tile(scene.base_positions),
                         base_radii=np.tile(scene.base_radii, copies), length=L * copies)


def state_bytes(state) -> int:
    return sum(v.nbytes for v in state.as_dict().values() if isinstance(v, np.ndarray))


def kernel_bytes(scene, state, threads) -> int:
    """Bytes of the kernel's working arrays in one call (record, list, scratch)."""
    from collide.dem.simulate import Arrays, _kernel

    k, nbr, _ = _kernel(scene, Arrays.of(scene), state)
    N = scene.n + scene.n_base
    # scratch: predicted velocities and spins (3 floats), one force accumulator per
    # thread (3 floats); per list entry kappa and the periodic shift (8 + 8 bytes), its row
    # and the touching list (4 + 4)
    return sum(a.nbytes for a in k) + nbr.nbytes + 3 * N * 8 * (1 + threads) + 24 * nbr.size


def time_collide(scene, st, dt, steps, threads):
    c0, t0 = time.process_time(), time.perf_counter()
    advance(scene, st, steps, dt, threads=threads)
    return time.perf_counter() - t0, time.process_time() - c0


_LAMMPS_VARIANTS = {
    "deck": {},
    "skin x0.5": {"skin": 0.5},
    "skin x2": {"skin": 2.0},
    "sort 100": {"sort": 100},
    "newton off": {"newton": "off"},
}


def _lammps_variant(folder: Path, scene, var: dict):
    from collide.export.scene_deck import DECK

    deck_path = folder / DECK
    text = deck_path.read_text()
    if "skin" in var:
        text = re.sub(r"^neighbor\s+(\S+) bin", lambda m: f"neighbor        "
                      f"{float(m.group(1)) * var['skin']:.17g} bin", text, flags=re.M)
    extra = []
    if "sort" in var:
        extra.append(f"atom_modify     sort {var['sort']} "
                     f"{float(scene.skin + 2 * scene.radii.max()):.17g}")
    if "newton" in var:
        extra.append(f"newton          {var['newton']}")
    if extra:  # before read_data
        text = re.sub(r"^read_data", "\n".join(extra) + "\nread_data", text, count=1, flags=re.M)
    deck_path.write_text(text)


def time_lammps(scene, dt, steps, workdir, variant="deck"):
    from collide.export import lammps, run_lammps

    s = scene.replace(output_interval=steps * dt)  # dumps at the start and the end only
    exp = lammps(s, Path(workdir) / f"n{scene.n}", duration=steps * dt, dt=dt)
    _lammps_variant(exp.folder, scene, _LAMMPS_VARIANTS[variant])
    run = run_lammps(exp.folder)
    if run.steps != exp.n_steps:
        raise RuntimeError(f"LAMMPS ran {run.steps} steps, expected {exp.n_steps}")
    use = re.search(r"([\d.]+)% CPU use", run.log)
    info = {"dt": exp.dt, "n_steps": exp.n_steps, "size_classes": exp.n_classes,
            "A_error": exp.a_error}
    return run.loop_time, run.loop_time * (float(use.group(1)) / 100 if use else 1.0), info


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 4000, 16000, 64000],
                   help="multiples of 1000, timed for collide and LAMMPS")
    p.add_argument("--collide-only", type=int, nargs="*", default=[],
                   help="multiples of 1000, timed for collide only")
    p.add_argument("--steps", type=int, default=20000, help="steps at N = 1000 (fewer for "
                   "larger N: the same sphere-steps, at least 100)")
    p.add_argument("--settle", type=float, default=0.5, help="simulated seconds of settling")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=2, help="threads of the parallel kernel "
                   "(0: serial only)")
    p.add_argument("--no-lammps", action="store_true")
    p.add_argument("--no-compile", action="store_true", help="skip the compile-time measurement")
    p.add_argument("--json", default=None, help="also write the results here")
    args = p.parse_args(argv)

    from collide.export import find_lmp

    use_lammps = not args.no_lammps and find_lmp() is not None
    results = {"omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
               "numba_threading_layer_env": os.environ.get("NUMBA_THREADING_LAYER"),
               "load_before": loadavg(),
               "cpus": os.cpu_count(), "sizes": []}
    results["bandwidth"] = bw = bandwidth()
    results["numba_threading_layer"] = numba.threading_layer()
    print("triad bandwidth, GB/s (one core / two threads, layer "
          f"{results['numba_threading_layer']}): " + ", ".join(
              f"{r['megabytes']:.0f} MB {r['one_core_GBps']:.1f}/{r['two_threads_GBps']:.1f}"
              for r in bw), flush=True)
    if not args.no_compile:
        results["compile"] = c = compile_times()
        for k in ("cold", "cached"):
            print(f"compile ({k}{', empty numba cache' if k == 'cold' else ''}): import "
                  f"{c[k]['import_s']:.2f} s, numba's first use of a trivial cached function "
                  f"{c[k]['numba_first_use_s']:.2f} s, then list + forces + first step of the "
                  f"default scene {c[k]['first_step_s']:.2f} s (process CPU "
                  f"{c[k]['process_cpu_s']:.2f} s)", flush=True)
    base, dt = settled_base(args.settle)
    print(f"settled 1000-sphere chute, dt = {dt:.4g} s; load {loadavg()}", flush=True)
    hdr = (f"{'N':>8} {'steps':>6} | {'collide':>9} {'/N=1e3':>6} {'LAMMPS':>9} {'ratio':>6} | "
           f"{'threads':>9} {'wall x':>6} {'cpu':>9} | bytes/sphere")
    print("mobile-sphere steps per CPU second (medians); ratio: LAMMPS CPU time / collide's, "
          "the median of the rounds' ratios; threads: per wall second, speed-up over serial "
          "wall, per CPU second\n" + hdr, flush=True)
    sizes = [(n, True) for n in args.sizes] + [(n, False) for n in args.collide_only]
    with tempfile.TemporaryDirectory() as work:
        for n, with_lammps in sizes:
            scene = tiled(base, n // 1000)
            steps = max(100, int(args.steps * 1000 / n))
            st = initial_state(scene)
            st = advance(scene, st, 10, dt)  # warm-up; the state carries its list
            if args.threads >= 2:
                advance(scene, st, 2, dt, threads=args.threads)
            row = {"n": scene.n, "n_base": scene.n_base, "steps": steps, "dt": dt,
                   "state_bytes_per_sphere": state_bytes(st) / scene.n,
                   "kernel_bytes_per_sphere": kernel_bytes(scene, st, max(args.threads, 1))
                   / scene.n, "load": loadavg()}
            serial, par, lam = [], [], []
            variant = "deck"
            if use_lammps and with_lammps:  # LAMMPS at its best: try the settings once
                trial = {}
                for v in _LAMMPS_VARIANTS:
                    trial[v] = time_lammps(scene, dt, max(50, steps // 4), work, v)[1]
                variant = min(trial, key=trial.get)
                row["lammps_variants_cpu_s"] = trial
                row["lammps_variant"] = variant
            for _ in range(args.repeats):
                serial.append(time_collide(scene, st, dt, steps, 1))
                if args.threads >= 2:
                    par.append(time_collide(scene, st, dt, steps, args.threads))
                if use_lammps and with_lammps:
                    wall, cpu, info = time_lammps(scene, dt, steps, work, variant)
                    lam.append((wall, cpu))
                    row["lammps"] = info
            rate = lambda t: scene.n * steps / t  # noqa: E731
            ser_cpu = float(np.median([c for _, c in serial]))
            ser_wall = float(np.median([w for w, _ in serial]))
            row.update(collide_cpu_s=ser_cpu, collide_wall_s=ser_wall,
                       collide_rate_cpu=rate(ser_cpu), collide_rate_wall=rate(ser_wall),
                       collide_cpu_s_all=[c for _, c in serial])
            first = results["sizes"][0]["collide_rate_cpu"] if results["sizes"] else rate(ser_cpu)
            row["collide_rate_vs_first"] = rate(ser_cpu) / first
            line = (f"{scene.n:>8} {steps:>6} | {rate(ser_cpu):>9.3g} "
                    f"{row['collide_rate_vs_first']:>6.2f} ")
            if lam:
                lam_cpu = float(np.median([c for _, c in lam]))
                # the ratio of each round (side by side: a burst of the machine's noise
                # slows both engines of a round alike), and its median over the rounds
                rounds = [lc / sc for (_, sc), (_, lc) in zip(serial, lam)]
                row.update(lammps_cpu_s=lam_cpu, lammps_rate_cpu=rate(lam_cpu),
                           ratio_cpu=lam_cpu / ser_cpu, lammps_cpu_s_all=[c for _, c in lam],
                           ratio_cpu_rounds=rounds,
                           ratio_cpu_median_of_rounds=float(np.median(rounds)))
                line += f"{rate(lam_cpu):>9.3g} {float(np.median(rounds)):>6.2f} | "
            else:
                line += f"{'-':>9} {'-':>6} | "
            if par:
                pw = float(np.median([w for w, _ in par]))
                pc = float(np.median([c for _, c in par]))
                row.update(threads=args.threads, parallel_wall_s=pw, parallel_cpu_s=pc,
                           parallel_rate_wall=rate(pw), parallel_rate_cpu=rate(pc),
                           parallel_speedup_wall=ser_wall / pw)
                line += f"{rate(pw):>9.3g} {ser_wall / pw:>6.2f} {rate(pc):>9.3g} | "
            else:
                line += f"{'-':>9} {'-':>6} {'-':>9} | "
            line += (f"{row['state_bytes_per_sphere']:.0f} state, "
                     f"{row['kernel_bytes_per_sphere']:.0f} kernel")
            if lam:
                line += f"  (LAMMPS: {variant})"
            results["sizes"].append(row)
            print(line, flush=True)
            if args.json:
                Path(args.json).write_text(json.dumps(results, indent=1))
    results["load_after"] = loadavg()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()
