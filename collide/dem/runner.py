"""Runs with a progress bar, checkpoints and resumable results folders.

Results folder (one per run, DESIGN.md; its rules live in :mod:`collide.dem.folder`)::

    scene.json          the scene (every field, arrays as lists) and its fingerprint
    version.json        collide version, git commit, Python/NumPy/numba versions
    checkpoint.npz      the last good state (every field of State), step, dt, the time
                        series up to it, the frames count, the scene (JSON) and the code
                        version; with a SHA-256 of its contents
    checkpoint.prev.npz the checkpoint before it (the fallback)
    series.npz          time series at every output: t, kinetic_translational,
                        kinetic_rotational, temperature, mean_vx, mean_height,
                        max_compression [s, J, J, m^2/s^2, m/s, m, 1] (the last: largest
                        xi / min(R_i, R_j) since the previous output)
    frames/frames_KKKKK.npz   the frames of checkpoint interval K: times, positions,
                        velocities, spins (mobile spheres, x wrapped into [0, length))
    summary.json        written when a run call ends: dt, steps, wall time, speed,
                        steady-state test
    collide.lock        the writer's PID, while a run holds the folder
    failure.json, failed_state.npz   only if a run stopped on a failure check

Every file is written atomically (temporary name, fsync, rename) and every ``.npz``
carries a checksum. A run started on a folder that holds a checkpoint of the same
scene resumes from it (frames and series written after that checkpoint are
discarded and recomputed, bit for bit: the state carries everything the
integrator needs). An interrupted run loses at most one checkpoint interval (none
on Ctrl-C: the last completed output is checkpointed first).
"""

from __future__ import annotations

import json
import math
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
from ..errors import InputError, ResultsFolderError, SimulationError
from .folder import ResultsFolder
from .scene import Scene, scene_to_dict
from .simulate import Arrays, State, advance, initial_state, resolve_timestep

__all__ = ["run", "RunResult", "code_version", "load_checkpoint"]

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


def load_checkpoint(folder) -> tuple[State, dict]:
    """The state and bookkeeping of a results folder's newest usable checkpoint."""
    ck = ResultsFolder(folder).load_checkpoint()
    return ck.state, dict(ck.meta, n_series=len(ck.series))


def _sample(scene, state, masses, bin_width, max_compression):
    with np.errstate(all="ignore"):  # a non-finite value is reported by _check_finite
        return _sample_values(scene, state, masses, bin_width, max_compression)


def _sample_values(scene, state, masses, bin_width, max_compression):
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


def _grid(scene, duration, dt):
    """Steps per output, outputs per checkpoint and total steps: the run ends on the first
    output at or after ``duration`` (never short of it)."""
    if not scene.output_interval / dt < 2**53:
        raise InputError(f"dt = {dt!r} is invalid with output_interval = "
                         f"{scene.output_interval!r}: an output would take more than 2**53 steps")
    spo = max(1, int(round(scene.output_interval / dt)))
    period = spo * dt
    opc = max(1, int(round(min(scene.checkpoint_interval / period, 2.0**62))))
    if not math.isfinite(duration / period) or duration / period > 2**53 / spo:
        raise InputError(f"duration = {duration!r} is invalid with output_interval = "
                         f"{scene.output_interval!r} and dt = {dt:.4g} s: it needs more than "
                         f"2**53 steps (must be <= {2**53 * dt / 10:.4g} s)")
    # the first output at or after duration (to rounding: 1e-12 of it)
    outputs = int(math.ceil(duration / period))
    while outputs > 0 and (outputs - 1) * spo * dt >= duration * (1 - 1e-12):
        outputs -= 1
    while outputs * spo * dt < duration * (1 - 1e-12):
        outputs += 1
    return spo, opc, outputs * spo


def _check_finite(state, row, good, dt):
    """A non-finite observable stops the run (the state is not trusted past it)."""
    for name, value in zip(_SERIES, row):
        if not math.isfinite(value):
            raise SimulationError(
                f"non-finite {name} = {value} at t = {state.time:.6g} s (step {state.step}): "
                f"the state left the valid range; dt = {dt:.3g} s is probably too large",
                state=good, failure={"check": "non-finite observable", "observable": name,
                                     "time": state.time, "step": state.step})


def _interrupted(exc):
    """Ctrl-C while numba runs surfaces as a SystemError whose context is the interrupt."""
    return isinstance(exc, KeyboardInterrupt) or (
        isinstance(exc, SystemError) and isinstance(exc.__context__, KeyboardInterrupt))


def run(scene: Scene, duration: float | None = None, out=None, *, dt: float | None = None,
        force: bool = False, progress: bool = True, resume: bool = True,
        steady_window: float | None = None, frame_every: int = 1,
        threads: int = 1) -> RunResult:
    """Run a scene to simulated time ``duration``, writing a resumable results folder.

    Parameters
    ----------
    scene : Scene
    duration : float, optional
        Simulated time to reach, counted from t = 0 [s]; default ``scene.duration``;
        rounded up to a whole number of output intervals, each of
        ``round(output_interval / dt)`` steps (at least one): the run ends on the
        first output at or after ``duration``.
        Calling again on the same folder with a longer duration extends the run.
    out : str or Path, optional
        Results folder (created; see the module docstring and
        :mod:`collide.dem.folder`). ``None``: keep everything in memory, write nothing.
    dt : float, optional
        Time step [s]; default ``scene.dt``, else the largest step at most
        :func:`suggest_timestep` that divides ``scene.output_interval`` (as
        :func:`collide.export.lammps` does), so outputs fall on its multiples.
    force : bool
        Run even when dt exceeds tau_c/20 (otherwise an InputError names both).
        A forced step is still watched: the failure checks below stop the run.
    progress : bool
        Show a tqdm progress bar with simulated time and speed (on stderr).
    resume : bool
        Continue from the folder's checkpoint (same scene and dt required);
        ``False`` refuses a folder that already holds one.
    steady_window : float, optional
        Window of the kinetic-energy steady-state test [s], > 0; default the last
        quarter of the duration (at least three outputs).
    frame_every : int
        Keep a frame (positions, velocities, spins: 40 bytes per sphere) at every
        ``frame_every``-th output only, counted from t = 0 (the series keeps every
        output). For large runs: a million spheres take 40 MB a frame.
    threads : int
        Threads of the kernel (:func:`advance`; 1, the default, is serial: two
        threads gain about 1.2x at 1000 spheres and 1.4-1.8x from 16 000 up on this
        project's 2-core machine, see benchmarks/README.md). Results differ from
        serial at rounding only.

    Returns
    -------
    RunResult

    Raises
    ------
    SimulationError
        On a failure check of :func:`advance` (an overlap beyond
        ``scene.max_overlap``, a non-finite state) or a non-finite observable; the
        folder keeps its last good checkpoint and gains ``failure.json`` and
        ``failed_state.npz``.
    ResultsFolderError
        A folder that is locked by another process, of another scene, or corrupt
        beyond its previous checkpoint (the message names the file).
    KeyboardInterrupt
        Ctrl-C: the last completed output is checkpointed first; the message says
        where the run stopped; calling again resumes.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"scene = {type(scene).__name__} is invalid: must be a "
                         "collide.dem.Scene (e.g. chute_scene())")
    for name, flag in (("force", force), ("progress", progress), ("resume", resume)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"{name} = {flag!r} is invalid: must be True or False")
    duration = scene.duration if duration is None else check.nonnegative(
        "duration", check.number("duration", duration))
    if steady_window is not None:
        steady_window = check.positive("steady_window", check.number("steady_window",
                                                                     steady_window))
    if dt is not None:
        dt = check.positive("dt", check.number("dt", dt))
    frame_every = check.integer("frame_every", frame_every, 1)
    threads = check.integer("threads", threads, 1)
    auto = dt is None and scene.dt is None
    dt = resolve_timestep(scene, dt, force=force)
    accepted = (dt,)  # steps a checkpoint may have been made with
    if auto:  # the largest step <= the suggestion that divides the output interval
        dt = scene.output_interval / math.ceil(scene.output_interval / dt * (1 - 1e-12))
        accepted = (dt, accepted[0])  # 0.1.0 ran at the suggestion itself
    _grid(scene, duration, dt)  # refuse a run that cannot end before touching the folder
    folder = None if out is None else ResultsFolder(out)
    if folder is None:
        return _run(scene, duration, dt, None, resume, progress, steady_window, accepted,
                    frame_every, threads)
    with folder.lock():
        return _run(scene, duration, dt, folder, resume, progress, steady_window, accepted,
                    frame_every, threads)


def _run(scene, duration, dt, folder, resume, progress, steady_window, accepted, frame_every,
         threads):
    arrays = Arrays.of(scene)
    masses = contact.sphere_mass(scene.material.rho, scene.radii)
    bin_width = 0.2 * float(np.mean(scene.radii))
    fingerprint = scene.fingerprint()
    version = code_version() if folder is not None else None

    state, series, resumed_from = None, [], None
    if folder is not None and folder.has_checkpoint():
        if not resume:
            raise ResultsFolderError(f"out = {str(folder.path)!r} is invalid: it holds a "
                                     "checkpoint (pass resume=True or use a new folder)")
        ck = folder.resume(fingerprint)
        if not any(np.isclose(ck.meta["dt"], a, rtol=1e-12, atol=0) for a in accepted):
            raise InputError(f"dt = {dt!r} is invalid: the checkpoint in {ck.path} was made "
                             f"with dt = {ck.meta['dt']!r} (must match to resume)")
        dt, state, series = ck.meta["dt"], ck.state, [tuple(r) for r in ck.series]
        folder.write_series(_SERIES, _rows(series))
        resumed_from = state.time
    elif folder is not None:
        folder.start({"fingerprint": fingerprint, "scene": scene_to_dict(scene)}, version)
    spo, opc, total_steps = _grid(scene, duration, dt)
    if state is None:
        state = initial_state(scene)
    frames_mem, pending = [], []
    if state.step == 0 and not series:
        frame, row = _sample(scene, state, masses, bin_width, 0.0)
        _check_finite(state, row, state, dt)
        pending.append(frame)
        series.append(row)
    meta = {"dt": dt, "fingerprint": fingerprint, "version": version,
            "scene": json.dumps(scene_to_dict(scene))}
    saved = {"step": None, "time": None}

    def checkpoint():
        if folder is None:
            frames_mem.extend(pending)
        else:
            folder.save(state, pending, _SERIES, _rows(series), meta)
        pending.clear()
        saved.update(step=state.step, time=state.time)

    # compile or load the kernel outside the clock (and before the bar's thread starts:
    # collide.dem.compiling forks only where no other thread runs)
    advance(scene, state, 0, dt, arrays=arrays, threads=threads)
    bar = _progress_bar(scene, total_steps, state.step, dt) if progress else None
    stats, cap, wall, steps0 = {}, None, 0.0, state.step
    try:
        if folder is not None and resumed_from is None:
            checkpoint()
        while state.step < total_steps:
            n = min(spo - state.step % spo, total_steps - state.step)
            t0 = time.perf_counter()
            new = advance(scene, state, n, dt, arrays=arrays, nbr_capacity=cap, stats=stats,
                          threads=threads)
            wall += time.perf_counter() - t0
            cap = stats.get("capacity")
            if new.step % spo == 0:
                frame, row = _sample(scene, new, masses, bin_width, stats["max_compression"])
                _check_finite(new, row, state, dt)
                if (new.step // spo) % frame_every == 0:
                    pending.append(frame)
                series.append(row)
            state = new
            if state.step % (spo * opc) == 0 or state.step == total_steps:
                checkpoint()
            if bar is not None:
                _show(bar, state, dt, scene.n, steps0, wall)
        if saved["step"] != state.step or pending:
            checkpoint()
    except SimulationError as exc:
        if bar is not None:
            bar.leave = False  # the error's one line replaces the bar
        if folder is not None:
            path = folder.write_failure(exc, saved["time"])
            exc.args = (f"{exc.args[0] if exc.args else exc}; details in {path}, the last good "
                        f"checkpoint (t = {saved['time']:.6g} s) is kept",)
        raise
    except BaseException as exc:
        if bar is not None:
            bar.leave = False
        if not _interrupted(exc):
            raise
        where = f"stopped at t = {state.time:.6g} s (step {state.step}) of {total_steps * dt:.6g} s"
        if folder is not None and state.step % spo == 0 and saved["step"] != state.step:
            checkpoint()  # nothing done is lost: the last completed output is kept
        if folder is None:
            raise KeyboardInterrupt(f"run {where}; nothing was saved (out=None)") from None
        raise KeyboardInterrupt(f"run {where}; checkpoint at t = {saved['time']:.6g} s kept in "
                                f"{folder.path}: run the same command again to resume") from None
    finally:
        if bar is not None:
            bar.close()

    series_d = {k: v for k, v in zip(_SERIES, _rows(series).T)}
    if folder is None:
        fr = frames_mem
        frames = observe.Frames(np.array([f[0] for f in fr]), np.array([f[1] for f in fr]),
                                np.array([f[2] for f in fr]), np.array([f[3] for f in fr]),
                                scene.radii, masses, scene.length, scene.base_level)
    else:
        frames = observe.load_frames(folder.path)
    window = steady_window if steady_window is not None else \
        max(0.25 * duration, 2.5 * spo * dt)
    steady = None
    t = series_d["t"]
    if (t >= t[-1] - window).sum() >= 3:
        steady = observe.steady_state(t, series_d["kinetic_translational"]
                                      + series_d["kinetic_rotational"], window)
    speed = (state.step - steps0) * scene.n / wall if wall > 0 else 0.0
    result = RunResult(scene=scene, state=state, dt=dt, series=series_d, frames=frames,
                       folder=None if folder is None else folder.path, steady=steady,
                       wall_time=wall, particle_steps_per_second=speed,
                       resumed_from=resumed_from, stats=dict(stats))
    if folder is not None:
        folder.write_json("summary.json", summary(result))
    return result


def _rows(series) -> np.ndarray:
    return np.array(series, dtype=np.float64).reshape(-1, len(_SERIES))


def _progress_bar(scene, total_steps, step, dt):
    from tqdm.auto import tqdm

    return tqdm(total=round(total_steps * dt, 9), initial=round(step * dt, 9), unit="s",
                unit_scale=False, desc=f"{scene.name} (simulated s)", file=sys.stderr,
                dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}{postfix}]")


def _show(bar, state, dt, n, steps0, wall):
    bar.n = round(state.step * dt, 9)
    speed = (state.step - steps0) * n / wall if wall > 0 else 0.0
    bar.set_postfix_str(f"{speed / 1e6:.1f}M particle-steps/s, "
                        f"{(state.step - steps0) * dt / max(wall, 1e-9):.3g} sim s/s",
                        refresh=True)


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
