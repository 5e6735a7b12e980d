"""Time step, state, and stepping of a scene (the pure layer under :func:`collide.dem.run`).

``initial_state(scene)`` turns a scene into arrays, ``advance(scene, state, nsteps, dt)``
returns the state ``nsteps`` steps later (a new object; the input is left alone),
``suggest_timestep(scene)`` picks the step from the collision duration.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import _validate as check
from .. import contact
from ..errors import SimulationError
from .kernel import OK, OVERLAP, STATUS, make_advance, make_forces
from .neighbours import build_verlet, min_length
from .scene import Scene

__all__ = ["State", "Arrays", "SimulationError", "initial_state", "advance", "suggest_timestep",
           "collision_time", "STEPS_PER_COLLISION", "MAX_DT_FRACTION", "resolve_timestep",
           "kinetic_energy", "elastic_energy", "total_energy"]

#: Default steps per collision of :func:`suggest_timestep`.
STEPS_PER_COLLISION = 50
#: :func:`collide.dem.run` refuses dt > tau_c * MAX_DT_FRACTION unless forced.
MAX_DT_FRACTION = 1.0 / 20.0


@dataclass(frozen=True, eq=False)
class State:
    """The dynamic state of the mobile spheres at one instant (arrays read-only).

    Attributes
    ----------
    step : int
        Steps taken since t = 0.
    time : float
        Simulated time [s] (``step * dt`` of the run that made it).
    positions : ndarray, shape (n, 2)
        Centres [m]; x is wrapped into [0, length) at every neighbour-list build,
        so it may lie outside by less than half the skin.
    velocities : ndarray, shape (n, 2)
        [m/s].
    spins : ndarray, shape (n,)
        Angular velocities about z [1/s].
    accelerations : ndarray, shape (n, 2)
        [m/s^2], at this state (the velocity-Verlet force carried to the next step).
    angular_accelerations : ndarray, shape (n,)
        [1/s^2].
    previous_accelerations, previous_angular_accelerations : ndarray
        Those of the step before (for the velocity predictor; equal to the
        current ones at t = 0).
    """

    step: int
    time: float
    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    accelerations: np.ndarray
    angular_accelerations: np.ndarray
    previous_accelerations: np.ndarray
    previous_angular_accelerations: np.ndarray

    def __post_init__(self):
        for f in ("positions", "velocities", "spins", "accelerations", "angular_accelerations",
                  "previous_accelerations", "previous_angular_accelerations"):
            arr = np.array(getattr(self, f), dtype=np.float64, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, f, arr)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True, eq=False)
class Arrays:
    """The scene's constant per-sphere arrays, mobile spheres first, then the base."""

    radii: np.ndarray
    inv_mass: np.ndarray
    inv_inertia: np.ndarray
    base_positions: np.ndarray
    n: int

    @classmethod
    def of(cls, scene: Scene) -> "Arrays":
        radii = np.concatenate([scene.radii, scene.base_radii])
        m = contact.sphere_mass(scene.material.rho, scene.radii)
        inv_m = np.concatenate([1.0 / m, np.zeros(scene.n_base)])
        inv_I = np.concatenate([1.0 / contact.sphere_inertia(m, scene.radii),
                                np.zeros(scene.n_base)])
        base = np.array(scene.base_positions, dtype=np.float64)
        base[:, 0] -= scene.length * np.floor(base[:, 0] / scene.length)
        return cls(radii=radii, inv_mass=inv_m, inv_inertia=inv_I, base_positions=base, n=scene.n)


def _check_geometry(scene: Scene):
    rmax = float(max(scene.radii.max(), scene.base_radii.max() if scene.n_base else 0.0))
    need = min_length(rmax, scene.skin)
    if scene.length <= need:
        raise ValueError(f"length = {scene.length!r} is invalid: must be > {need:g} "
                         "(twice the largest interaction range 2 R_max + skin)")


def _params(scene: Scene, dt: float):
    g = scene.gravity_vector
    mat = scene.material
    return dict(length=scene.length, dt=dt, gx=float(g[0]), gy=float(g[1]), Y=mat.Y, nu=mat.nu,
                A=float(mat.A) if scene.damping else 0.0, mu=scene.mu, gamma_t=scene.gamma_t,
                skin=scene.skin, max_overlap=scene.max_overlap)


def _max_rows(scene: Scene) -> int:
    return 4 * (scene.n + scene.n_base) + 16


def _pad(mobile, N, tail=None):
    """A kernel array of N rows: the mobile rows, then ``tail`` (the base) or zeros."""
    out = np.zeros((N,) + np.shape(mobile)[1:])
    out[: len(mobile)] = mobile
    if tail is not None:
        out[len(mobile):] = tail
    return out


def _full(scene, arrays, state):
    """Kernel arrays (N rows; the base at rest) from a state."""
    N = scene.n + scene.n_base
    pos = _pad(state.positions, N, arrays.base_positions)
    return (pos,) + tuple(_pad(a, N) for a in (
        state.velocities, state.spins, state.accelerations, state.angular_accelerations,
        state.previous_accelerations, state.previous_angular_accelerations))


def _flags(scene):
    return (scene.friction, scene.rotation, scene.damping)


def initial_state(scene: Scene) -> State:
    """The state at t = 0: the scene's positions, velocities and spins, with their forces."""
    _check_geometry(scene)
    arrays = Arrays.of(scene)
    n = scene.n
    N = n + scene.n_base
    p = _params(scene, 0.0)
    pos = _pad(scene.positions, N, arrays.base_positions)
    vel, spin = _pad(scene.velocities, N), _pad(scene.spins, N)
    start = np.empty(n + 1, dtype=np.int64)
    nbr = np.empty(8 * N + 16, dtype=np.int64)
    while True:
        count = build_verlet(pos, arrays.radii, n, scene.length, scene.skin, _max_rows(scene),
                             start, nbr)
        if count <= nbr.size:
            break
        nbr = np.empty(int(1.25 * count) + 16, dtype=np.int64)
    force = np.empty((N, 2))
    torque = np.empty(N)
    st, bi, bj, worst = make_forces(*_flags(scene))(
        pos, vel, spin, arrays.radii, n, p["length"], p["Y"], p["nu"], p["A"], p["mu"],
        p["gamma_t"], p["max_overlap"], start, nbr, force, torque, 0.0)
    if st != OK:
        raise ValueError(f"positions are invalid: spheres {bi} and {bj} overlap by "
                         f"{worst:.3g} of the smaller radius (max_overlap = {scene.max_overlap})")
    acc = force[:n] * arrays.inv_mass[:n, None] + np.array([p["gx"], p["gy"]])
    ang = torque[:n] * arrays.inv_inertia[:n] if scene.rotation else np.zeros(n)
    return State(step=0, time=0.0, positions=pos[:n], velocities=vel[:n], spins=spin[:n],
                 accelerations=acc, angular_accelerations=ang, previous_accelerations=acc,
                 previous_angular_accelerations=ang)


def advance(scene: Scene, state: State, nsteps: int, dt: float, *, arrays: Arrays | None = None,
            nbr_capacity: int | None = None, stats: dict | None = None) -> State:
    """The state ``nsteps`` steps of size ``dt`` [s] after ``state`` (a new object).

    Raises :class:`SimulationError` on an overlap beyond ``scene.max_overlap``
    of the smaller radius or a non-finite state (``state`` stays valid).
    ``stats``, if given, receives ``n_builds`` (neighbour-list builds),
    ``capacity`` (its final size), ``max_displacement`` [m] (largest move of a
    sphere between two builds) and ``max_compression`` (largest xi / min(R_i, R_j)).
    """
    dt = check.positive("dt", dt)
    if isinstance(nsteps, bool) or int(nsteps) != nsteps or nsteps < 0:
        raise ValueError(f"nsteps = {nsteps!r} is invalid: must be an integer >= 0")
    nsteps = int(nsteps)
    arrays = Arrays.of(scene) if arrays is None else arrays
    pos, vel, spin, acc, ang, accp, angp = _full(scene, arrays, state)
    p = _params(scene, dt)
    N = pos.shape[0]
    nbr = np.empty(int(nbr_capacity) if nbr_capacity else 8 * N + 16, dtype=np.int64)
    status, done, n_builds, nbr, max_disp, bi, bj, worst = make_advance(*_flags(scene))(
        pos, vel, spin, acc, ang, accp, angp, arrays.radii, arrays.inv_mass, arrays.inv_inertia, scene.n,
        p["length"], dt, p["gx"], p["gy"], p["Y"], p["nu"], p["A"], p["mu"], p["gamma_t"],
        p["skin"], p["max_overlap"], _max_rows(scene), nsteps, nbr)
    if stats is not None:
        stats.update(n_builds=int(n_builds), capacity=int(nbr.size),
                     max_displacement=float(max_disp), max_compression=float(worst))
    n = scene.n
    rest = dict(velocities=vel[:n], spins=spin[:n], accelerations=acc[:n],
                angular_accelerations=ang[:n], previous_accelerations=accp[:n],
                previous_angular_accelerations=angp[:n])
    if status != OK:
        t_fail = state.time + done * dt
        what = (f"spheres {bi} and {bj} overlap by {worst:.3g} of the smaller radius "
                f"(max_overlap = {scene.max_overlap})" if status == OVERLAP
                else f"sphere {bi} has a non-finite position, velocity or spin")
        raise SimulationError(f"{STATUS[status]} at t = {t_fail:.6g} s (step {state.step + done}):"
                              f" {what}; dt = {dt:.3g} s is probably too large", state=state,
                              failure={"check": STATUS[status], "time": t_fail,
                                       "step": state.step + done, "spheres": [int(bi), int(bj)],
                                       "value": float(worst)})
    return State(step=state.step + nsteps, time=(state.step + nsteps) * dt, positions=pos[:n],
                 **rest)


# --- time step ------------------------------------------------------------------------
def collision_time(scene: Scene) -> float:
    """Shortest expected collision duration tau_c [s] of the scene.

    tau_c = tau_c(b) tau_0 (eqs. 6-7) with the force end criterion, for two
    of the smallest spheres (tau_c grows as R, and a fixed base partner has
    m_eff = m, longer still) meeting at ``scene.impact_speed``; b = 0 when the
    scene has no damping.
    """
    r = float(scene.radii.min())
    if scene.n_base:
        r = min(r, float(scene.base_radii.min()))
    mat = scene.material
    m = contact.sphere_mass(mat.rho, r)
    m_eff = contact.effective_mass(m, m)
    kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, contact.effective_radius(r, r))
    v = scene.impact_speed
    b = contact.damping_b(mat.A, kappa, m_eff, v) if scene.damping else 0.0
    return _dimensionless_duration(b) * contact.tau0(m_eff, kappa, v)


def _dimensionless_duration(b: float) -> float:
    """tau_c(b) [tau_0], force end: the shipped approximant, else the ODE solve."""
    from .. import collision

    try:
        return float(collision.duration(b, end="force", method="fast"))
    except OSError:  # approximant data not installed: solve eq. (6)
        return float(collision.collision(b, end="force").duration)


def suggest_timestep(scene: Scene, steps_per_collision: int = STEPS_PER_COLLISION) -> float:
    """Time step [s]: the shortest collision duration over ``steps_per_collision``.

    See :func:`collision_time`. With the default 50 steps a two-body collision
    reproduces ``restitution(b, end="force")`` to better than 1e-4
    (tests/test_dem_collision.py). For a correctly scaled scene the result
    scales exactly as sqrt(alpha); for a naively scaled one tau_0 scales as
    alpha^(9/10) and tau_c(b) changes with b.
    """
    steps = check.positive("steps_per_collision", steps_per_collision)
    return collision_time(scene) / steps


def resolve_timestep(scene: Scene, dt: float | None = None, *, force: bool = False) -> float:
    """The step a run uses: ``dt``, else ``scene.dt``, else :func:`suggest_timestep`.

    Refuses a step above tau_c/20 (``MAX_DT_FRACTION``) unless ``force``.
    """
    dt = scene.dt if dt is None else check.positive("dt", dt)
    tau_c = collision_time(scene)
    if dt is None:
        return tau_c / STEPS_PER_COLLISION
    if dt > MAX_DT_FRACTION * tau_c and not force:
        raise ValueError(f"dt = {dt:.4g} s is invalid: must be <= tau_c/20 = "
                         f"{MAX_DT_FRACTION * tau_c:.4g} s (collision duration tau_c = "
                         f"{tau_c:.4g} s at impact speed {scene.impact_speed:g} m/s); "
                         "pass force=True to run anyway")
    return dt


# --- energies (for tests and the time series) --------------------------------------------
def kinetic_energy(scene: Scene, state: State) -> tuple[float, float]:
    """Translational and rotational kinetic energy of the mobile spheres [J]."""
    m = contact.sphere_mass(scene.material.rho, scene.radii)
    trans = 0.5 * float(np.sum(m * np.sum(state.velocities**2, axis=1)))
    rot = 0.5 * float(np.sum(contact.sphere_inertia(m, scene.radii) * state.spins**2))
    return trans, rot


def elastic_energy(scene: Scene, state: State) -> float:
    """Hertz energy (2/5) kappa xi^(5/2) summed over all contacts [J] (direct O(N^2) sum)."""
    arrays = Arrays.of(scene)
    n = scene.n
    pos = np.vstack([state.positions, arrays.base_positions])
    r = arrays.radii
    mat = scene.material
    total = 0.0
    for i in range(n):
        d = pos[i + 1:] - pos[i]
        d[:, 0] -= scene.length * np.round(d[:, 0] / scene.length)
        dist = np.hypot(d[:, 0], d[:, 1])
        rs = r[i] + r[i + 1:]
        touch = dist < rs
        if touch.any():
            ri, rj = r[i], r[i + 1:][touch]
            kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu,
                                        contact.effective_radius(ri, rj))
            total += float(np.sum(contact.hertz_energy(rs[touch] - dist[touch], kappa)))
    return total


def total_energy(scene: Scene, state: State) -> float:
    """Kinetic + Hertz + gravitational energy [J] (gravity potential -m g.r)."""
    m = contact.sphere_mass(scene.material.rho, scene.radii)
    trans, rot = kinetic_energy(scene, state)
    grav = -float(np.sum(m * (state.positions @ scene.gravity_vector)))
    return trans + rot + elastic_energy(scene, state) + grav


