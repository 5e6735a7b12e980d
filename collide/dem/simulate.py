"""Time step, state, and stepping of a scene (the pure layer under :func:`collide.dem.run`).

``initial_state(scene)`` turns a scene into arrays, ``advance(scene, state, nsteps, dt)``
returns the state ``nsteps`` steps later (a new object; the input is left alone),
``suggest_timestep(scene)`` picks the step from the collision duration.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as check
from .. import contact
from ..errors import InputError, SimulationError
from .compiling import compiled
from .kernel import BELOW_BASE, BLOCK, OK, OVERLAP, STATUS, TUNNEL, Kernel, Params
from .neighbours import min_length
from .scene import Scene

__all__ = ["State", "Arrays", "params", "SPHERE_FIELDS", "contact_forces", "SimulationError", "initial_state", "advance", "suggest_timestep",
           "collision_time", "STEPS_PER_COLLISION", "MAX_DT_FRACTION", "resolve_timestep",
           "TARGET_E_ERROR", "steps_for_error",
           "kinetic_energy", "elastic_energy", "total_energy"]

#: Default target of :func:`suggest_timestep`: the error of a two-body collision's
#: coefficient of restitution against ``restitution(b, end="force")``.
TARGET_E_ERROR = 1e-4
#: The kernel's restitution error, measured (benchmarks/dem_work_precision.py, the
#: worst over impact speeds 0.1, 1 and 10 m/s of the chute's spheres and onset phases
#: 0, 0.37, 0.81): |e - e_ref| <= E_ERROR_CONSTANT * k^-E_ERROR_ORDER for k = tau_c/dt
#: from 20 to 320 steps per collision (a fit through k = 40 and 160, raised 10 % to
#: bound every point; the order is below 2 there: the onset correction leaves a
#: residue of higher order in h^(3/2)).
E_ERROR_CONSTANT = 0.066
E_ERROR_ORDER = 1.796
#: Fewest steps per collision :func:`suggest_timestep` gives (where the fit holds).
MIN_STEPS_PER_COLLISION = 20


def steps_for_error(target_error: float) -> int:
    """Steps per collision at which the restitution error is at most ``target_error``."""
    target = check.positive("target_error", target_error)
    k = (E_ERROR_CONSTANT / target) ** (1.0 / E_ERROR_ORDER)
    return max(MIN_STEPS_PER_COLLISION, int(np.ceil(k)))


#: Default steps per collision of :func:`suggest_timestep` (from ``TARGET_E_ERROR``).
STEPS_PER_COLLISION = steps_for_error(TARGET_E_ERROR)
#: :func:`collide.dem.run` refuses dt > tau_c * MAX_DT_FRACTION unless forced.
MAX_DT_FRACTION = 1.0 / 20.0


_ARRAY = {"float": np.float64, "int": np.int64}


def _array_field(kind: str, default_empty: bool = False):
    meta = {"dtype": _ARRAY[kind]}
    return field(default=None, metadata=meta) if default_empty else field(metadata=meta)


@dataclass(frozen=True, eq=False)
class State:
    """The dynamic state of the mobile spheres at one instant (arrays read-only).

    The sphere arrays are in the user's order (that of ``scene.positions``); the
    neighbour list (the last five fields) is in its own, cell, order, ``order``
    mapping its rows to the user's indices. A state without a list (those fields
    empty, the default) gets one on its first step; with one, :func:`advance`
    rebuilds it only when the skin criterion says so, so a run cut into calls
    (and resumed from a checkpoint, which stores every field) steps exactly as
    one uninterrupted call. Every field is an array or a scalar:
    ``State(**state.as_dict())`` is the same state.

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
    order : ndarray of int, shape (n,) or (0,)
        Row r of the list is sphere ``order[r]``.
    list_start, list_index : ndarray of int
        The half list (CSR): row r's partners are rows
        ``list_index[list_start[r]:list_start[r + 1]]`` (all > r; rows >= n are
        base sphere row - n).
    list_reference : ndarray, shape (n, 2) or (0, 2)
        Positions of the list's rows when it was built [m] (the skin criterion).
    list_skin : float
        The skin it was built with [m] (NaN: no list).
    """

    step: int
    time: float
    positions: np.ndarray = _array_field("float")
    velocities: np.ndarray = _array_field("float")
    spins: np.ndarray = _array_field("float")
    accelerations: np.ndarray = _array_field("float")
    angular_accelerations: np.ndarray = _array_field("float")
    previous_accelerations: np.ndarray = _array_field("float")
    previous_angular_accelerations: np.ndarray = _array_field("float")
    order: np.ndarray = _array_field("int", True)
    list_start: np.ndarray = _array_field("int", True)
    list_index: np.ndarray = _array_field("int", True)
    list_reference: np.ndarray = _array_field("float", True)
    list_skin: float = float("nan")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            if "dtype" in f.metadata:
                value = getattr(self, f.name)
                arr = np.array(np.zeros(0) if value is None else value, dtype=f.metadata["dtype"],
                               copy=True)
                arr.setflags(write=False)
                object.__setattr__(self, f.name, arr)
        object.__setattr__(self, "step", int(self.step))
        object.__setattr__(self, "time", float(self.time))
        object.__setattr__(self, "list_skin", float(self.list_skin))

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @property
    def has_list(self) -> bool:
        """Whether the state carries a neighbour list."""
        n = len(self.positions)
        return (self.order.shape == (n,) and self.list_start.shape == (n + 1,)
                and self.list_reference.shape == (n, 2) and np.isfinite(self.list_skin))

    def without_list(self) -> "State":
        """The same state with no neighbour list (the next step builds one)."""
        return dataclasses.replace(self, order=None, list_start=None, list_index=None,
                                   list_reference=None, list_skin=float("nan"))


#: the per-sphere fields of a State, in the user's order
SPHERE_FIELDS = ("positions", "velocities", "spins", "accelerations", "angular_accelerations",
                 "previous_accelerations", "previous_angular_accelerations")
_KERNEL_NAMES = ("pos", "vel", "spin", "acc", "ang", "accp", "angp")
#: the kernel's list indices: 4 bytes (the list is read every step; the State keeps int64)
_LIST_INT = np.int32
_MAX_SPHERES = 2**31 // 32  # (a dense 2D pack lists about 2-6 partners per sphere)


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
        m = scene.masses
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


def params(scene: Scene, dt: float) -> Params:
    """The kernel's constants for ``scene`` at step ``dt`` [s] (0: forces only)."""
    g = scene.gravity_vector
    mat = scene.material
    return Params(n=scene.n, length=float(scene.length), dt=float(dt), gx=float(g[0]),
                  gy=float(g[1]), Y=float(mat.Y), nu=float(mat.nu),
                  A=float(mat.A) if scene.damping else 0.0, mu=float(scene.mu),
                  gamma_t=float(scene.gamma_t), skin=float(scene.skin),
                  max_overlap=float(scene.max_overlap),
                  max_rows=4 * (scene.n + scene.n_base) + 16,
                  y_floor=float(scene.base_positions[:, 1].min()) if scene.n_base
                  else -np.inf, block=BLOCK)


def _kernel(scene, arrays, state, capacity=None):
    """The kernel record of a state (list order if it has a list) and the list storage."""
    n = scene.n
    if n + scene.n_base > _MAX_SPHERES:
        raise InputError(f"n = {n + scene.n_base} spheres is invalid: the kernel's 32-bit "
                         f"neighbour list takes at most {_MAX_SPHERES}")
    if state.has_list and state.list_skin == scene.skin:
        order = state.order.copy()
        start = state.list_start.astype(_LIST_INT)
        ref = state.list_reference.copy()
        cap = max(int(capacity or 0), int(1.25 * state.list_index.size) + 16)
        nbr = np.empty(cap, dtype=_LIST_INT)
        nbr[:state.list_index.size] = state.list_index
        built = True
    else:
        order = np.arange(n)
        start = np.zeros(n + 1, dtype=_LIST_INT)
        ref = np.zeros((n, 2))
        nbr = np.empty(int(capacity) if capacity else 8 * (n + scene.n_base) + 16,
                       dtype=_LIST_INT)
        built = False
    # (np.take: 4-5x faster than fancy indexing for the 2-column arrays)
    mob = {name: np.take(getattr(state, f), order, axis=0)
           for name, f in zip(_KERNEL_NAMES, SPHERE_FIELDS)}
    mob["pos"] = np.concatenate([mob["pos"], arrays.base_positions])
    radii = np.concatenate([np.take(arrays.radii[:n], order), arrays.radii[n:]])
    k = Kernel(radii=radii, inv_m=np.take(arrays.inv_mass[:n], order),
               inv_I=np.take(arrays.inv_inertia[:n], order), order=order, ref=ref,
               start=start, **mob)
    return k, nbr, built


def _state(k, nbr, scene, step, time, count):
    """A State (user order) from a kernel record."""
    n = scene.n
    rows = np.empty(n, dtype=np.int64)  # user index -> row
    rows[k.order] = np.arange(n)
    user = {f: np.take(getattr(k, name)[:n], rows, axis=0)
            for name, f in zip(_KERNEL_NAMES, SPHERE_FIELDS)}
    return State(step=step, time=time, order=k.order, list_start=k.start,
                 list_index=nbr[:count], list_reference=k.ref, list_skin=scene.skin, **user)


def _flags(scene):
    return (scene.friction, scene.rotation, scene.damping)


def _run(scene, k, p, nbr, built, nsteps, threads=1):
    """The compiled kernel's ``advance(k, p, nbr, built, nsteps)`` for the scene's terms."""
    return compiled(*_flags(scene), threads, k, p, nbr)(k, p, nbr, built, nsteps)


def initial_state(scene: Scene) -> State:
    """The state at t = 0: the scene's positions, velocities and spins, with their forces
    and a neighbour list."""
    _check_geometry(scene)
    n = scene.n
    zeros = np.zeros((n, 2))
    st = State(step=0, time=0.0, positions=scene.positions, velocities=scene.velocities,
               spins=scene.spins, accelerations=zeros, angular_accelerations=np.zeros(n),
               previous_accelerations=zeros, previous_angular_accelerations=np.zeros(n))
    k, nbr, built = _kernel(scene, Arrays.of(scene), st)
    status, _, _, nbr, _, bi, bj, worst = _run(scene, k, params(scene, 0.0), nbr, built, 0)
    if status != OK:
        i, j = (int(k.order[bi]), int(k.order[bj]) if bj < n else int(bj))
        raise InputError(f"positions are invalid: spheres {i} and {j} overlap by "
                         f"{worst:.3g} of the smaller radius (max_overlap = {scene.max_overlap})")
    k.accp[:] = k.acc
    k.angp[:] = k.ang
    return _state(k, nbr, scene, 0, 0.0, int(k.start[n]))


def contact_forces(scene: Scene, positions, velocities=None, spins=None, *,
                   capacity: int | None = None, stats: dict | None = None):
    """Contact forces [N] (n, 2) and torques [N m] (n,) on the mobile spheres, in the
    user's order, at the given positions, velocities and spins (default the scene's):
    the kernel's force routine on a freshly built list, without the onset correction.
    ``capacity`` is the initial list storage (it grows as needed; ``stats`` receives
    ``capacity``, the final one, and ``max_compression``)."""
    sc = scene.replace(positions=positions,
                       velocities=scene.velocities if velocities is None else velocities,
                       spins=scene.spins if spins is None else spins)
    n = sc.n
    zeros = np.zeros((n, 2))
    st = State(step=0, time=0.0, positions=sc.positions, velocities=sc.velocities,
               spins=sc.spins, accelerations=zeros, angular_accelerations=np.zeros(n),
               previous_accelerations=zeros, previous_angular_accelerations=np.zeros(n))
    arrays = Arrays.of(sc)
    k, nbr, built = _kernel(sc, arrays, st, capacity)
    p = params(sc, 0.0)._replace(gx=0.0, gy=0.0, max_overlap=np.inf)
    _, _, _, nbr, _, _, _, worst = _run(sc, k, p, nbr, built, 0)
    if stats is not None:
        stats.update(capacity=int(nbr.size), max_compression=float(worst))
    force, torque = np.empty((n, 2)), np.empty(n)
    force[k.order] = k.acc / k.inv_m[:, None]
    torque[k.order] = k.ang / k.inv_I if sc.rotation else 0.0
    return force, torque


def _sphere_name(k, row, n):
    if row < 0:
        return None
    return int(k.order[row]) if row < n else f"base {int(row) - n}"


def advance(scene: Scene, state: State, nsteps: int, dt: float, *, arrays: Arrays | None = None,
            nbr_capacity: int | None = None, stats: dict | None = None,
            threads: int = 1) -> State:
    """The state ``nsteps`` steps of size ``dt`` [s] after ``state`` (a new object).

    Raises :class:`SimulationError` on an overlap beyond ``scene.max_overlap``
    of the smaller radius, a sphere that moved more than ``max_overlap`` of its
    radius in one step (tunnelling), a sphere below the lowest base centre, or a
    non-finite state; its ``state`` is ``state`` (the last good one, unchanged),
    its ``failed_state`` the state of the failed step, and its ``failure`` a dict
    (``what``, ``step``, ``time``, ``sphere``, ``partner``, ``message``).
    ``stats``, if given, receives ``n_builds`` (neighbour-list builds),
    ``capacity`` (the list's storage), ``max_displacement`` [m] (largest move of a
    sphere between two builds) and ``max_compression`` (largest xi / min(R_i, R_j)).
    ``nbr_capacity`` sets the initial storage of a list built in this call (it
    grows as needed). ``threads >= 2`` uses the parallel kernel (numba threads;
    bit-reproducible for a fixed count, equal to the serial kernel to rounding).
    """
    dt = check.positive("dt", dt)
    if isinstance(nsteps, bool) or int(nsteps) != nsteps or nsteps < 0:
        raise InputError(f"nsteps = {nsteps!r} is invalid: must be an integer >= 0")
    nsteps = int(nsteps)
    threads = check.integer("threads", threads, 1)
    for f in SPHERE_FIELDS[3:]:  # (positions, velocities, spins: the kernel's own check)
        bad = np.argwhere(~np.isfinite(getattr(state, f)))
        if bad.size:
            raise InputError(f"state.{f} is not finite for sphere {int(bad[0, 0])}: the "
                             "kernel would clip its force to zero (a state's accelerations "
                             "must be finite)")
    arrays = Arrays.of(scene) if arrays is None else arrays
    n = scene.n
    k, nbr, built = _kernel(scene, arrays, state, nbr_capacity)
    status, done, n_builds, nbr, max_disp, bi, bj, worst = _run(
        scene, k, params(scene, dt), nbr, built, nsteps, threads)
    if stats is not None:
        stats.update(n_builds=int(n_builds), capacity=int(nbr.size),
                     max_displacement=float(max_disp), max_compression=float(worst))
    count = int(k.start[n])
    if nsteps == 0:  # nothing to do (the call compiled or loaded the kernel)
        return state
    if status != OK:
        step = state.step + done
        t_fail = state.time + done * dt
        i, j = _sphere_name(k, bi, n), _sphere_name(k, bj, n)
        if status == OVERLAP:
            what = (f"spheres {i} and {j} overlap by {worst:.3g} of the smaller radius "
                    f"(max_overlap = {scene.max_overlap})")
        elif status == TUNNEL:
            what = (f"sphere {i} moved more than max_overlap = {scene.max_overlap} of its "
                    "radius in one step (it could pass through another)")
        elif status == BELOW_BASE:
            what = f"sphere {i} fell below the base"
        else:
            what = f"sphere {i} has a non-finite position, velocity or spin"
        msg = (f"{STATUS[status]} at t = {t_fail:.6g} s (step {step}): {what}; "
               f"dt = {dt:.3g} s is probably too large")
        err = SimulationError(msg, state=state, failure={
            "check": STATUS[status], "step": step, "time": t_fail, "sphere": i,
            "partner": j, "dt": dt, "max_compression": float(worst), "message": msg})
        err.failed_state = _state(k, nbr, scene, step, t_fail, min(count, nbr.size))
        raise err
    return _state(k, nbr, scene, state.step + nsteps, (state.step + nsteps) * dt, count)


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


def suggest_timestep(scene: Scene, steps_per_collision: float | None = None, *,
                     target_error: float | None = None) -> float:
    """Time step [s]: the shortest collision duration over a number of steps.

    The number is ``steps_per_collision`` if given, else the fewest steps at which a
    two-body collision's coefficient of restitution is within ``target_error``
    (default ``TARGET_E_ERROR`` = 1e-4) of ``restitution(b, end="force")``
    (:func:`steps_for_error`, from the measured error law of the kernel; 38 steps
    for 1e-4, against a fixed 50 before). See :func:`collision_time`. For a
    correctly scaled scene the result scales exactly as sqrt(alpha); for a naively
    scaled one tau_0 scales as alpha^(9/10) and tau_c(b) changes with b.
    """
    if steps_per_collision is not None and target_error is not None:
        raise InputError("steps_per_collision and target_error are exclusive: give one")
    if steps_per_collision is None:
        steps = steps_for_error(TARGET_E_ERROR if target_error is None else target_error)
    else:
        steps = check.positive("steps_per_collision", steps_per_collision)
    return collision_time(scene) / steps


def resolve_timestep(scene: Scene, dt: float | None = None, *, force: bool = False) -> float:
    """The step a run uses: ``dt``, else ``scene.dt``, else :func:`suggest_timestep`.

    Refuses a step above tau_c/20 (``MAX_DT_FRACTION``) unless ``force``.
    """
    dt = scene.dt if dt is None else check.positive("dt", dt)
    tau_c = collision_time(scene)
    if dt is None:
        return suggest_timestep(scene)
    if dt > MAX_DT_FRACTION * tau_c and not force:
        raise ValueError(f"dt = {dt:.4g} s is invalid: must be <= tau_c/20 = "
                         f"{MAX_DT_FRACTION * tau_c:.4g} s (collision duration tau_c = "
                         f"{tau_c:.4g} s at impact speed {scene.impact_speed:g} m/s); "
                         "pass force=True to run anyway")
    return dt


# --- energies (for tests and the time series) --------------------------------------------
def kinetic_energy(scene: Scene, state: State) -> tuple[float, float]:
    """Translational and rotational kinetic energy of the mobile spheres [J]."""
    m = scene.masses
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
    m = scene.masses
    trans, rot = kinetic_energy(scene, state)
    grav = -float(np.sum(m * (state.positions @ scene.gravity_vector)))
    return trans + rot + elastic_energy(scene, state) + grav


