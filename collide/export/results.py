"""A finished LAMMPS run as a collide results folder, and its profiles.

After ``lmp`` has run in an export folder, :func:`write_results` stores the dump as
``frames/frames_00000.npz`` and ``series.npz`` in the layout of
:func:`collide.dem.run`, so :func:`collide.dem.observe.load_frames`,
:func:`~collide.dem.observe.time_averaged_profiles` and everything built on them read
LAMMPS runs exactly as ours. :func:`lammps_frames` gives the same
:class:`~collide.dem.observe.Frames` straight from a dump.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .dump import LammpsDump, read_lammps_dump
from ..errors import InputError

__all__ = ["lammps_frames", "write_results", "density_profile_of", "profile_noise"]


def lammps_frames(dump) -> "object":
    """:class:`collide.dem.observe.Frames` of a LAMMPS run (a dump or an export folder)."""
    from ..dem import observe

    d = dump if isinstance(dump, LammpsDump) else read_lammps_dump(dump)
    if d.scene is None:
        raise InputError("dump is invalid: no scene.json beside it (export with "
                         "collide.export.lammps to read frames)")
    n = d.scene.n
    if d.ids.size != n or not np.array_equal(d.ids, np.arange(1, n + 1)):
        raise InputError(f"dump is invalid: it holds atoms {d.ids[:3]}..., must hold the "
                         f"scene's {n} free spheres (ids 1..{n})")
    L = d.scene.length
    pos = d.positions.copy()
    pos[..., 0] -= L * np.floor(pos[..., 0] / L)
    return observe.Frames(d.times, pos, d.velocities, d.spins, d.scene.radii,
                          d.columns["mass"][0], L, d.scene.base_level)


def write_results(folder) -> Path:
    """Store a finished run's dump as frames and series of a collide results folder.

    Series as :func:`collide.dem.run` records them: ``t``, ``kinetic_translational``,
    ``kinetic_rotational``, ``temperature`` (strips of 0.2 mean radius), ``mean_vx``,
    ``mean_height``.
    """
    from ..dem import observe
    from ..dem.folder import save_npz

    folder = Path(folder)
    fr = lammps_frames(folder)
    (folder / "frames").mkdir(exist_ok=True)
    save_npz(folder / "frames" / "frames_00000.npz", times=fr.times, positions=fr.positions,
             velocities=fr.velocities, spins=fr.spins)
    m, bw = fr.masses, 0.2 * float(np.mean(fr.radii))
    zero = np.zeros_like(fr.velocities[0])
    rows = [(t, observe.kinetic_energy(v, m), observe.kinetic_energy(zero, m, w, fr.radii),
             observe.granular_temperature(p, v, m, fr.base_level, bin_width=bw),
             float(np.average(v[:, 0], weights=m)),
             float(np.average(p[:, 1], weights=m)) - fr.base_level)
            for t, p, v, w in zip(fr.times, fr.positions, fr.velocities, fr.spins)]
    arr = np.array(rows, dtype=np.float64).reshape(-1, 6)
    names = ("t", "kinetic_translational", "kinetic_rotational", "temperature", "mean_vx",
             "mean_height")
    save_npz(folder / "series.npz", **{k: arr[:, i] for i, k in enumerate(names)})
    return folder


def density_profile_of(frames, *, t_min=None, t_max=None, bin_width=None, height=None):
    """Time-averaged solid fraction profile (observe.time_averaged_profiles) of frames.

    Defaults: strips of 0.2 mean radius up to the highest centre plus a diameter,
    averaged over the second half of the frames.
    """
    from ..dem import observe

    r = float(np.mean(frames.radii))
    bw = 0.2 * r if bin_width is None else bin_width
    if height is None:
        height = float(np.max(frames.positions[..., 1]) - frames.base_level) + 4 * r
    if t_min is None:
        t_min = float(frames.times[0] + 0.5 * (frames.times[-1] - frames.times[0]))
    return observe.time_averaged_profiles(frames, bin_width=bw, height=height, t_min=t_min,
                                          t_max=t_max)


def profile_noise(frames, *, t_min, t_max=None, windows: int = 4, bin_width, height):
    """Mean profile and its statistical noise from the spread between time windows.

    The frames in [t_min, t_max] are split into ``windows`` consecutive windows of equal
    frame count; the noise of the mean is the standard deviation of the window profiles
    over sqrt(windows) (a simple standard error; windows longer than the correlation
    time make it honest).

    Returns
    -------
    z, mean, noise : ndarray, shape (b,)
    """
    from ..dem import observe

    fr = frames.window(t_min, t_max)
    k = fr.times.size
    if windows < 2 or k < windows:
        raise InputError(f"windows = {windows!r} is invalid: must be >= 2 and <= the {k} "
                         "frames in the window")
    parts = np.array_split(np.arange(k), windows)
    profs = []
    for idx in parts:
        sub = observe.Frames(fr.times[idx], fr.positions[idx], fr.velocities[idx], fr.spins[idx],
                             fr.radii, fr.masses, fr.length, fr.base_level)
        p = observe.time_averaged_profiles(sub, bin_width=bin_width, height=height)
        profs.append(p.solid_fraction)
    profs = np.array(profs)
    return p.height, profs.mean(axis=0), profs.std(axis=0, ddof=1) / np.sqrt(windows)
