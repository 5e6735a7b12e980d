"""Observables of a chute flow, on plain arrays, on frames and on results folders.

Every function here takes plain NumPy arrays (positions, velocities, radii,
the base level and the period), so runs read back from LAMMPS dumps go
through the same code as ours. Heights are measured perpendicular to the
plane, from ``base_level`` (the centre line of the rough base, 0 for
:func:`collide.dem.chute_scene`).

The 2D solid fraction of a horizontal strip is the area of the spheres'
central cross-sections (discs of radius R in the plane of motion) inside it,
divided by the strip's area ``length * bin_width``: the density profile of
Fig. 2 of Pöschel, Salueña & Schwager (2001). It is computed exactly (disc
segment areas), not by counting centres, so it is smooth at bins of a small
fraction of a diameter.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _validate as check
from ..contact import sphere_inertia
from ..errors import InputError

__all__ = ["Frames", "Profiles", "SteadyState", "disc_area_below", "density_profile",
           "velocity_profile", "kinetic_energy", "granular_temperature", "time_averaged_profiles",
           "steady_state", "load_frames", "load_series", "load_scene", "bin_edges",
           "folder_profiles"]


@dataclass(frozen=True, eq=False)
class Frames:
    """Snapshots of the mobile spheres.

    Attributes
    ----------
    times : ndarray, shape (k,)
        [s].
    positions, velocities : ndarray, shape (k, n, 2)
        [m], [m/s]; x wrapped into [0, length).
    spins : ndarray, shape (k, n)
        [1/s].
    radii, masses : ndarray, shape (n,)
        [m], [kg].
    length : float
        Period in x [m].
    base_level : float
        Height of the base's centre line [m].
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    length: float
    base_level: float = 0.0

    def window(self, t_min: float | None = None, t_max: float | None = None) -> "Frames":
        """The frames with t_min <= t <= t_max."""
        lo = -np.inf if t_min is None else t_min
        hi = np.inf if t_max is None else t_max
        k = (self.times >= lo) & (self.times <= hi)
        return Frames(self.times[k], self.positions[k], self.velocities[k], self.spins[k],
                      self.radii, self.masses, self.length, self.base_level)


@dataclass(frozen=True, eq=False)
class Profiles:
    """Time-averaged profiles against height above the base.

    Attributes
    ----------
    height : ndarray, shape (b,)
        Bin centres above the base [m].
    solid_fraction : ndarray, shape (b,)
        2D solid fraction of each strip.
    velocity : ndarray, shape (b, 2)
        Mass-weighted mean velocity of the spheres whose centres lie in the bin [m/s]
        (NaN where a bin held no centre).
    temperature : ndarray, shape (b,)
        Granular temperature per degree of freedom, ``<|v - u|^2>/2`` [m^2/s^2].
    n_frames : int
        Frames averaged.
    """

    height: np.ndarray
    solid_fraction: np.ndarray
    velocity: np.ndarray
    temperature: np.ndarray
    n_frames: int


@dataclass(frozen=True)
class SteadyState:
    """Outcome of :func:`steady_state`.

    ``steady`` is True when the change of the linear fit over the window,
    ``|slope| * window``, is within ``tolerance`` times the standard deviation
    of the residuals (the noise).
    """

    steady: bool
    slope: float  #: [unit of the value / s]
    trend: float  #: slope * window
    noise: float  #: standard deviation of the residuals
    mean: float
    window: float  #: [s]
    n_samples: int

    def as_dict(self) -> dict:
        return dict(steady=bool(self.steady), slope=self.slope, trend=self.trend,
                    noise=self.noise, mean=self.mean, window=self.window,
                    n_samples=self.n_samples)


# --- profiles on plain arrays ------------------------------------------------------------
#: most bins a profile may have (a bin width far below the spheres' size is a mistake)
MAX_BINS = 10**7


def disc_area_below(y, centre, radius):
    """Area of a disc (centre height ``centre``, radius) below the line at height ``y``.

    ``R^2 (u sqrt(1 - u^2) + arcsin u + pi/2)`` with ``u = (y - centre)/R`` clipped to [-1, 1].
    Broadcasts.
    """
    u = np.clip((np.asarray(y, dtype=np.float64) - centre) / radius, -1.0, 1.0)
    return radius**2 * (u * np.sqrt(1.0 - u * u) + np.arcsin(u) + 0.5 * np.pi)


def bin_edges(bin_width: float, height: float) -> np.ndarray:
    """Edges 0, w, 2w, ... covering [0, height] [m]."""
    w = check.positive("bin_width", bin_width)
    h = check.positive("height", height)
    if not h / w <= MAX_BINS:
        raise InputError(f"bin_width = {bin_width!r} is invalid: must give at most {MAX_BINS} "
                         f"bins up to height = {height!r}, i.e. be >= {h / MAX_BINS:.3g}")
    return np.arange(int(np.ceil(h / w)) + 1) * w


def density_profile(positions, radii, length, base_level=0.0, *, bin_width, height):
    """Solid fraction against height above the base (one snapshot).

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Centres [m] (only y is used).
    radii : array_like, shape (n,)
        [m].
    length : float
        Period of the plane [m] (the strip length).
    base_level : float
        Height of the base's centre line [m].
    bin_width : float
        Strip height [m], e.g. a tenth of a mean diameter.
    height : float
        Top of the profile above the base [m].

    Returns
    -------
    z, phi : ndarray, shape (b,)
        Bin centres above the base [m] and 2D solid fraction.

    ``phi_k = sum_i [A_i(e_k+1) - A_i(e_k)] / (length (e_k+1 - e_k))`` with ``A_i`` the
    area of disc i below a line (:func:`disc_area_below`), evaluated only at the
    edges each disc spans: O(n R / w) work, not O(n b), and no cancellation between
    sums over all the discs below. Discs wholly below the base or above ``height`` add
    nothing. Non-finite positions, mismatched shapes, radii whose square is not a
    finite positive number, more than ``MAX_BINS`` (10^7) bins or strips too thin for
    float64 are an :class:`~collide.errors.InputError` naming the parameter.
    """
    pos = check.finite("positions", positions)
    r = check.positive("radii", radii)
    if pos.ndim != 2 or pos.shape[1] != 2 or r.shape != (pos.shape[0],):
        raise InputError(f"positions of shape {pos.shape} with radii of shape {r.shape} is "
                         "invalid: must be (n, 2) and (n,)")
    length = check.positive("length", length)
    edges = bin_edges(bin_width, height)
    nb, w = edges.size - 1, float(bin_width)
    with np.errstate(over="ignore", under="ignore"):  # (refused just below)
        rr = r.max() ** 2
    check.result("the largest disc's R^2", rr, ("radii", float(r.max())), "finite and > 0")
    base_level = check.finite("base_level", base_level)
    with np.errstate(over="ignore"):  # (a height beyond float64 is beyond the profile)
        y = pos[:, 1] - base_level
    # only discs that reach into [0, height] add to a bin; each from an edge below its
    # bottom, ceil(2 R / w) + 3 edges up (beyond them a disc adds 0 or pi R^2 to both
    # edges of a bin, exactly); chunks of spheres keep the (spheres, edges) block small
    inside = (y + r > 0.0) & (y - r < edges[-1])
    y, r = y[inside], r[inside]
    lo = np.clip(np.floor((y - r) / w) - 1.0, 0, nb + 1).astype(np.int64)
    span = int(min(np.ceil(2.0 * r.max(initial=0.0) / w) + 3, nb)) + 1
    step = max(1, (1 << 22) // span)
    area = np.zeros(nb)
    for a in range(0, r.size, step):
        k = lo[a:a + step, None] + np.arange(span)
        below = disc_area_below(edges[np.minimum(k, nb)], y[a:a + step, None],
                                r[a:a + step, None])
        ins = k[:, :-1] < nb  # bin k lies between edges k and k + 1 <= nb
        area += np.bincount(k[:, :-1][ins], (below[:, 1:] - below[:, :-1])[ins], nb)
    with np.errstate(over="ignore"):
        phi = area / (length * np.diff(edges))
    if not np.isfinite(phi).all():
        raise InputError(f"length = {length!r} is invalid: the strips' areas length x "
                         f"bin_width underflow (the profile is not finite)")
    return 0.5 * (edges[1:] + edges[:-1]), phi


def velocity_profile(positions, velocities, masses, base_level=0.0, *, bin_width, height):
    """Mass-weighted mean velocity and granular temperature in strips (one snapshot).

    Returns ``z`` (b,), ``mass`` (b,) [kg], ``momentum`` (b, 2) [kg m/s] and
    ``twice_kinetic`` (b,) [J*2], the sums from which :func:`time_averaged_profiles`
    forms means; use :func:`granular_temperature` for one snapshot.
    """
    pos = np.asarray(positions, dtype=np.float64)
    vel = np.asarray(velocities, dtype=np.float64)
    m = np.asarray(masses, dtype=np.float64)
    edges = bin_edges(bin_width, height)
    k = np.floor((pos[:, 1] - base_level) / bin_width).astype(np.int64)
    ok = (k >= 0) & (k < edges.size - 1)
    nb = edges.size - 1
    mass = np.bincount(k[ok], m[ok], nb)
    mom = np.stack([np.bincount(k[ok], (m * vel[:, c])[ok], nb) for c in range(2)], axis=1)
    two_ke = np.bincount(k[ok], (m * np.sum(vel**2, axis=1))[ok], nb)
    return 0.5 * (edges[1:] + edges[:-1]), mass, mom, two_ke


def kinetic_energy(velocities, masses, spins=None, radii=None) -> float:
    """Translational (+ rotational, with spins and radii, I = 2/5 m R^2) kinetic energy [J]."""
    v = np.asarray(velocities, dtype=np.float64)
    m = np.asarray(masses, dtype=np.float64)
    ke = 0.5 * float(np.sum(m * np.sum(v * v, axis=-1)))
    if spins is not None:
        ke += 0.5 * float(np.sum(sphere_inertia(m, np.asarray(radii)) * np.asarray(spins) ** 2))
    return ke


def granular_temperature(positions, velocities, masses, base_level=0.0, *, bin_width):
    """Granular temperature per degree of freedom [m^2/s^2] of one snapshot.

    Fluctuations are taken about the mass-weighted mean velocity of the
    sphere's strip (so the shear profile is not counted as temperature):
    ``T = sum m |v - u(y)|^2 / (2 sum m)``.
    """
    pos = np.asarray(positions, dtype=np.float64)
    height = max(float(np.max(pos[:, 1]) - base_level), 0.0) + 2 * bin_width
    _, mass, mom, two_ke = velocity_profile(pos, velocities, masses, base_level,
                                            bin_width=bin_width, height=height)
    full = mass > 0
    fluct = two_ke[full] - np.sum(mom[full] ** 2, axis=1) / mass[full]
    return float(fluct.sum() / (2.0 * mass.sum()))


def time_averaged_profiles(frames: Frames, *, bin_width: float, height: float,
                           t_min: float | None = None, t_max: float | None = None) -> Profiles:
    """Density, velocity and temperature profiles averaged over the frames in a window.

    The velocity is the ratio of the summed momentum to the summed mass in
    each strip; the temperature is the time-averaged fluctuation about it.
    """
    fr = frames.window(t_min, t_max)
    if fr.times.size == 0:
        raise InputError(f"t_min, t_max = {t_min!r}, {t_max!r} is invalid: the window holds no "
                         f"frame (frames span {frames.times.min():g} .. {frames.times.max():g} s)"
                         if frames.times.size else "frames is empty")
    phi = mass = mom = two_ke = 0.0
    for k in range(fr.times.size):
        z, p = density_profile(fr.positions[k], fr.radii, fr.length, fr.base_level,
                               bin_width=bin_width, height=height)
        _, ms, mo, tk = velocity_profile(fr.positions[k], fr.velocities[k], fr.masses,
                                         fr.base_level, bin_width=bin_width, height=height)
        phi, mass, mom, two_ke = phi + p, mass + ms, mom + mo, two_ke + tk
    with np.errstate(invalid="ignore", divide="ignore"):
        u = mom / mass[:, None]
        temp = (two_ke - np.sum(mom**2, axis=1) / mass) / (2.0 * mass)
    return Profiles(height=z, solid_fraction=phi / fr.times.size, velocity=u, temperature=temp,
                    n_frames=int(fr.times.size))


def steady_state(times, values, window: float, tolerance: float = 2.0) -> SteadyState:
    """Is ``values`` (e.g. the kinetic energy) steady over the last ``window`` seconds?

    A least-squares line is fitted to the samples with t >= t_end - window;
    steady when ``|slope| * window <= tolerance * noise`` (noise: standard
    deviation of the residuals), i.e. the trend is within the noise.
    """
    t = np.asarray(times, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64)
    window = check.positive("window", window)
    k = t >= t[-1] - window
    if k.sum() < 3:
        raise InputError(f"window = {window!r} is invalid: holds {int(k.sum())} samples, "
                         "must hold >= 3")
    tt, yy = t[k], y[k]
    slope, icpt = np.polyfit(tt - tt.mean(), yy, 1)
    resid = yy - (slope * (tt - tt.mean()) + icpt)
    noise = float(np.std(resid, ddof=2)) if tt.size > 2 else 0.0
    span = float(tt[-1] - tt[0])
    trend = float(slope * span)
    return SteadyState(steady=bool(abs(trend) <= tolerance * noise), slope=float(slope),
                       trend=trend, noise=noise, mean=float(yy.mean()), window=span,
                       n_samples=int(tt.size))


# --- results folders --------------------------------------------------------------------------
def load_scene(folder):
    """The :class:`~collide.dem.Scene` stored in a results folder."""
    from ..errors import ResultsFolderError
    from .scene import scene_from_dict

    path = Path(folder) / "scene.json"
    try:
        data = json.loads(path.read_text())
        return scene_from_dict(data["scene"])
    except FileNotFoundError:
        raise ResultsFolderError(f"{path} is missing: {folder} is not a results folder "
                                 "(or its scene.json was deleted; a resumed run rewrites it)") \
            from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ResultsFolderError(f"{path} is unusable ({type(exc).__name__}: {exc}); a resumed "
                                 "run rewrites it from its checkpoint") from None


def load_series(folder) -> dict:
    """The time series of a results folder: ``{name: ndarray}`` (``t`` [s], energies [J], ...)."""
    from .folder import load_npz

    return load_npz(Path(folder) / "series.npz",
                    what="a resumed run rewrites it from its checkpoint")


def load_frames(folder, t_min: float | None = None, t_max: float | None = None) -> Frames:
    """The frames of a results folder with t_min <= t <= t_max, in time order.

    Each file's checksum is verified; a corrupt one is a
    :class:`~collide.errors.ResultsFolderError` naming it.
    """
    from .. import contact
    from .folder import ResultsFolder, load_npz

    folder = Path(folder)
    scene = load_scene(folder)
    parts = []
    for _, path in ResultsFolder(folder).frames_files():
        f = load_npz(path, what="resume the run (it falls back to the checkpoint before it) "
                                "or rerun it in a new folder")
        t = f["times"]
        if t.size and (t_max is None or t[0] <= t_max) and (t_min is None or t[-1] >= t_min):
            parts.append(f)
    n = scene.n
    if parts:
        cat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    else:
        cat = dict(times=np.zeros(0), positions=np.zeros((0, n, 2)),
                   velocities=np.zeros((0, n, 2)), spins=np.zeros((0, n)))
    fr = Frames(cat["times"], cat["positions"], cat["velocities"], cat["spins"], scene.radii,
                contact.sphere_mass(scene.material.rho, scene.radii), scene.length,
                scene.base_level)
    return fr.window(t_min, t_max)


def folder_profiles(folder, t_min: float | None = None, t_max: float | None = None, *,
                    bin_width: float | None = None, height: float | None = None) -> Profiles:
    """Time-averaged profiles of a results folder (the density profile of Fig. 2).

    Defaults: bins of a tenth of the mean diameter, up to the highest sphere top
    seen in the window. Heights are in metres above the base; to compare a
    system scaled by alpha with the original, divide them by alpha (and take
    the window at sqrt(alpha) times the original's times).
    """
    fr = load_frames(folder, t_min, t_max)
    if fr.times.size == 0:
        raise InputError(f"t_min, t_max = {t_min!r}, {t_max!r} is invalid: no frame of "
                         f"{str(folder)!r} lies in the window")
    w = 0.2 * float(np.mean(fr.radii)) if bin_width is None else bin_width
    top = float(np.max(fr.positions[..., 1]) - fr.base_level + fr.radii.max())
    return time_averaged_profiles(fr, bin_width=w, height=top if height is None else height)
