"""Similarity transform of a whole granular system (Table II of the paper).

With gravity and density held fixed and every length scaled by alpha, time
scales as sqrt(alpha) (eq. 10) and mass as alpha^3, so a quantity of
dimension L^a T^b M^c scales as alpha^(a + b/2 + 3c)
(:func:`collide.symbolic.similarity_exponent`). Every field of a system or
scene declares its dimension (:mod:`collide._dims`), so :func:`scale` is one
generic function: it gives Y' = alpha Y, (Y/(rho(1-nu^2)))' = alpha Y/(rho(1-nu^2)),
A' = sqrt(alpha) A, mu' = mu (eqs. 14-18) and gamma_t' = alpha^(5/2) gamma_t.

:func:`naive_scale` scales only the geometry (lengths, and durations and
output times by sqrt(alpha) for a fair comparison) and keeps the material.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import _validate as check
from ._dims import dims_of, label, quantity
from .materials import MATERIALS, Material
from .tolerance import b_exponent, within_band

__all__ = ["System", "scale", "naive_scale", "scale_factor", "alpha_range", "find_analogue", "Analogue",
           "table1", "PAPER_TABLE1"]


@lru_cache(maxsize=None)
def _exponent(dim: tuple) -> float:
    from . import symbolic  # (sympy: on first use)

    return float(symbolic.similarity_exponent(*dim))


def scale_factor(dim: tuple, alpha: float) -> float:
    """alpha^p for a quantity of dimension ``dim = (L, T, M)``."""
    return float(alpha) ** _exponent(tuple(dim))


def _scale_value(value, factor):
    if value is None or factor == 1.0:
        return value
    if isinstance(value, np.ndarray):
        out = value * factor
        out.setflags(write=False)
        return out
    if isinstance(value, tuple):
        return tuple(v * factor for v in value)
    return value * factor


def _transform(obj, alpha: float, naive: bool):
    if not dataclasses.is_dataclass(obj):
        raise TypeError(f"system must be a dataclass with dimension-tagged fields, got {type(obj)}")
    changes = {}
    for name, (dim, is_material) in dims_of(obj).items():
        value = getattr(obj, name)
        if dataclasses.is_dataclass(value):
            if naive and isinstance(value, Material):
                continue
            changes[name] = _transform(value, alpha, naive)
        elif dim is not None and not (naive and is_material):
            changes[name] = _scale_value(value, scale_factor(dim, alpha))
    if isinstance(obj, Material) and not naive:
        changes["name"] = f"{obj.name} (scaled, alpha={alpha:g})"
        changes["source"] = f"similarity transform of {obj.name}: {obj.source}"
    return dataclasses.replace(obj, **changes)


#: scaled quantities stay within these magnitudes (so products of a few stay finite)
_BOUNDS = (1e-100, 1e100)


def _factors(obj, naive):
    """(|value|, exponent) of every nonzero scaled number in ``obj`` (nested dataclasses too)."""
    out = []
    for name, (dim, is_material) in dims_of(obj).items():
        value = getattr(obj, name)
        if dataclasses.is_dataclass(value):
            if not (naive and isinstance(value, Material)):
                out += _factors(value, naive)
        elif dim is not None and not (naive and is_material) and value is not None:
            p = _exponent(tuple(dim))
            arr = np.abs(np.asarray(value, dtype=np.float64)).ravel()
            arr = arr[np.isfinite(arr) & (arr > 0)]
            if p != 0 and arr.size:
                out += [(float(arr.min()), p), (float(arr.max()), p)]
    return out


def alpha_range(system, naive: bool = False) -> tuple[float, float]:
    """The scale factors alpha for which every scaled quantity of ``system`` stays within
    1e-100 .. 1e100 in magnitude (the valid range of ``alpha`` for :func:`scale`)."""
    lo, hi = -np.inf, np.inf
    for v, p in _factors(system, naive):
        a = (math.log(_BOUNDS[0]) - math.log(v)) / p
        b = (math.log(_BOUNDS[1]) - math.log(v)) / p
        a, b = min(a, b), max(a, b)
        lo, hi = max(lo, a), min(hi, b)
    return math.exp(lo) if lo > -np.inf else 0.0, math.exp(hi) if hi < np.inf else np.inf


def _alpha(system, alpha, naive):
    alpha = check.positive("alpha", check.number("alpha", alpha))
    if not dataclasses.is_dataclass(system) or isinstance(system, type):
        from .errors import InputError

        raise InputError(f"system = {type(system).__name__} is invalid: must be a dataclass "
                         "with dimension-tagged fields (Material, System, Scene)")
    lo, hi = alpha_range(system, naive)
    if not lo <= alpha <= hi:
        from .errors import InputError

        raise InputError(f"alpha = {alpha!r} is invalid: must be in [{lo:.3g}, {hi:.3g}] for "
                         f"this system (beyond, a scaled quantity leaves 1e-100 .. 1e100)")
    return alpha


def scale(system, alpha: float):
    """The faithfully scaled system S' of Table II (a new object).

    Every declared quantity is multiplied by alpha^(a + b/2 + 3c); its time unit
    is sqrt(alpha) times the original's (``system.time`` scales so, and
    :func:`scale_factor` ``((0, 1, 0), alpha)`` gives the factor). ``alpha`` must
    keep every scaled quantity within 1e-100 .. 1e100 (:func:`alpha_range`).
    """
    return _transform(system, _alpha(system, alpha, False), naive=False)


def naive_scale(system, alpha: float):
    """Scale lengths (and times by sqrt(alpha)) only, keeping the material."""
    return _transform(system, _alpha(system, alpha, True), naive=True)


@dataclass(frozen=True)
class System:
    """A granular system as far as the similarity transform is concerned.

    Parameters
    ----------
    material : Material
    radius : float
        Mean particle radius [m].
    length : float
        Container (plane) length [m].
    time : float
        An observation time [s]; scales as sqrt(alpha).
    impact_speed : float or None
        A typical impact speed [m/s]; scales as sqrt(alpha).
    mu : float
        Friction coefficient (dimensionless, invariant, eq. 18).
    """

    material: Material = label()  # nested: scaled field by field
    radius: float = quantity(L=1)
    length: float = quantity(L=1, default=10.0)
    time: float = quantity(T=1, default=0.0)
    impact_speed: float | None = quantity(L=1, T=-1, default=None)
    mu: float | None = quantity(material=True, default=None)

    def __post_init__(self):
        object.__setattr__(self, "radius", check.positive("radius", self.radius))
        object.__setattr__(self, "length", check.positive("length", self.length))
        object.__setattr__(self, "time", check.nonnegative("time", self.time))
        if self.impact_speed is not None:
            object.__setattr__(self, "impact_speed",
                               check.positive("impact_speed", self.impact_speed))
        if self.mu is not None:
            object.__setattr__(self, "mu", check.nonnegative("mu", self.mu))


@dataclass(frozen=True)
class Analogue:
    """A real material ranked as a stand-in for the scaled one.

    The dissipation of a collision is set by b (eq. 6). For one-material contacts
    b is proportional to A (Y/(rho(1-nu^2)))^(2/5) at fixed geometry and speed, so
    the candidate's b over the required b is
    ``(1 + A_relative_mismatch) * (1 + relative_mismatch)^(2/5)``, the same at every
    speed; the error it makes in e(v) depends on the speed.
    """

    name: str
    elastic_constant: float  #: Y/(rho(1-nu^2)) of the candidate [m^2/s^2]
    relative_mismatch: float  #: candidate / required elastic constant - 1
    required_A: float | None  #: sqrt(alpha) A of the original [s], None if unknown
    b_relative_change: float  #: b(candidate)/b(required) - 1 from the elastic mismatch alone
    material: Material
    candidate_A: float | None = None  #: the candidate's own A [s], None if unknown
    A_relative_mismatch: float | None = None  #: candidate A / required A - 1
    b_mismatch: float | None = None  #: b(candidate)/b(required) - 1, both constants
    lab_speeds: tuple | None = None  #: lab impact speeds sqrt(alpha) g [m/s]
    e_required: tuple | None = None  #: e(v) the lab must show (= the original's)
    e_error: tuple | None = None  #: e(candidate) - e(required) at lab_speeds
    ranked_by: str = "elastic constant"  #: "b" when both A are known
    #: inside the measured tolerance band of the chute at alpha = 0.1
    #: (:func:`collide.tolerance.within_band`; A assumed as required when unknown)
    band: object = None

    @property
    def max_e_error(self) -> float | None:
        """max |e(candidate) - e(required)| over the speed range, None if not computed."""
        return None if self.e_error is None else float(max(abs(x) for x in self.e_error))


def find_analogue(material: Material, alpha: float, candidates=None, *, A=None, speeds=None,
                  radius=None, end="force") -> list[Analogue]:
    """Rank real materials as the faithfully scaled lab material of ``material``.

    The scaled system needs (Y/(rho(1-nu^2)))' = alpha Y/(rho(1-nu^2)) and A' = sqrt(alpha) A
    (Table II), i.e. the same b (eq. 6) at the scaled speeds. When the original's A
    is known (``material.A`` or ``A`` [s]) and a candidate's A is known, candidates are
    ranked by |ln(b_candidate / b_required)| (both constants); candidates without A
    follow, ranked by |ln(E_candidate / E_required)| for E = Y/(rho(1-nu^2)) (then
    b changes by (E_c/E_r)^(2/5) - 1 at the required A). Without the original's A the
    ranking is by the elastic constant alone. Each analogue also carries ``band``, the
    verdict of :func:`collide.tolerance.within_band`: whether its mismatches lie inside
    the band measured for the paper's chute at alpha = 0.1 (``paper_figures/analogue_tolerance.py``;
    with A unknown it assumes the required A).

    Parameters
    ----------
    material : Material
        The original system's material.
    alpha : float
        Length scale factor, > 0.
    candidates : iterable or dict of Material, optional
        Default: :data:`collide.materials.MATERIALS` without the paper's model "chute".
    A : float, optional
        The original's A [s] if ``material.A`` is None or to override it.
    speeds : array_like, optional
        Impact speeds of the original experiment [m/s]; with ``radius`` [m] (the
        original's particle radius) the error in e at the lab speeds sqrt(alpha) g is
        reported for each candidate (two equal spheres of radius alpha R colliding).
    end : {"force", "geometric"}
    """
    if not isinstance(material, Material):
        from .errors import InputError

        raise InputError(f"material = {material!r} is invalid: must be a Material "
                         "(e.g. collide.material('chute'))")
    alpha = _alpha(material, alpha, False)
    if A is not None:
        material = material.replace(A=check.nonnegative("A", A), A_stderr=None)
    # the paper's chute material is a model, not a material one can buy
    candidates = [m for m in MATERIALS.values() if m.name != "chute"] if candidates is None else (
        list(candidates.values()) if isinstance(candidates, dict) else list(candidates))
    target = scale(material, alpha)
    required = target.elastic_constant
    b_power = b_exponent()  # b ∝ (kappa/m)^(2/5) ∝ E^(2/5)
    lab_g = lab_r = None
    if speeds is not None and radius is not None:
        g = check.positive("speeds", np.atleast_1d(np.asarray(speeds, dtype=np.float64)))
        lab_g = g * scale_factor((1, -1, 0), alpha)
        lab_r = check.positive("radius", radius) * alpha
    e_req = None
    if lab_g is not None and target.A is not None:
        from .collision import restitution_for

        e_req = restitution_for(lab_g, target, lab_r, end=end)
    ranked = []
    for cand in candidates:
        ratio = cand.elastic_constant / required
        log_e = math.log(cand.elastic_constant) - math.log(required)  # no under/overflow
        kw = {}
        key = (1, abs(log_e))
        a_ratio = None
        if target.A is not None and cand.A is not None and target.A > 0:
            a_ratio = cand.A / target.A
            kw = dict(candidate_A=cand.A, A_relative_mismatch=a_ratio - 1.0,
                      b_mismatch=a_ratio * ratio**b_power - 1.0, ranked_by="b")
            key = (0, abs(math.log(cand.A) - math.log(target.A) + b_power * log_e)
                   if cand.A > 0 else math.inf)
            if e_req is not None:
                from .collision import restitution_for

                e_c = restitution_for(lab_g, cand, lab_r, end=end)
                kw.update(lab_speeds=tuple(lab_g.tolist()), e_required=tuple(e_req.tolist()),
                          e_error=tuple((e_c - e_req).tolist()))
        elif cand.A is not None:
            kw = dict(candidate_A=cand.A)
        if ratio > 0 and math.isfinite(ratio) and (a_ratio is None or (
                a_ratio > 0 and math.isfinite(a_ratio))):
            kw["band"] = within_band(ratio, a_ratio)
        ranked.append((key, Analogue(
            name=cand.name, elastic_constant=cand.elastic_constant,
            relative_mismatch=ratio - 1.0, required_A=target.A,
            b_relative_change=ratio**b_power - 1.0, material=cand, **kw)))
    ranked.sort(key=lambda t: t[0])
    return [a for _, a in ranked]


#: The paper's Table I as printed, in SI units (m, kg/m^3, Pa, s).
PAPER_TABLE1 = {
    "original": {"plane length": 10.0, "particle diameter": 0.10, "rho": 2000.0,
                 "Y/(1-nu^2)": 8e9, "A": 2e-5, "mu": 0.1},
    "scaled I": {"plane length": 0.625, "particle diameter": 6.25e-3, "rho": 2000.0,
                 "Y/(1-nu^2)": 0.5e9, "A": 5e-6, "mu": 0.1},
    "scaled II": {"plane length": 160.0, "particle diameter": 1.60, "rho": 2000.0,
                  "Y/(1-nu^2)": 128e9, "A": 8e-5, "mu": 0.1},
}


def table1():
    """The paper's Table I: the original chute system and its scalings by 1/16 and 16.

    Returns ``{column: {row: value}}`` in SI units (lengths [m], rho [kg/m^3],
    Y/(1-nu^2) [Pa], A [s], mu).
    """
    from .materials import material

    original = System(material=material("chute"), radius=0.05, length=10.0, mu=0.1)
    columns = {"original": original, "scaled I": scale(original, 1 / 16),
               "scaled II": scale(original, 16.0)}
    return {
        col: {"plane length": s.length, "particle diameter": 2 * s.radius,
              "rho": s.material.rho, "Y/(1-nu^2)": s.material.reduced_modulus,
              "A": s.material.A, "mu": s.mu}
        for col, s in columns.items()
    }
