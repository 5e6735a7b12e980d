"""Export a :class:`collide.dem.Scene` (scaled or not) as a LAMMPS run.

The deck reproduces our 2D chute of spheres (Pöschel, Salueña & Schwager 2001):

- ``dimension 2``, ``fix enforce2d``; spheres of mass (4/3) pi rho R^3 and inertia
  (2/5) m R^2 (``atom_style sphere``, ``fix nve/sphere``: velocity Verlet);
- x along the plane, periodic with the scene's ``length``; y up from it
  (``boundary p m p``); gravity ``G (sin theta, -cos theta)`` (``fix gravity ... vector``);
- the rough base as frozen spheres (``fix freeze``, not integrated; base-base pairs
  excluded from the neighbour list); LAMMPS then uses m_eff = m of the free sphere;
- ``pair_style granular`` with ``hertz/material Y eta_n0 nu damping viscoelastic
  tangential linear_nohistory x_gamma mu limit_damping`` (:mod:`collide.export.deck`);
  eta_n0 per pair of size classes (:mod:`collide.export.classes`);
- SI units; a dump of the free spheres at every output time of the scene.

What differs from :func:`collide.dem.run` (measured in tests/test_export_agreement.py):

- the viscous branch of the tangential force: LAMMPS's ``linear_nohistory`` damping is
  x_gamma eta_n0 m_eff sqrt(R_eff delta), ours the constant gamma_t; x_gamma matches them
  at the static overlap of a mean sphere under its own weight (the Coulomb cap
  mu F_n is the same in both);
- the effective A of a contact, within ``tolerance`` (size classes);
- the torque arm, R_i - delta/2 in LAMMPS, R_i in ours;
- the integrator: ``fix nve/sphere`` feeds the half-step velocity to the damping and
  friction (first order in dt), ours a predicted one (second order).

Without friction and with one class per sphere the two engines integrate the same
equations: their trajectories agree to O(dt).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _generated as gen
from .. import _validate as check
from .classes import SizeClasses, damping_table, size_classes
from .deck import HEADER, fmt, pair_coeff_lines, tangential_factor, write_data
from ..errors import InputError

__all__ = ["lammps", "LammpsExport", "DECK", "DATA", "DUMP", "timestep_for"]

DECK, DATA, DUMP, META = "in.lammps", "data.lammps", "traj.lammpstrj", "export.json"


@dataclass(frozen=True)
class LammpsExport:
    """What :func:`lammps` wrote and the numbers a user should know about it."""

    folder: Path
    classes: SizeClasses  #: the size classes (atom types 1..K; the base is type K+1)
    a_error: float  #: worst |A_eff/A - 1| of any contact (free-free or free-base)
    x_gamma: float  #: linear_nohistory factor: LAMMPS's gamma_t is ours at ``tangential_overlap``
    tangential_overlap: float  #: delta_ref [m]
    dt: float  #: time step [s] (divides the output interval)
    n_steps: int
    output_every: int  #: steps between dumps

    @property
    def deck(self) -> Path:
        return self.folder / DECK

    @property
    def dump(self) -> Path:
        return self.folder / DUMP

    @property
    def n_classes(self) -> int:
        return self.classes.n_classes


#: LAMMPS reads run lengths and dump/thermo intervals as 32-bit ints
_MAX_INT = 2**31 - 1


def timestep_for(scene, dt: float | None = None) -> float:
    """The step bound of an export: ``dt``, else ``scene.dt``, else the DEM's suggestion.

    Uses :func:`collide.dem.resolve_timestep`, which also refuses a step above tau_c/20
    (a naively scaled scene that kept a fixed dt, say) with a ValueError. Where
    :mod:`collide.dem` cannot be imported: tau_c/50 of the two smallest spheres at
    ``scene.impact_speed``, tau_c the elastic Hertz duration (``elastic_duration``, eq. 7).
    """
    try:
        from ..dem.simulate import resolve_timestep
    except ImportError:
        resolve_timestep = None
    if resolve_timestep is not None:
        return float(resolve_timestep(scene, dt))
    if dt is not None or scene.dt is not None:
        return float(check.positive("dt", scene.dt if dt is None else dt))
    r = float(np.min(scene.radii))
    mat = scene.material
    kappa = gen.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, r / 2)
    m_eff = gen.effective_mass(*(2 * [gen.sphere_mass(mat.rho, r)]))
    tau_c = gen.elastic_duration(m_eff, kappa, scene.impact_speed)
    return tau_c / 50.0


def _tangential(scene, mat):
    """x_gamma and delta_ref: our gamma_t matched at the overlap of a mean sphere
    resting on another under its own weight, delta_w = (m G / kappa)^(2/3).

    Computed through the dimensionless load P = m G / (kappa R_eff^(3/2)), so that
    under a faithful scaling by a power of 4 (alpha = 16, 1/16: every factor a power of
    2) x_gamma is bit-for-bit the original's and the scaled run repeats its arithmetic.
    """
    if not scene.friction or scene.mu == 0.0:
        return 0.0, 0.0
    r_eff = float(np.mean(scene.radii)) / 2
    kappa = gen.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, r_eff)
    weight = gen.sphere_mass(mat.rho, 2 * r_eff) * (scene.gravity if scene.gravity > 0 else 9.81)
    load = weight / (kappa * r_eff * math.sqrt(r_eff))  # invariant under similarity
    delta = r_eff * load ** (2.0 / 3.0)  # = (weight / kappa)^(2/3)
    A = mat.A if (scene.damping and mat.A) else 0.0
    return tangential_factor(scene.gamma_t, A, mat.reduced_modulus, r_eff, delta), delta


def lammps(scene, folder, *, tolerance: float = 0.01, n_classes: int | None = None,
           duration: float | None = None, dt: float | None = None) -> LammpsExport:
    """Write ``scene`` as a LAMMPS input deck and data file in ``folder``.

    Parameters
    ----------
    scene : collide.dem.Scene
        Any scene, e.g. ``chute_scene()``, ``scale(chute_scene(), 1/16)``, or ``naive_scale(...)``.
    folder : path
        Created if missing; receives ``in.lammps``, ``data.lammps``, ``scene.json`` and
        ``export.json``; the run writes ``traj.lammpstrj`` and ``log.lammps`` there.
    tolerance : float
        Bound on the error of the effective A from binning the masses into atom types,
        in (0, 1); default 1 % (:func:`collide.export.classes.size_classes`).
    n_classes : int, optional
        Fix the number of size classes instead (the error is then reported).
    duration : float, optional
        Simulated time [s]; default ``scene.duration``.
    dt : float, optional
        Upper bound on the step [s]; default ``scene.dt``, else the DEM's suggestion
        (:func:`timestep_for`). The step used is the largest one <= dt that divides
        ``scene.output_interval``, so dumps fall exactly on the scene's output times;
        run our DEM with the returned ``dt`` for identical steps.

    Returns
    -------
    LammpsExport
    """
    from ..dem.scene import scene_to_dict

    from ..dem.scene import Scene

    if not isinstance(scene, Scene):
        raise InputError(f"scene = {type(scene).__name__} is invalid: must be a "
                         "collide.dem.Scene (e.g. chute_scene())")
    if isinstance(folder, bool) or not isinstance(folder, (str, os.PathLike)) \
            or not str(os.fspath(folder)).strip():
        raise InputError(f"folder = {folder!r} is invalid: must be a non-empty path")
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"folder = {str(folder)!r} is invalid: it is a file, must be a folder")
    mat = scene.material
    duration = scene.duration if duration is None else check.nonnegative(
        "duration", check.number("duration", duration))
    tolerance = check.in_range("tolerance", check.number("tolerance", tolerance), 0.0, 1.0)
    dt_max = timestep_for(scene, dt)
    ratio = scene.output_interval / dt_max
    if ratio > _MAX_INT:
        raise InputError(f"output_interval = {scene.output_interval!r} is invalid: it holds more "
                         f"than {_MAX_INT} steps of {dt_max:.3g} s (LAMMPS's dump interval is a "
                         f"32-bit int; must be <= {_MAX_INT * dt_max:.3g} s)")
    output_every = max(1, math.ceil(ratio * (1 - 1e-12)))
    step = scene.output_interval / output_every
    if duration > 0 and scene.output_interval > duration * (1 + 1e-9):
        raise InputError(f"output_interval = {scene.output_interval!r} is invalid: must be <= "
                         f"the duration {duration!r} s (else the deck runs to the first dump, "
                         "past the duration)")
    if duration / step > _MAX_INT:
        raise InputError(f"duration = {duration!r} is invalid with output_interval = "
                         f"{scene.output_interval!r}: it needs {duration / step:.3g} steps of "
                         f"{step:.3g} s; LAMMPS's run takes at most 2**31 - 1")
    # as collide.dem.run: the run ends on an output, the duration rounded up to one
    outputs = math.ceil(duration / scene.output_interval - 1e-9)
    n_steps = int(outputs) * output_every
    if n_steps > _MAX_INT:
        raise InputError(f"duration = {duration!r} is invalid: it needs {n_steps:.3g} steps "
                         f"of {step:.3g} s; LAMMPS's run takes at most 2**31 - 1 (must be <= "
                         f"{_MAX_INT // output_every * output_every * step:.3g} s)")

    A = mat.A if scene.damping else 0.0
    classes = size_classes(scene.masses, tolerance=tolerance, n_classes=n_classes)
    K = classes.n_classes
    eta = damping_table(classes.masses, A or 0.0, mat.reduced_modulus, base=True)
    if scene.friction and scene.gamma_t > 0 and not A:
        raise InputError(f"damping = {scene.damping!r} is invalid with friction and gamma_t = "
                         f"{scene.gamma_t!r} > 0: LAMMPS scales the tangential damping by "
                         "the normal viscoelastic damping, which needs A > 0")
    x_gamma, delta_ref = _tangential(scene, mat)
    mu = scene.mu if scene.friction else 0.0

    # atoms: free spheres 1..n (scene order), base spheres n+1..n+m
    n, nb = scene.n, scene.n_base
    L = scene.length
    pos2 = np.concatenate([scene.positions, scene.base_positions])
    rad = np.concatenate([scene.radii, scene.base_radii])
    pos = np.column_stack([np.mod(pos2[:, 0], L), pos2[:, 1], np.zeros(n + nb)])
    vel = np.zeros((n + nb, 3))
    vel[:n, :2] = scene.velocities
    spin = np.zeros((n + nb, 3))
    if scene.rotation:  # without rotation our kernel ignores the spins; LAMMPS would not
        spin[:n, 2] = scene.spins
    types = np.concatenate([classes.index + 1, np.full(nb, K + 1)])
    r_max = float(rad.max())
    box = ((0.0, L), (float((pos[:, 1] - rad).min() - r_max),
                      float((pos[:, 1] + rad).max() + r_max)), (-r_max, r_max))

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"folder = {str(folder)!r} is invalid: cannot create it "
                         f"({exc.strerror or exc})") from None
    write_data(folder / DATA, ids=np.arange(1, n + nb + 1), types=types, radii=rad, rho=mat.rho,
               positions=pos, velocities=vel, spins=spin, box=box, n_types=K + 1,
               title=f"{scene.name}: {n} free + {nb} base spheres, {K} size classes")
    g = scene.gravity_vector
    integrate = "nve/sphere" if scene.rotation else "nve"
    lines = [HEADER.format(what=f"scene {scene.name!r}", dimension=2, boundary="p m p"),
             f"read_data       {DATA}",
             f"group           free id 1:{n}",
             (f"group           base id {n + 1}:{n + nb}" if nb else "group           base empty"),
             "",
             f"# {K} size classes (types 1..{K}), base = type {K + 1}; worst |A_eff/A - 1| = "
             f"{classes.max_error:.3e}",
             f"# eta_n0 = A Y/(1-nu^2)/m_eff(classes) with A = {fmt(A or 0.0)} s, "
             f"Y/(1-nu^2) = {fmt(mat.reduced_modulus)} Pa",
             f"# tangential: x_gamma = gamma_t/(A Y/(1-nu^2) sqrt(R delta_ref)), gamma_t = "
             f"{fmt(scene.gamma_t)} N s/m, delta_ref = {fmt(delta_ref)} m",
             "pair_style      granular",
             *pair_coeff_lines(mat.Y, mat.nu, eta, x_gamma, mu),
             "",
             f"neighbor        {fmt(max(scene.skin, 1e-3 * r_max))} bin",
             "neigh_modify    delay 0 every 1 check yes"
             + (f" exclude type {K + 1} {K + 1}" if nb else ""),
             f"timestep        {fmt(step)}",
             (f"fix             base_fixed base freeze" if nb else ""),
             f"fix             move free {integrate}",
             "fix             flat all enforce2d",
             (f"fix             grav free gravity {fmt(scene.gravity)} vector "
              f"{fmt(g[0] / scene.gravity)} {fmt(g[1] / scene.gravity)} 0.0"
              if scene.gravity > 0 else ""),
             "",
             f"thermo          {output_every}",
             "thermo_style    custom step time atoms ke",
             "thermo_modify   norm no lost error",
             f"dump            traj free custom {output_every} {DUMP} id type radius mass x y vx vy"
             " omegaz",
             "dump_modify     traj sort id time yes format float %.17g",
             f"run             {n_steps}",
             ""]
    (folder / DECK).write_text("\n".join(ln for ln in lines if ln is not None) + "\n")
    # as in a collide results folder, so collide.dem.observe.load_frames reads LAMMPS runs
    (folder / "scene.json").write_text(json.dumps(
        {"fingerprint": scene.fingerprint(), "scene": scene_to_dict(scene), "engine": "lammps"}))
    meta = {"n_free": n, "n_base": nb, "n_classes": K, "class_masses": classes.masses.tolist(),
            "a_error": classes.max_error, "a_error_base": classes.single_error,
            "a_error_pairs": classes.pair_error, "tolerance": classes.tolerance,
            "x_gamma": x_gamma, "tangential_overlap": delta_ref, "gamma_t": scene.gamma_t,
            "dt": step, "n_steps": n_steps, "output_every": output_every,
            "output_interval": scene.output_interval, "duration": n_steps * step,
            "tangential_model": "linear_nohistory (gamma_t matched at tangential_overlap)"}
    (folder / META).write_text(json.dumps(meta, indent=1))
    return LammpsExport(folder=folder, classes=classes, a_error=classes.max_error,
                        x_gamma=x_gamma, tangential_overlap=delta_ref, dt=step,
                        n_steps=n_steps, output_every=output_every)
