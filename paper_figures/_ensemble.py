"""Ensembles of chute runs and their statistics (scaling validation, analogue tolerance,
naive steadiness).

A run is a :class:`Spec`: a *base* (the seed of :func:`collide.dem.chute_scene`, which
draws the fixed base row and the mobile spheres' sizes), a *replica* (0: the drawn
initial state; k > 0: the same spheres with their initial positions moved by at most
``REPLICA_JITTER`` mean diameters, drawn with seed ``(base, k)``), and a kind:

* ``original``: the chute of that base;
* ``correct``: :func:`collide.scaling.scale` by alpha (Table II; the step scales as
  sqrt(alpha) with everything else), optionally with a mismatched material
  (``elastic_factor`` multiplies Y, so Y/(rho(1-nu^2)), ``A_factor`` multiplies A;
  the step is then chosen afresh by the same rule, tau_c / 24);
* ``naive``: :func:`collide.scaling.naive_scale` (lengths only; material and gamma_t kept).

Options of the base row (``touching``/``spaced``/``bumpy``), friction ``mu`` and the
tangential regularisation (``gamma_c``: gamma_t = gamma_c m sqrt(G/d) of the final
system; None keeps the chute's rule, 200, before scaling) apply to all kinds.

Two noise sources are kept apart:

* *initial-state noise*: replica against original on the same base (paired);
* *realisation spread*: between bases.

Every scaled run is compared with the original of its own base (paired difference);
the null distribution of a paired difference is that of replica - original over the
bases. Tests (:func:`paired_test`, :func:`ensemble_test`, :func:`distance_rank`) are
stated in their docstrings.

Runs live in ``<out>/ensemble_runs/<size>/<key>/`` (resumable DEM results folders); a
finished run is read back, and its observables are cached in ``observables.json``
next to it (keyed by the analysis parameters).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _chute  # noqa: E402

#: run sizes. Times in the original's seconds: observables are averaged over
#: [t_avg, duration]; the steadiness test fits a line over [t_steady, duration].
SIZES = {
    "quick": dict(n_particles=40, length=0.5, duration=2.0, t_avg=1.0, t_steady=1.0,
                  bases=(0, 1, 2), output_interval=0.05, checkpoint_interval=1.0),
    "reduced": dict(n_particles=300, length=3.0, duration=20.0, t_avg=8.0, t_steady=10.0,
                    bases=(0, 1, 2, 3), output_interval=0.1, checkpoint_interval=5.0),
    "default": dict(n_particles=1000, length=10.0, duration=30.0, t_avg=10.0, t_steady=20.0,
                    bases=(0, 1, 2, 3), output_interval=0.1, checkpoint_interval=5.0),
}

REPLICA_JITTER = _chute.REPLICA_JITTER  # mean diameters
STEPS_PER_COLLISION = _chute.STEPS_PER_COLLISION
BIN_DIAMETERS = 0.1  # profile bin width [mean diameters]
TOP_DIAMETERS = 150.0  # profile top [mean diameters]
MASK = 0.01  # bins where either profile exceeds this enter D
DEFAULT_GAMMA_C = 200.0  # collide.dem.default_gamma_t's constant
NOMINAL_DIAMETER = 0.10  # chute_scene's mean_diameter [m]
ANALYSIS_VERSION = 2  # bump when observe() changes: cached observables are recomputed
OBSERVABLES = ("bulk_solid_fraction", "h95", "centre_of_mass", "mean_velocity",
               "granular_temperature")


@dataclass(frozen=True)
class Spec:
    kind: str = "original"  #: "original", "correct" or "naive"
    alpha: float = 1.0
    base: int = 0  #: seed of chute_scene
    replica: int = 0
    elastic_factor: float = 1.0  #: multiplies Y (correct kind only)
    A_factor: float = 1.0  #: multiplies A (correct kind only)
    base_kind: str = "touching"
    base_gap: float = 0.0  #: [mean diameters]
    base_bump: float = 0.0  #: [mean diameters]
    gamma_c: float | None = None  #: gamma_t / (m sqrt(G/d)) of the final system
    mu: float = 0.1

    @property
    def key(self) -> str:
        a = f"{self.alpha:.6g}".replace(".", "p").replace("/", "_")
        k = f"{self.kind}_a{a}_b{self.base}_r{self.replica}"
        if (self.elastic_factor, self.A_factor) != (1.0, 1.0):
            k += f"_E{self.elastic_factor:g}_A{self.A_factor:g}"
        if self.base_kind != "touching":
            k += f"_{self.base_kind}{self.base_gap or self.base_bump:g}"
        if self.gamma_c is not None:
            k += f"_gc{self.gamma_c:g}"
        if self.mu != 0.1:
            k += f"_mu{self.mu:g}"
        return k

    @property
    def choice(self) -> tuple:
        """What the base, friction and tangential law are (everything but the scaling)."""
        return (self.base_kind, self.base_gap, self.base_bump, self.gamma_c, self.mu)

    def original(self, replica: int = 0) -> "Spec":
        """The original (or a replica of it) on the same base with the same choices."""
        return dataclasses.replace(self, kind="original", alpha=1.0, replica=replica,
                                   elastic_factor=1.0, A_factor=1.0)


def original_scene(spec: Spec, size: str):
    """The unscaled chute of a spec (its base, replica and choices), step fixed."""
    from collide.dem import chute_scene, suggest_timestep

    p = SIZES[size]
    sc = chute_scene(p["n_particles"], length=p["length"], seed=spec.base, mu=spec.mu,
                     duration=p["duration"], output_interval=p["output_interval"],
                     checkpoint_interval=p["checkpoint_interval"], base=spec.base_kind,
                     base_gap=spec.base_gap, base_bump=spec.base_bump)
    sc = sc.replace(max_overlap=_chute.MAX_OVERLAP)
    if spec.gamma_c is not None and spec.kind != "naive":
        sc = sc.replace(gamma_t=gamma_rule(sc, spec.gamma_c, 1.0))
    if spec.replica:
        d = 2.0 * float(np.mean(sc.radii))
        rng = np.random.default_rng([spec.base, spec.replica])
        jitter = rng.uniform(-REPLICA_JITTER, REPLICA_JITTER, sc.positions.shape) * d
        sc = sc.replace(positions=sc.positions + jitter, seed=spec.base)
    return sc.replace(dt=_chute.stable_dt(suggest_timestep(sc, STEPS_PER_COLLISION)))


def gamma_rule(scene, gamma_c: float, alpha: float) -> float:
    """gamma_t = gamma_c m sqrt(G/d) [N s/m] at the chute's nominal diameter (0.1 m) times
    alpha: :func:`collide.dem.default_gamma_t`'s rule with its constant 200 replaced."""
    from collide.contact import sphere_mass
    from collide.dem import default_gamma_t

    d = NOMINAL_DIAMETER * alpha
    m = sphere_mass(scene.material.rho, d / 2)
    return default_gamma_t(m, d, scene.gravity) * gamma_c / DEFAULT_GAMMA_C


def scene_of(spec: Spec, size: str):
    """The scene of a spec."""
    from collide.dem import suggest_timestep
    from collide.scaling import naive_scale, scale

    sc = original_scene(spec, size)
    if spec.kind == "correct":
        sc = scale(sc, spec.alpha)
        if (spec.elastic_factor, spec.A_factor) != (1.0, 1.0):
            m = sc.material
            sc = sc.replace(material=dataclasses.replace(
                m, Y=m.Y * spec.elastic_factor, A=m.A * spec.A_factor,
                name=f"{m.name} x(E {spec.elastic_factor:g}, A {spec.A_factor:g})"))
            sc = sc.replace(dt=_chute.stable_dt(suggest_timestep(sc, STEPS_PER_COLLISION)))
    elif spec.kind == "naive":
        sc = naive_scale(sc, spec.alpha).replace(dt=None)
        if spec.gamma_c is not None:
            sc = sc.replace(gamma_t=gamma_rule(sc, spec.gamma_c, spec.alpha))
        sc = sc.replace(dt=_chute.stable_dt(suggest_timestep(sc, STEPS_PER_COLLISION)),
                        max_overlap=min(0.5, sc.max_overlap * max(1.0, spec.alpha ** 0.4)))
    elif spec.kind != "original":
        raise ValueError(f"kind = {spec.kind!r} is invalid: must be original, correct or naive")
    return sc.replace(name=spec.key)


def runs_dir(out, size: str) -> Path:
    return Path(out) / "ensemble_runs" / size


def run_task(spec_dict: dict, size: str, out: str, progress: bool = False) -> dict:
    """Run (or resume, or read back) one spec and return its observables (picklable)."""
    spec = Spec(**spec_dict)
    scene = scene_of(spec, size)
    folder = runs_dir(out, size) / spec.key
    cache = folder / "observables.json"
    p = SIZES[size]
    params = {"size": p, "bin": BIN_DIAMETERS, "top": TOP_DIAMETERS,
              "fingerprint": scene.fingerprint(), "analysis": ANALYSIS_VERSION}
    if cache.is_file():
        old = json.loads(cache.read_text())
        if old.get("parameters") == json.loads(json.dumps(params)):
            old["read_back"] = True
            return old
    _chute._refresh_fingerprint(folder, scene)
    done = _chute._finished(folder, scene)
    t0, cpu0 = time.perf_counter(), time.process_time()
    stopped, stopped_time = None, None
    if done is not None:
        stopped, stopped_time = done["failure"], done.get("failure_time")
    else:
        from collide.dem import SimulationError, run

        try:
            run(scene, scene.duration, folder, progress=progress)
        except SimulationError as exc:
            stopped = str(exc)
            stopped_time = getattr(getattr(exc, "failed_state", None), "time", None)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    obs = observe(spec, scene, folder, size)
    prev = json.loads(cache.read_text()) if cache.is_file() else {}
    rec = {"parameters": params, "spec": dataclasses.asdict(spec), "key": spec.key,
           "folder": str(folder), "dt": scene.dt, "n_particles": scene.n,
           "gamma_t": scene.gamma_t, "stopped": stopped, "stopped_time": stopped_time,
           "wall_time_s": prev.get("wall_time_s", 0.0) + (wall if done is None else 0.0),
           "cpu_time_s": prev.get("cpu_time_s", 0.0) + (cpu if done is None else 0.0),
           **obs}
    cache.write_text(json.dumps(rec))
    rec["read_back"] = done is not None
    return rec


def observe(spec: Spec, scene, folder: Path, size: str) -> dict:
    """Profile (heights / alpha) and the time-averaged series observables of a run."""
    from collide.dem import load_frames, load_series, steady_state, time_averaged_profiles

    p = SIZES[size]
    a, tu = spec.alpha, math.sqrt(spec.alpha)
    d = 2.0 * float(np.mean(scene.radii)) / a  # the original's mean diameter
    series = load_series(folder)
    keep = series["t"] / tu <= p["duration"] * (1 + 1e-9)  # a longer run: its first part
    series = {k: v[keep] for k, v in series.items()}
    t = series["t"] / tu
    t_end = float(t[-1])
    t0 = p["t_avg"]
    late = False
    if t_end < p["duration"] - 0.5 * p["output_interval"]:  # stopped early: its last quarter
        t0, late = 0.75 * t_end, True
    frames = load_frames(folder, t_min=t0 * tu, t_max=t_end * tu * (1 + 1e-9))
    nb = int(round(TOP_DIAMETERS / BIN_DIAMETERS))  # the same bins for every alpha
    prof = time_averaged_profiles(frames, bin_width=BIN_DIAMETERS * d * a,
                                  height=(nb - 0.5) * BIN_DIAMETERS * d * a)
    k = t >= t0
    vx = series["mean_vx"] / tu
    temp = series["temperature"] / a
    ke = (series["kinetic_translational"] + series["kinetic_rotational"]) \
        / float(scene.masses.sum()) / a
    zc = series["mean_height"] / a
    ts = p["t_steady"] if not late else 0.5 * t_end
    steady = {}
    for name, y in (("kinetic_energy", ke), ("mean_height", zc), ("mean_velocity", vx)):
        s = steady_state(t, y, t_end - ts)
        steady[name] = {"steady": s.steady, "relative_trend": s.trend / s.mean
                        if s.mean else None, "trend": s.trend, "noise": s.noise}
    half = t >= 0.5 * (t0 + t_end)
    return {"z": (prof.height[:nb] / a).tolist(), "phi": prof.solid_fraction[:nb].tolist(),
            "mean_diameter": d, "window": [t0, t_end], "late_window": late,
            "mean_velocity": float(vx[k].mean()),
            "mean_velocity_halves": [float(vx[k & ~half].mean()), float(vx[half].mean())],
            "granular_temperature": float(temp[k].mean()),
            "mean_height_series": float(zc[k].mean()), "steady": steady,
            "t_end": t_end, "n_frames": int(prof.n_frames),
            "series_t": t[::5].tolist(), "series_vx": vx[::5].tolist(),
            "series_zc": zc[::5].tolist()}


def finished(spec: Spec, size: str, out) -> bool:
    """Whether the results folder of ``spec`` holds its whole run (or a stopped one)."""
    from collide.dem import load_checkpoint

    scene = scene_of(spec, size)
    folder = runs_dir(out, size) / spec.key
    if not (folder / "checkpoint.npz").is_file() or not (folder / "scene.json").is_file():
        return False
    if _chute._finished(folder, scene) is not None:
        return True
    # collide.dem.run's own count of steps (``_chute._finished`` rounds the number of
    # outputs up where run() does not, and then calls a finished run unfinished)
    state, meta = load_checkpoint(folder)
    per_out = max(1, int(round(scene.output_interval / meta["dt"])))
    outputs = int(math.ceil(scene.duration / scene.output_interval * (1 - 1e-9)))
    stored = json.loads((folder / "scene.json").read_text())
    return stored.get("fingerprint") == scene.fingerprint() and state.step >= outputs * per_out


def run_all(specs, size: str, out, jobs: int = 1, log=print, only_finished=False) -> dict:
    """Run every spec (in ``jobs`` processes, in the given order); ``{key: record}``.

    ``only_finished``: run nothing, read back the finished runs (the others are left out
    of the result and logged)."""
    from _jobs import map_jobs

    specs = list(dict.fromkeys(specs))
    if only_finished:
        missing = [s.key for s in specs if not finished(s, size, out)]
        if missing:
            log(f"[ensemble] not finished, left out: {', '.join(missing)}")
        specs = [s for s in specs if s.key not in missing]
    t0 = time.perf_counter()

    def done(i, rec):
        how = "read back" if rec.get("read_back") else "%.0f s" % rec["wall_time_s"]
        stop = " (stopped at %.1f s)" % rec["t_end"] if rec["stopped"] else ""
        log(f"[ensemble] {i + 1}/{len(specs)} {rec['key']}: {how}{stop} "
            f"[{time.perf_counter() - t0:.0f} s]")

    recs = map_jobs(run_task, [(dataclasses.asdict(s), size, str(out)) for s in specs], jobs,
                    on_done=done)
    return {r["key"]: r for r in recs}


# --- observables ------------------------------------------------------------------------
def scalars(rec: dict, band) -> dict:
    """The five scalar observables of a run: bulk solid fraction (mean phi over ``band``
    [m]), h95 [m] (95 % of the solid below), centre of mass [m], mean flow velocity per
    sqrt(alpha) [m/s], granular temperature per alpha [m^2/s^2]."""
    z, phi = np.asarray(rec["z"]), np.asarray(rec["phi"])
    k = (z >= band[0]) & (z <= band[1])
    w = phi / phi.sum()
    cum = np.cumsum(w)
    return {"bulk_solid_fraction": float(phi[k].mean()), "h95": float(np.interp(0.95, cum, z)),
            "centre_of_mass": float(np.sum(w * z)), "mean_velocity": rec["mean_velocity"],
            "granular_temperature": rec["granular_temperature"]}


def bulk_band(originals) -> list:
    """[2 d, mean centre of mass of the originals] [m]: where the bulk solid fraction is taken."""
    d = originals[0]["mean_diameter"]
    zc = [scalars(r, [0, np.inf])["centre_of_mass"] for r in originals]
    return [2.0 * d, float(np.mean(zc))]


def distance(p, q) -> float:
    """RMS over height bins (where either profile exceeds ``MASK``) of the solid-fraction
    difference; the profiles share the bins (heights / alpha)."""
    p, q = np.asarray(p), np.asarray(q)
    m = (p > MASK) | (q > MASK)
    return float(np.sqrt(np.mean((p[m] - q[m]) ** 2)))


# --- tests ------------------------------------------------------------------------------
def paired_test(deltas, null_deltas) -> dict:
    """Are paired differences (scaled - original, same base) consistent with the
    initial-state noise?

    Null: each paired difference is N(0, sigma^2), with sigma estimated from the
    replica - original differences of the ensemble (zero mean by construction, so
    ``n_null`` degrees of freedom): ``sigma = sqrt(mean(null^2))``. Test statistic
    ``t = mean(deltas) sqrt(n) / sigma``, Student t with ``n_null`` dof, two-sided p.
    ``z`` is the mean difference in units of sigma (per run).
    """
    from scipy import stats

    d, nd = np.asarray(deltas, float), np.asarray(null_deltas, float)
    sigma = float(np.sqrt(np.mean(nd**2)))
    n = d.size
    z = float(d.mean() / sigma) if sigma > 0 else math.inf
    tt = z * math.sqrt(n)
    p = float(2.0 * stats.t.sf(abs(tt), nd.size)) if math.isfinite(tt) else 0.0
    return {"mean_difference": float(d.mean()), "sigma": sigma, "z": z, "t": tt, "p": p,
            "n": n, "dof": int(nd.size)}


def ensemble_test(values, ensemble) -> dict:
    """Are runs (on any bases) consistent with the ensemble of originals (all bases,
    all replicas)? Welch-free form: ``t = (mean(values) - mean(E)) / (s_E sqrt(1/n +
    1/n_E))``, s_E the ensemble's sample standard deviation, Student t with
    ``n_E - 1`` dof, two-sided p. This mixes base realisation and initial-state noise;
    the paired test is the sharper one."""
    from scipy import stats

    x, e = np.asarray(values, float), np.asarray(ensemble, float)
    s = float(e.std(ddof=1))
    tt = float((x.mean() - e.mean()) / (s * math.sqrt(1 / x.size + 1 / e.size))) if s > 0 \
        else math.inf
    p = float(2.0 * stats.t.sf(abs(tt), e.size - 1)) if math.isfinite(tt) else 0.0
    return {"mean": float(x.mean()), "ensemble_mean": float(e.mean()), "ensemble_sd": s,
            "z": float((x.mean() - e.mean()) / s) if s > 0 else math.inf, "t": tt, "p": p}


def distance_rank(d_obs, d_null) -> dict:
    """Profile distance against a null distribution of distances.

    ``ratio`` = mean observed D / RMS null D; ``p`` = (1 + #{null >= max observed}) /
    (1 + n_null) is the one-sided permutation-style p of the largest observed D (its
    resolution is 1/(1 + n_null)); ``beyond`` is True when every observed D exceeds
    every null D."""
    o, nd = np.asarray(d_obs, float), np.asarray(d_null, float)
    return {"D": o.tolist(), "D_mean": float(o.mean()), "null_rms": float(np.sqrt(np.mean(nd**2))),
            "null_max": float(nd.max()), "ratio": float(o.mean() / np.sqrt(np.mean(nd**2))),
            "p": float((1 + np.sum(nd >= o.max())) / (1 + nd.size)),
            "beyond": bool(o.min() > nd.max())}


def ensemble_noise(recs: dict, originals: list[Spec], band) -> dict:
    """The noise of the original ensemble.

    ``originals`` are the replica-0 specs of the bases (their replica 1 is looked up):
    per observable, the paired replica - original differences (initial-state noise,
    one per base), the between-base standard deviation of the originals (realisation
    spread), the spread of all members; profile distances replica-original (within base)
    and between the originals of different bases; the per-bin standard deviation of
    phi over all members.
    """
    o = [recs[s.key] for s in originals]
    r = [recs[s.original(1).key] for s in originals]
    so, sr = [scalars(x, band) for x in o], [scalars(x, band) for x in r]
    out = {"bases": [s.base for s in originals], "observables": {}}
    for q in OBSERVABLES:
        vo, vr = np.array([x[q] for x in so]), np.array([x[q] for x in sr])
        diffs = vr - vo
        out["observables"][q] = {
            "originals": vo.tolist(), "replicas": vr.tolist(),
            "replica_minus_original": diffs.tolist(),
            "initial_state_sd": float(np.sqrt(np.mean(diffs**2) / 2.0)),
            "between_base_sd": float(np.std(0.5 * (vo + vr), ddof=1)),
            "all_members_sd": float(np.std(np.concatenate([vo, vr]), ddof=1)),
            "all_members_mean": float(np.mean(np.concatenate([vo, vr])))}
    out["D_within_base"] = [distance(a["phi"], b["phi"]) for a, b in zip(o, r)]
    out["D_between_bases"] = [distance(o[i]["phi"], o[j]["phi"])
                              for i in range(len(o)) for j in range(i + 1, len(o))]
    phis = np.array([x["phi"] for x in o + r])
    out["per_bin_sd"] = phis.std(axis=0, ddof=1).tolist()
    out["z"] = o[0]["z"]
    return out


def compare(recs: dict, specs: list[Spec], noise: dict, band) -> dict:
    """Paired and ensemble tests of a group of runs (e.g. one alpha on several bases)."""
    obs = {}
    for q in OBSERVABLES:
        vals = [scalars(recs[s.key], band)[q] for s in specs]
        base_vals = [scalars(recs[s.original().key], band)[q] for s in specs]
        deltas = np.array(vals) - np.array(base_vals)
        nq = noise["observables"][q]
        members = nq["originals"] + nq["replicas"]
        obs[q] = {"values": vals, "paired_differences": deltas.tolist(),
                  "relative_difference": float(np.mean(deltas) / np.mean(base_vals)),
                  "paired": paired_test(deltas, nq["replica_minus_original"]),
                  "ensemble": ensemble_test(vals, members)}
    d_pair = [distance(recs[s.key]["phi"], recs[s.original().key]["phi"]) for s in specs]
    d_cross = []  # against the originals of the other bases (realisation spread)
    for s in specs:
        for b in noise["bases"]:
            o = dataclasses.replace(s.original(), base=b)
            if b != s.base and o.key in recs:
                d_cross.append(distance(recs[s.key]["phi"], recs[o.key]["phi"]))
    return {"runs": [s.key for s in specs], "observables": obs,
            "D_paired": distance_rank(d_pair, noise["D_within_base"]),
            "D_other_bases": distance_rank(d_cross, noise["D_between_bases"])
            if d_cross else None,
            "min_p": min(min(v["paired"]["p"] for v in obs.values()),
                         distance_rank(d_pair, noise["D_within_base"])["p"]),
            "stopped": [recs[s.key]["t_end"] for s in specs if recs[s.key]["stopped"]],
            "steady": {s.key: recs[s.key]["steady"] for s in specs}}


# --- the shared face of the ensemble scripts ------------------------------------------


def resolve_size(size, quick: bool, default: str) -> str:
    """The run size of a script call: ``size``, else quick, else the script's default."""
    size = size or ("quick" if quick else default)
    if size not in SIZES:
        from collide.errors import InputError

        raise InputError(f"size = {size!r} is invalid: must be one of {sorted(SIZES)}")
    return size


def run_and_summarise(stem: str, default: str, size: str, specs, analyse, markdown, out,
                      jobs, only_finished: bool) -> tuple[dict, dict, str]:
    """Run (or read back) ``specs``, analyse them, write ``<stem>[_size].json`` and ``.md``.

    Returns ``(summary, records, stem)``; the caller plots (and writes anything else)."""
    import _common

    t0 = time.perf_counter()
    recs = run_all(specs, size, out, jobs, only_finished=only_finished)
    s = analyse(recs)
    s["wall_time_s"] = time.perf_counter() - t0
    s["run_wall_time_s"] = sum(r["wall_time_s"] for r in recs.values())
    stem = stem + ("" if size == default else f"_{size}")
    _common.save_json(out, stem, s, {"size": size, "specs": [x.key for x in specs]})
    _common.save_text(out, stem + ".md", markdown(s))
    return s, recs, stem


def add_arguments(p, full_help: str) -> None:
    """The command-line flags every ensemble script shares."""
    p.add_argument("--full", action="store_true", help=full_help)
    p.add_argument("--jobs", type=int, default=None,
                   help="parallel runs (processes; default: the cores this process may use)")
    p.add_argument("--size", default=None, choices=sorted(SIZES), help="run size")
    p.add_argument("--only-finished", action="store_true", dest="only_finished",
                   help="run nothing: summarise the runs that have finished")
