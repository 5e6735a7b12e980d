"""The DEM scene: an immutable description of a 2D granular system of spheres.

The model is the paper's 2D molecular dynamics of spheres (Pöschel, Salueña &
Schwager, Phys. Rev. E 64, 011308 (2001), doi:10.1103/PhysRevE.64.011308):
sphere centres move in the (x, y) plane, but each particle is a 3D sphere of
mass (4/3) pi rho R^3 and moment of inertia (2/5) m R^2, so that the Hertz law
(2), the viscoelastic damping (3), the material table and the restitution
library apply unchanged. x runs down the plane (periodic with period
``length``), y is perpendicular to it; gravity G is tilted by the slope:
g = G (sin theta, -cos theta).

Every field declares its dimension (:mod:`collide._dims`), so
:func:`collide.scaling.scale` and :func:`collide.scaling.naive_scale` work on
scenes: positions, radii, the base and the box scale as alpha, velocities as
sqrt(alpha), times (``dt``, ``duration``, output and checkpoint intervals) as
sqrt(alpha), the material as in Table II and gamma_t [kg/s] as alpha^(5/2)
(:data:`collide.symbolic.gamma_t_factor`); gravity, the slope and mu are invariant.

The time step and naive scaling
-------------------------------
``dt = None`` (the default of :func:`chute_scene`) means "use
:func:`collide.dem.suggest_timestep` at run time". A faithfully scaled scene
may carry a fixed ``dt``: its collision time scales exactly as sqrt(alpha),
like ``dt``. Under naive scaling tau_0 scales as alpha^(9/10) and b as
alpha^(-9/10) (eqs. 6-7), so the collision time does not follow sqrt(alpha),
and a fixed ``dt`` multiplied by sqrt(alpha) is *not* safe (about 4x too large
for alpha = 1/16); :func:`collide.dem.run` refuses a step above
tau_c/20 unless forced. Keep ``dt = None`` for scenes that will be scaled
naively, or call :meth:`Scene.replace` ``(dt=None)`` after scaling.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as check
from .._dims import label, quantity
from ..contact import sphere_mass
from ..materials import Material, material as _material

__all__ = ["Scene", "chute_scene", "scene_to_dict", "scene_from_dict", "default_gamma_t",
           "GRAVITY"]

#: Standard gravity [m/s^2].
GRAVITY = 9.81


def _array(name, value, shape_tail, n=None):
    arr = np.array(value, dtype=np.float64, copy=True)
    if arr.size == 0:
        arr = arr.reshape((0,) + shape_tail)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        want = "(n, 2)" if shape_tail else "(n,)"
        raise ValueError(f"{name} has shape {arr.shape}: must be {want}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} has {arr.shape[0]} rows: must have one per particle ({n})")
    if arr.size:
        check.finite(name, arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Scene:
    """A 2D granular system of spheres on a rough, periodic inclined plane.

    Parameters
    ----------
    positions : ndarray, shape (n, 2)
        Initial centres of the mobile spheres [m]; x along the plane, y up from it.
    radii : ndarray, shape (n,)
        Radii of the mobile spheres [m], > 0.
    base_positions : ndarray, shape (m, 2)
        Centres of the fixed spheres of the rough base [m] (may be empty).
    base_radii : ndarray, shape (m,)
        Their radii [m].
    length : float
        Period of the box in x [m]; must hold at least three interaction cells.
    material : Material
        One material for all spheres (Y, nu, rho, A of eqs. 2-3).
    mu : float
        Coulomb friction coefficient (invariant under scaling, eq. 18).
    gamma_t : float
        Tangential regularisation [N s/m]: F_t = -sign(v_t) min(gamma_t |v_t|, mu F_n).
        Scales as alpha^(5/2) under the similarity transform.
    slope_deg : float
        Inclination theta of the plane [degrees], in [0, 90).
    gravity : float
        G [m/s^2], >= 0 (invariant under scaling, eq. 10).
    velocities : ndarray, shape (n, 2)
        Initial velocities [m/s] (zeros by default).
    spins : ndarray, shape (n,)
        Initial angular velocities about z [1/s] (zeros by default).
    dt : float or None
        Time step [s]; ``None``: :func:`~collide.dem.suggest_timestep` at run time.
    duration : float
        Default simulated time of :func:`~collide.dem.run` [s].
    output_interval : float
        Simulated time between recorded frames and time-series samples [s].
    checkpoint_interval : float
        Simulated time between checkpoints [s]; an interrupted run loses at most this.
    impact_speed : float
        Largest expected impact speed [m/s], for :func:`~collide.dem.suggest_timestep`.
    skin : float, optional
        Verlet-list skin [m]: pairs closer than R_i + R_j + skin are listed;
        default 0.1 mean diameter.
    max_overlap : float
        A compression beyond this fraction of the smaller radius stops the run
        (default 0.25: the original chute reaches 0.015, naive scaling by 16 and
        49 makes the material relatively softer and reaches 0.09 and 0.15; a
        step that is too large overshoots far beyond).
    friction, rotation, damping : bool
        Which terms the compiled step contains: tangential force, integration of
        the spins (and torques), viscoelastic normal damping (A).
    name : str
        A label.
    seed : int or None
        The seed that drew the scene, for the record.
    """

    positions: np.ndarray = quantity(L=1)
    radii: np.ndarray = quantity(L=1)
    base_positions: np.ndarray = quantity(L=1)
    base_radii: np.ndarray = quantity(L=1)
    length: float = quantity(L=1)
    material: Material = label()  # nested: scaled field by field
    mu: float = quantity(material=True, default=0.1)
    gamma_t: float = quantity(M=1, T=-1, material=True, default=0.0)
    slope_deg: float = quantity(default=15.0)
    gravity: float = quantity(L=1, T=-2, default=GRAVITY)
    velocities: np.ndarray | None = quantity(L=1, T=-1, default=None)
    spins: np.ndarray | None = quantity(T=-1, default=None)
    dt: float | None = quantity(T=1, default=None)
    duration: float = quantity(T=1, default=10.0)
    output_interval: float = quantity(T=1, default=0.1)
    checkpoint_interval: float = quantity(T=1, default=2.0)
    impact_speed: float = quantity(L=1, T=-1, default=1.0)
    skin: float | None = quantity(L=1, default=None)
    max_overlap: float = quantity(default=0.25)
    friction: bool = label(default=True)
    rotation: bool = label(default=True)
    damping: bool = label(default=True)
    name: str = label(default="scene")
    seed: int | None = label(default=None)

    def __post_init__(self):
        s = object.__setattr__
        pos = _array("positions", self.positions, (2,))
        n = pos.shape[0]
        if n == 0:
            raise ValueError("positions has 0 rows: a scene needs at least one mobile sphere")
        s(self, "positions", pos)
        s(self, "radii", _array("radii", self.radii, (), n))
        check.positive("radii", self.radii)
        bpos = _array("base_positions", self.base_positions, (2,))
        s(self, "base_positions", bpos)
        s(self, "base_radii", _array("base_radii", self.base_radii, (), bpos.shape[0]))
        if bpos.shape[0]:
            check.positive("base_radii", self.base_radii)
        s(self, "velocities", _array("velocities", np.zeros((n, 2)) if self.velocities is None
                                     else self.velocities, (2,), n))
        s(self, "spins", _array("spins", np.zeros(n) if self.spins is None else self.spins, (), n))
        if not isinstance(self.material, Material):
            raise ValueError(f"material = {self.material!r} is invalid: must be a Material")
        if self.damping and self.material.A is None:
            raise ValueError(f"material.A = None is invalid for damping=True: material "
                             f"{self.material.name!r} has no known A (pass damping=False or set A)")
        s(self, "length", check.positive("length", self.length))
        s(self, "mu", check.nonnegative("mu", self.mu))
        s(self, "gamma_t", check.nonnegative("gamma_t", self.gamma_t))
        s(self, "slope_deg", check.in_range("slope_deg", self.slope_deg, 0.0, 90.0, lo_open=False))
        s(self, "gravity", check.nonnegative("gravity", self.gravity))
        if self.dt is not None:
            s(self, "dt", check.positive("dt", self.dt))
        for f in ("duration", "checkpoint_interval"):
            s(self, f, check.nonnegative(f, getattr(self, f)))
        s(self, "output_interval", check.positive("output_interval", self.output_interval))
        s(self, "impact_speed", check.positive("impact_speed", self.impact_speed))
        if self.skin is None:
            s(self, "skin", 0.2 * float(np.mean(self.radii)))
        s(self, "skin", check.nonnegative("skin", self.skin))
        s(self, "max_overlap", check.in_range("max_overlap", self.max_overlap, 0.0, 1.0))
        for f in ("friction", "rotation", "damping"):
            if not isinstance(getattr(self, f), (bool, np.bool_)):
                raise ValueError(f"{f} = {getattr(self, f)!r} is invalid: must be True or False")
            s(self, f, bool(getattr(self, f)))

    # --- derived quantities ------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of mobile spheres."""
        return int(self.positions.shape[0])

    @property
    def n_base(self) -> int:
        """Number of fixed base spheres."""
        return int(self.base_positions.shape[0])

    @property
    def masses(self) -> np.ndarray:
        """(4/3) pi rho R^3 of the mobile spheres [kg]."""
        return sphere_mass(self.material.rho, self.radii)

    @property
    def gravity_vector(self) -> np.ndarray:
        """G (sin theta, -cos theta) [m/s^2]."""
        th = math.radians(self.slope_deg)
        return np.array([self.gravity * math.sin(th), -self.gravity * math.cos(th)])

    @property
    def base_level(self) -> float:
        """Height of the base's centre line [m] (0 for an empty base): heights are above it."""
        return float(self.base_positions[:, 1].mean()) if self.n_base else 0.0

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def fingerprint(self) -> str:
        """SHA-256 of the scene's JSON form without ``duration`` and ``name``.

        Equal for scenes that give the same run: a results folder resumes
        (and extends) a run whose scene has the same fingerprint.
        """
        data = scene_to_dict(self)
        del data["duration"], data["name"]
        text = json.dumps(data, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


# --- serialisation ------------------------------------------------------------------
def scene_to_dict(scene: Scene) -> dict:
    """A JSON-ready dict of the scene (arrays as nested lists, floats exact)."""
    out = {}
    for f in dataclasses.fields(scene):
        v = getattr(scene, f.name)
        if isinstance(v, Material):
            # A's uncertainty and source (issue 10) only when set: old fingerprints hold
            v = {k: x for k, x in dataclasses.asdict(v).items()
                 if not (k in ("A_stderr", "A_source") and x in (None, ""))}
        elif isinstance(v, np.ndarray):
            v = v.tolist()
        out[f.name] = v
    return out


def scene_from_dict(data: dict) -> Scene:
    """Inverse of :func:`scene_to_dict`."""
    data = dict(data)
    data["material"] = Material(**data["material"])
    names = {f.name for f in dataclasses.fields(Scene)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(f"scene fields {sorted(unknown)} are unknown: must be among {sorted(names)}")
    return Scene(**data)


# --- the paper's chute ------------------------------------------------------------
def default_gamma_t(mean_mass: float, mean_diameter: float, gravity: float = GRAVITY) -> float:
    """The tangential regularisation used by :func:`chute_scene` [N s/m].

    The paper does not give gamma_t. We take gamma_t = 200 m sqrt(G/d): for
    the original chute (m = 1.05 kg, d = 10 cm) it is 2.1e3 N s/m, so the
    relative sliding of a pair (tangential effective mass m/7 for solid
    spheres) relaxes in m/(7 gamma_t) = 7e-5 s, a tenth of a collision
    (about 7e-4 s): at sliding speeds above mu F_n / gamma_t (5e-4 m/s for a
    particle's weight) the force is the Coulomb value mu F_n. The rule is
    built from m, d and G only, so it scales exactly as alpha^(5/2).
    """
    return 200.0 * mean_mass * math.sqrt(gravity / mean_diameter)


def _draw_diameters(rng, count, mean, poly):
    return mean * (1.0 + poly * rng.uniform(-1.0, 1.0, count))


def chute_scene(n_particles: int = 1000, length: float = 10.0, slope_deg: float = 15.0,
                mean_diameter: float = 0.10, polydispersity: float = 0.2,
                material: Material | str = "chute", mu: float = 0.1, seed: int = 0, *,
                gamma_t: float | None = None, gravity: float = GRAVITY,
                duration: float = 20.0, output_interval: float = 0.1,
                checkpoint_interval: float = 2.0, dt: float | None = None,
                impact_speed: float | None = None, skin: float | None = None,
                friction: bool = True, rotation: bool = True, damping: bool = True) -> Scene:
    """The paper's original chute: 1000 spheres flowing down a rough 10 m plane at 15 degrees.

    Diameters are uniform in mean_diameter (1 +- polydispersity) (the paper
    says only "randomly chosen with an average of 10 cm"). The base is a row
    of fixed spheres drawn from the same distribution, touching side by side
    along y = 0 and rescaled by (at most) one diameter over the length so that
    they tile the period exactly. The mobile spheres start at rest on a
    jittered square lattice of spacing 1.1 d_max above the base and settle.
    Material defaults to Table I's original (rho = 2 g/cm^3,
    Y/(1-nu^2) = 8 GPa, A = 2e-5 s) and mu = 0.1.

    Parameters
    ----------
    n_particles : int
        Number of mobile spheres, >= 1.
    length : float
        Period of the plane [m].
    slope_deg : float
        Inclination [degrees], in [0, 90).
    mean_diameter : float
        Mean diameter [m].
    polydispersity : float
        Half-width of the uniform diameter distribution relative to the mean, in [0, 1).
    material : Material or str
        Material or its name in :data:`collide.MATERIALS`.
    mu : float
        Friction coefficient.
    seed : int
        Seed of the NumPy generator that draws diameters and jitter.
    gamma_t : float, optional
        Tangential regularisation [N s/m]; default :func:`default_gamma_t`.
    impact_speed : float, optional
        Largest expected impact speed [m/s]; default sqrt(2 G 10 d), a fall
        through ten diameters (4.4 m/s for the original).
    skin : float, optional
        Verlet skin [m]; default 0.1 d.
    duration, output_interval, checkpoint_interval, dt, gravity, friction, rotation, damping
        As in :class:`Scene`.
    """
    if isinstance(n_particles, bool) or not isinstance(n_particles, (int, np.integer)) \
            or n_particles < 1:
        raise ValueError(f"n_particles = {n_particles!r} is invalid: must be an integer >= 1")
    length = check.positive("length", length)
    d = check.positive("mean_diameter", mean_diameter)
    poly = check.in_range("polydispersity", polydispersity, 0.0, 1.0, lo_open=False)
    mat = _material(material) if isinstance(material, str) else material
    rng = np.random.default_rng(seed)
    d_max = d * (1.0 + poly)
    skin = 0.1 * d if skin is None else check.nonnegative("skin", skin)
    if length <= 2 * (d_max + skin):
        raise ValueError(f"length = {length!r} is invalid: must be > {2 * (d_max + skin):g} "
                         "(twice the largest interaction range)")

    # rough base: touching spheres along y = 0, tiling the period
    base_d = []
    while sum(base_d) < length:
        base_d.append(float(_draw_diameters(rng, 1, d, poly)[0]))
    if len(base_d) > 1 and sum(base_d) - length > 0.5 * base_d[-1]:
        base_d.pop()
    base_d = np.array(base_d) * (length / sum(base_d))
    base_x = np.cumsum(base_d) - 0.5 * base_d
    base_pos = np.column_stack([base_x, np.zeros_like(base_x)])

    # mobile spheres on a jittered lattice above the base
    diam = _draw_diameters(rng, n_particles, d, poly)
    spacing = 1.1 * d_max
    per_row = max(1, int(length // spacing))
    spacing_x = length / per_row
    k = np.arange(n_particles)
    jitter = 0.05 * (spacing - d_max)
    x = (k % per_row + 0.5) * spacing_x + rng.uniform(-jitter, jitter, n_particles)
    y = base_d.max() / 2 + d_max / 2 + 0.1 * d + (k // per_row) * spacing \
        + rng.uniform(-jitter, jitter, n_particles)
    mean_mass = sphere_mass(mat.rho, d / 2)
    return Scene(
        positions=np.column_stack([x, y]), radii=diam / 2,
        base_positions=base_pos, base_radii=base_d / 2, length=length, material=mat,
        mu=mu, gamma_t=default_gamma_t(mean_mass, d, gravity if gravity > 0 else GRAVITY)
        if gamma_t is None else gamma_t,
        slope_deg=slope_deg, gravity=gravity, dt=dt, duration=duration,
        output_interval=output_interval, checkpoint_interval=checkpoint_interval,
        impact_speed=math.sqrt(2 * GRAVITY * 10 * d) if impact_speed is None else impact_speed,
        skin=skin, friction=friction, rotation=rotation,
        damping=damping, name="chute", seed=seed)
