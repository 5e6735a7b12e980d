"""Runs with a progress bar, checkpoints and resumable results folders.

Results folder (one per run, DESIGN.md)::

    scene.json          the scene (every field, arrays as lists) and its fingerprint
    version.json        collide version, git commit, Python/NumPy/numba versions
    checkpoint.npz      the last good state (written atomically), step, dt, counters,
                        the scene (JSON) and the code version
    series.npz          time series at every output: t, kinetic_translational,
                        kinetic_rotational, temperature, mean_vx, mean_height,
                        max_compression [s, J, J, m^2/s^2, m/s, m, 1] (the last: largest
                        xi / min(R_i, R_j) since the previous output)
    frames/frames_KKKKK.npz   the frames of checkpoint interval K: times, positions,
                        velocities, spins (mobile spheres, x wrapped into [0, length))
    summary.json        written when a run call ends: dt, steps, wall time, speed,
                        steady-state test
    failure.json, failed_state.npz   only if a run stopped on an overlap or NaN

A run started on a folder that holds a checkpoint of the same scene resumes
from it (frames and series written after that checkpoint are discarded and
recomputed, bit for bit: the state carries everything the integrator needs).
An interrupted run loses at most one checkpoint interval.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _validate as check
from .. import contact
from . import observe
from .scene import Scene, scene_to_dict
from .simulate import (Arrays, SimulationError, State, advance, initial_state,
                       resolve_timestep)

__all__ = ["run", "RunResult", "code_version", "load_checkpoint"]

_STATE_FIELDS = tuple(f.name for f in dataclasses.fields(State) if f.name not in ("step", "time"))
_SERIES = ("t", "kinetic_translational", "kinetic_rotational", "temperature", "mean_vx",
           "mean_height", "max_compression")


@dataclass(frozen=True, eq=False)
class RunResult:
    """What :func:`run` returns.

    Attributes
    ----------
    scene : Scene
    state : State
        The final state.
    dt : float
        The step used [s].
    series : dict of ndarray
        The time series (see the module docstring).
    frames : observe.Frames
        All frames of this run (in memory when ``out`` is None, else read from the folder).
    folder : Path or None
    steady : observe.SteadyState or None
        Kinetic-energy steady-state test over the last ``steady_window`` seconds.
    wall_time : float
        Seconds spent stepping in this call.
    particle_steps_per_second : float
        Mobile-sphere steps per wall second in this call.
    resumed_from : float or None
        Simulated time of the checkpoint this call resumed from.
    """

    scene: Scene
    state: State
    dt: float
    series: dict
    frames: observe.Frames
    folder: Path | None
    steady: observe.SteadyState | None
    wall_time: float
    particle_steps_per_second: float
    resumed_from: float | None = None
    stats: dict = field(default_factory=dict)


def code_version() -> dict:
    """collide's version and git commit (if any), with the versions of its engines."""
    import numba

    from .. import __version__

    commit = None
    try:
        root = Path(__file__).resolve().parents[2]
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        if out.returncode == 0:
            commit = out.stdout.strip()
            dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--",
                                    "collide"], capture_output=True, text=True, timeout=5)
            if dirty.returncode == 0 and dirty.stdout.strip():
                commit += "+dirty"
    except (OSError, subprocess.SubprocessError):
        pass
    return {"collide": __version__, "git_commit": commit, "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__}


def _atomic_savez(path: Path, **arrays):
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def _atomic_text(path: Path, text: str):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def load_checkpoint(folder) -> tuple[State, dict]:
    """The state and bookkeeping of a results folder's checkpoint."""
    with np.load(Path(folder) / "checkpoint.npz") as f:
        state = State(step=int(f["step"]), time=float(f["time"]),
                      **{k: f[k] for k in _STATE_FIELDS})
        meta = json.loads(str(f["meta"]))
    return state, meta


def _sample(scene, state, masses, bin_width, max_compression):
    pos = state.positions.copy()
    pos[:, 0] -= scene.length * np.floor(pos[:, 0] / scene.length)
    frame = (state.time, pos, state.velocities, state.spins)
    ke_t = observe.kinetic_energy(state.velocities, masses)
    ke_r = observe.kinetic_energy(np.zeros_like(state.velocities), masses, state.spins,
                                  scene.radii)
    temp = observe.granular_temperature(pos, state.velocities, masses, scene.base_level,
                                        bin_width=bin_width)
    row = (state.time, ke_t, ke_r, temp, float(np.average(state.velocities[:, 0], weights=masses)),
           float(np.average(pos[:, 1], weights=masses)) - scene.base_level, max_compression)
    return frame, row


def run(scene: Scene, duration: float | None = None, out=None, *, dt: float | None = None,
        force: bool = False, progress: bool = True, resume: bool = True,
        steady_window: float | None = None) -> RunResult:
    """Run a scene to simulated time ``duration``, writing a resumable results folder.

    Parameters
    ----------
    scene : Scene
    duration : float, optional
        Simulated time to reach, counted from t = 0 [s]; default ``scene.duration``;
        rounded up to a whole number of output intervals, each of
        ``round(output_interval / dt)`` steps.
        Calling again on the same folder with a longer duration extends the run.
    out : str or Path, optional
        Results folder (created; see the module docstring). ``None``: keep
        everything in memory, write nothing.
    dt : float, optional
        Time step [s]; default ``scene.dt``, else :func:`suggest_timestep`.
    force : bool
        Run even when dt exceeds tau_c/20 (otherwise a ValueError names both).
    progress : bool
        Show a tqdm progress bar with simulated time and speed (on stderr).
    resume : bool
        Continue from the folder's checkpoint (same scene and dt required);
        ``False`` refuses a folder that already holds one.
    steady_window : float, optional
        Window of the kinetic-energy steady-state test [s]; default the last
        quarter of the duration (at least three outputs).

    Returns
    -------
    RunResult

    Raises
    ------
    SimulationError
        On an overlap beyond ``scene.max_overlap`` or a non-finite state; the
        folder keeps its last good checkpoint and gains ``failure.json`` and
        ``failed_state.npz``.
    """
    duration = scene.duration if duration is None else check.nonnegative("duration", duration)
    dt = resolve_timestep(scene, dt, force=force)
    steps_per_output = max(1, int(round(scene.output_interval / dt)))
    outputs_per_ckpt = max(1, int(round(scene.checkpoint_interval / (steps_per_output * dt))))
    # runs end on an output: duration is rounded up to the output grid
    outputs = int(np.ceil(duration / scene.output_interval * (1 - 1e-9)))
    total_steps = outputs * steps_per_output
    arrays = Arrays.of(scene)
    masses = contact.sphere_mass(scene.material.rho, scene.radii)
    bin_width = 0.2 * float(np.mean(scene.radii))
    folder = None if out is None else Path(out)
    fingerprint = scene.fingerprint()
    version = code_version() if folder is not None else None
    scene_json = json.dumps(scene_to_dict(scene))

    state, chunk, series, resumed_from = None, 0, [], None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "frames").mkdir(exist_ok=True)
        if (folder / "checkpoint.npz").exists():
            if not resume:
                raise ValueError(f"out = {str(folder)!r} is invalid: it holds a checkpoint "
                                 "(pass resume=True or use a new folder)")
            stored = json.loads((folder / "scene.json").read_text())
            if stored.get("fingerprint") != fingerprint:
                raise ValueError(f"out = {str(folder)!r} is invalid: it holds a run of a "
                                 "different scene (must be the same scene to resume)")
            state, meta = load_checkpoint(folder)
            if not np.isclose(meta["dt"], dt, rtol=1e-12, atol=0):
                raise ValueError(f"dt = {dt!r} is invalid: the checkpoint was made with "
                                 f"dt = {meta['dt']!r} (must match to resume)")
            dt = meta["dt"]
            chunk = meta["chunk"]
            old = observe.load_series(folder) if (folder / "series.npz").exists() else {}
            series = [tuple(old[k][i] for k in _SERIES) for i in range(meta["n_series"])] \
                if old else []
            for path in (folder / "frames").glob("frames_*.npz"):
                if int(path.stem.split("_")[1]) >= chunk:
                    path.unlink()
            resumed_from = state.time
        else:
            _atomic_text(folder / "scene.json", json.dumps(
                {"fingerprint": fingerprint, "scene": scene_to_dict(scene)}, indent=1))
            _atomic_text(folder / "version.json", json.dumps(version, indent=1))
    if state is None:
        state = initial_state(scene)
    frames_mem, pending = [], []
    if state.step == 0 and not series:
        frame, row = _sample(scene, state, masses, bin_width, 0.0)
        pending.append(frame)
        series.append(row)

    def write_checkpoint():
        nonlocal chunk, pending
        if folder is None:
            frames_mem.extend(pending)
            pending = []
            return
        if pending:
            _atomic_savez(folder / "frames" / f"frames_{chunk:05d}.npz",
                          times=np.array([f[0] for f in pending]),
                          positions=np.array([f[1] for f in pending]),
                          velocities=np.array([f[2] for f in pending]),
                          spins=np.array([f[3] for f in pending]))
            chunk += 1
        pending = []
        arr = np.array(series, dtype=np.float64).reshape(-1, len(_SERIES))
        _atomic_savez(folder / "series.npz", **{k: arr[:, i] for i, k in enumerate(_SERIES)})
        meta = {"dt": dt, "chunk": chunk, "n_series": len(series), "fingerprint": fingerprint,
                "version": version}
        _atomic_savez(folder / "checkpoint.npz", step=state.step, time=state.time,
                      meta=json.dumps(meta), scene=scene_json,
                      **{k: getattr(state, k) for k in _STATE_FIELDS})

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(total_steps * dt, 9), initial=round(state.step * dt, 9),
                   unit="s", unit_scale=False, desc=f"{scene.name} (simulated s)",
                   file=sys.stderr, dynamic_ncols=True,
                   bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}"
                              "{postfix}]")
    stats = {}
    cap = None
    advance(scene, state, 0, dt, arrays=arrays)  # compile or load the kernel outside the clock
    wall = 0.0
    steps0 = state.step
    try:
        if state.step == 0 and folder is not None and not (folder / "checkpoint.npz").exists():
            write_checkpoint()
        while state.step < total_steps:
            n = min(steps_per_output - state.step % steps_per_output, total_steps - state.step)
            t0 = time.perf_counter()
            try:
                state = advance(scene, state, n, dt, arrays=arrays, nbr_capacity=cap, stats=stats)
            except SimulationError as exc:
                if folder is not None:
                    fs = exc.failed_state
                    _atomic_text(folder / "failure.json", json.dumps(
                        {"error": str(exc), "time": fs.time, "step": fs.step}, indent=1))
                    _atomic_savez(folder / "failed_state.npz", step=fs.step, time=fs.time,
                                  **{k: getattr(fs, k) for k in _STATE_FIELDS})
                raise
            wall += time.perf_counter() - t0
            cap = stats.get("capacity")
            if state.step % steps_per_output == 0:
                frame, row = _sample(scene, state, masses, bin_width, stats["max_compression"])
                pending.append(frame)
                series.append(row)
            if state.step % (steps_per_output * outputs_per_ckpt) == 0 \
                    or state.step == total_steps:
                write_checkpoint()
            if bar is not None:
                bar.n = round(state.step * dt, 9)
                speed = (state.step - steps0) * scene.n / wall if wall > 0 else 0.0
                bar.set_postfix_str(f"{speed / 1e6:.1f}M particle-steps/s, "
                                    f"{(state.step - steps0) * dt / max(wall, 1e-9):.3g} sim s/s",
                                    refresh=True)
        write_checkpoint()
    finally:
        if bar is not None:
            bar.close()

    arr = np.array(series, dtype=np.float64).reshape(-1, len(_SERIES))
    series_d = {k: arr[:, i] for i, k in enumerate(_SERIES)}
    if folder is None:
        fr = frames_mem
        frames = observe.Frames(np.array([f[0] for f in fr]), np.array([f[1] for f in fr]),
                                np.array([f[2] for f in fr]), np.array([f[3] for f in fr]),
                                scene.radii, masses, scene.length, scene.base_level)
    else:
        frames = observe.load_frames(folder)
    window = steady_window if steady_window is not None else \
        max(0.25 * duration, 2.5 * steps_per_output * dt)
    steady = None
    t = series_d["t"]
    if (t >= t[-1] - window).sum() >= 3:
        steady = observe.steady_state(t, series_d["kinetic_translational"]
                                      + series_d["kinetic_rotational"], window)
    speed = (state.step - steps0) * scene.n / wall if wall > 0 else 0.0
    result = RunResult(scene=scene, state=state, dt=dt, series=series_d, frames=frames,
                       folder=folder, steady=steady, wall_time=wall,
                       particle_steps_per_second=speed, resumed_from=resumed_from,
                       stats=dict(stats))
    if folder is not None:
        _atomic_text(folder / "summary.json", json.dumps(summary(result), indent=1))
    return result


def summary(result: RunResult) -> dict:
    """A JSON-ready summary of a run."""
    return {
        "scene": result.scene.name, "n_particles": result.scene.n, "n_base": result.scene.n_base,
        "dt": result.dt, "time": result.state.time, "steps": result.state.step,
        "resumed_from": result.resumed_from, "wall_time_s": result.wall_time,
        "particle_steps_per_second": result.particle_steps_per_second,
        "folder": None if result.folder is None else str(result.folder),
        "steady_state": None if result.steady is None else result.steady.as_dict(),
        "final_kinetic_energy": float(result.series["kinetic_translational"][-1]
                                      + result.series["kinetic_rotational"][-1]),
        "final_temperature": float(result.series["temperature"][-1]),
        "final_mean_vx": float(result.series["mean_vx"][-1]),
    }
