"""The chute runs behind Fig. 1 and Fig. 2: sizes, scenes, resumable results folders.

The original system is :func:`collide.dem.chute_scene` (the paper's 2D chute: spheres of
mean diameter 10 cm, +-20 % uniform, Table I's material, mu = 0.1, a 15 degree plane,
periodic in x, a rough base of fixed spheres). Its time step is fixed *before* scaling
(tau_c / STEPS_PER_COLLISION at the scene's largest impact speed), so that the
correctly scaled scenes carry dt * sqrt(alpha): for alpha = 16 and 1/16 every scaled
number is the original times a power of two, and the scaled runs repeat the original's
arithmetic exactly (the generated laws write squares and cubes as products for that:
R**3 by pow broke it on 2026-12-22; see paper_figures/README.md). Naively scaled scenes
keep the material, so their collision time scales as alpha^(9/10), not sqrt(alpha); their
step is chosen afresh by the same rule.

Runs live in ``<out>/chute_runs/<size>/<case>/`` (the DEM's results folders): a rerun
resumes a run, and a finished run is only read back.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

#: steps per (shortest expected) collision; run() refuses fewer than 20
STEPS_PER_COLLISION = 24

#: run sizes. ``duration`` and ``t_avg`` are in the original's seconds: profiles are
#: averaged over [t_avg, duration] (the steady-state window); alpha = 49 runs 2 x duration.
SIZES = {
    "quick": dict(n_particles=100, length=1.0, duration=20.0, t_avg=10.0, seeds=(0, 1),
                  output_interval=0.1, checkpoint_interval=5.0),
    "default": dict(n_particles=1000, length=10.0, duration=50.0, t_avg=25.0, seeds=(0, 1),
                    output_interval=0.1, checkpoint_interval=5.0),
    "full": dict(n_particles=1000, length=10.0, duration=200.0, t_avg=50.0, seeds=(0, 1, 2),
                 output_interval=0.1, checkpoint_interval=10.0),
}


@dataclass(frozen=True)
class Case:
    key: str  #: folder name
    label: str  #: legend
    kind: str  #: "original", "correct" or "naive"
    alpha: float
    seed: int = 0
    time_factor: float = 1.0  #: duration multiplier (2 for the alpha = 49 run)


def cases(size: str) -> list[Case]:
    """The runs of Fig. 2 for a size, cheapest-to-read order irrelevant: originals first."""
    seeds = SIZES[size]["seeds"]
    out = [Case(f"original_seed{s}", "original" if s == 0 else f"original, replica {s}",
                "original", 1.0, s) for s in seeds]
    out += [
        Case("correct_alpha1_16", "scaled I, α = 1/16, correct", "correct", 1 / 16),
        Case("correct_alpha16", "scaled II, α = 16, correct", "correct", 16.0),
        Case("naive_alpha1_16", "α = 1/16, naive", "naive", 1 / 16),
        Case("naive_alpha16", "α = 16, naive", "naive", 16.0),
        Case("naive_alpha49", "α = 49, naive, 2× time", "naive", 49.0, 0, 2.0),
    ]
    return out


def size_of(quick=False, full=False) -> str:
    if quick and full:
        raise ValueError("quick and full are exclusive: pick one size")
    return "quick" if quick else ("full" if full else "default")


#: overlap guard of the original and the correctly scaled scenes (fraction of the radius)
MAX_OVERLAP = 0.1

#: initial-position perturbation of the replicas (seed > 0), in mean diameters
REPLICA_JITTER = 1e-3


def original_scene(size: str, seed: int = 0):
    """The original chute of a size with its time step fixed.

    ``seed = 0`` is ``chute_scene(seed=0)``. A replica ``seed > 0`` is the same system
    (same base, same particle sizes) with its initial positions moved by at most
    ``REPLICA_JITTER`` mean diameters (drawn with ``seed``): an independent
    realization of the same flow once chaos has spread the difference, which is
    what the noise of a profile is measured against.
    """
    import numpy as np

    from collide.dem import chute_scene, suggest_timestep

    p = SIZES[size]
    sc = chute_scene(p["n_particles"], length=p["length"], seed=0, duration=p["duration"],
                     output_interval=p["output_interval"],
                     checkpoint_interval=p["checkpoint_interval"])
    sc = sc.replace(max_overlap=MAX_OVERLAP)  # pinned: not whatever chute_scene defaults to
    if seed:
        d = 2.0 * float(np.mean(sc.radii))
        rng = np.random.default_rng(seed)
        jitter = rng.uniform(-REPLICA_JITTER, REPLICA_JITTER, sc.positions.shape) * d
        sc = sc.replace(positions=sc.positions + jitter, seed=seed)
    return sc.replace(dt=stable_dt(suggest_timestep(sc, STEPS_PER_COLLISION)))


def stable_dt(dt: float) -> float:
    """``dt`` rounded down to 3 significant digits: a scene (and its results folder's
    fingerprint) that does not change when the collision-time estimate moves in
    its last digits."""
    k = math.floor(math.log10(dt)) - 2
    return math.floor(dt / 10.0**k) * 10.0**k


def scene_for(case: Case, size: str):
    """The scene of a case (scaled from the original of its seed)."""
    from collide.dem import suggest_timestep
    from collide.scaling import naive_scale, scale

    sc = original_scene(size, case.seed)
    if case.kind == "correct":
        sc = scale(sc, case.alpha)  # dt scales as sqrt(alpha) with everything else
    elif case.kind == "naive":
        sc = naive_scale(sc, case.alpha).replace(dt=None)
        # relative compressions grow as alpha^(2/5) under naive scaling (xi_0/R ~ g^(4/5)):
        # the overlap guard is loosened accordingly (the model is the paper's, unchanged)
        sc = sc.replace(dt=stable_dt(suggest_timestep(sc, STEPS_PER_COLLISION)),
                        max_overlap=min(0.5, sc.max_overlap * max(1.0, case.alpha ** 0.4)))
    return sc.replace(duration=sc.duration * case.time_factor, name=case.key)


def cost(case: Case, size: str) -> float:
    """The work of a case's run: sphere-steps (for scheduling runs longest first)."""
    sc = scene_for(case, size)
    return sc.n * sc.duration / sc.dt


def runs_dir(out, size: str) -> Path:
    return Path(out) / "chute_runs" / size


def run_case(case: Case, size: str, out, progress=True) -> dict:
    """Run (or resume, or just read) one case; returns its record, series and folder.

    The record (``<folder>/fig2_case.json``) keeps the wall time of the calls that
    did the stepping, so a rerun that only reads a finished run still reports it.
    A run that stops on an overlap beyond the scene's guard (a naive flow that
    accelerates without bound) is recorded as stopped at that time; its frames up
    to the last checkpoint are kept and used.
    """
    from collide.dem import SimulationError, load_series, run

    scene = scene_for(case, size)
    folder = runs_dir(out, size) / case.key
    record_path = folder / "fig2_case.json"
    old = json.loads(record_path.read_text()) if record_path.exists() else {}
    _refresh_fingerprint(folder, scene)
    t0 = time.perf_counter()
    failure, steady, resumed_from, speed, failure_time = None, None, None, None, None
    done = _finished(folder, scene)
    if done is not None:  # finished (or stopped) before: read back, do not call run()
        series = load_series(folder)
        dt, t_end = done["dt"], float(series["t"][-1])
        steps, failure, stepped = done["step"], done["failure"], False
        failure_time = done.get("failure_time")
    else:
        try:
            res = run(scene, scene.duration, folder, progress=progress,
                      steady_window=0.5 * scene.duration)
            dt, t_end, steps, series = res.dt, res.state.time, res.state.step, res.series
            steady = None if res.steady is None else res.steady.as_dict()
            resumed_from, speed = res.resumed_from, res.particle_steps_per_second
            stepped = resumed_from is None or resumed_from < t_end - 1e-12
        except SimulationError as exc:
            failure = str(exc)
            failure_time = exc.failure.get("time", getattr(exc.state, "time", None))
            series = load_series(folder)
            dt, t_end = scene.dt, float(series["t"][-1])
            steps = int(round(t_end / dt))
            stepped = True
    wall = time.perf_counter() - t0
    record = {
        "case": case.__dict__, "size": size, "folder": str(folder),
        "n_particles": scene.n, "dt": dt, "duration": scene.duration, "t_end": t_end,
        "steps": steps, "dt_over_tau_c": dt / _tau_c(scene),
        "max_overlap_guard": scene.max_overlap,
        "wall_time_s": old.get("wall_time_s", 0.0) + wall if stepped
        else old.get("wall_time_s", wall),
        "particle_steps_per_second": speed if stepped and speed
        else old.get("particle_steps_per_second"),
        "read_back": not stepped,
        "stopped": failure, "stopped_time": failure_time,
        "steady_state_kinetic_energy": steady,
    }
    record_path.write_text(json.dumps(record, indent=1))
    return {"record": record, "series": series, "scene": scene, "folder": folder}


def _finished(folder: Path, scene):
    """``{"dt", "step", "failure"}`` if the folder holds this scene's run to its end
    (or a run stopped by a SimulationError), else None."""
    from collide.dem import load_checkpoint

    ck = folder / "checkpoint.npz"
    if not ck.is_file() or not (folder / "series.npz").is_file():
        return None
    stored = json.loads((folder / "scene.json").read_text())
    if stored.get("fingerprint") != scene.fingerprint():
        return None
    state, meta = load_checkpoint(folder)
    dt = float(meta["dt"])
    steps_per_output = max(1, int(round(scene.output_interval / dt)))
    total = int(math.ceil(scene.duration / (steps_per_output * dt) - 1e-9)) * steps_per_output
    fail = folder / "failure.json"
    if state.step >= total:
        return {"dt": dt, "step": state.step, "failure": None}
    if fail.is_file():
        f = json.loads(fail.read_text())
        return {"dt": dt, "step": state.step, "failure": f.get("error"),
                "failure_time": f.get("time")}
    return None


def _refresh_fingerprint(folder: Path, scene) -> None:
    """Keep a folder resumable across a change of the fingerprint's *definition*.

    When ``scene.json`` holds exactly this scene (every field equal in its JSON form)
    under a fingerprint computed by an older rule, the stored fingerprint is updated;
    a folder of a different scene is left alone (and ``run`` refuses it).
    """
    from collide.dem import scene_to_dict

    path = folder / "scene.json"
    if not path.is_file():
        return
    stored = json.loads(path.read_text())
    fp = scene.fingerprint()
    if stored.get("fingerprint") == fp:
        return
    same = json.dumps(stored.get("scene"), sort_keys=True) == json.dumps(
        json.loads(json.dumps(scene_to_dict(scene))), sort_keys=True)
    if same:
        stored["fingerprint"] = fp
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(stored, indent=1))
        tmp.replace(path)
    else:  # a run of another scene (the code changed): keep it aside, start afresh
        stale = folder.with_name(f"{folder.name}.stale-{time.strftime('%Y%m%d-%H%M%S')}")
        folder.rename(stale)
        print(f"[fig2] {folder} held a run of a different scene: moved to {stale.name}")


def _tau_c(scene) -> float:
    from collide.dem import collision_time

    return collision_time(scene)


def time_unit(alpha: float) -> float:
    """sqrt(alpha): a scaled system's clock (eq. 10)."""
    return math.sqrt(alpha)
