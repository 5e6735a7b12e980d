"""Restitution of colliding viscoelastic spheres: the two-body problem of eq. (6).

Every two-body question reduces to the one number b of eq. (6) of Pöschel,
Salueña & Schwager (2001),

.. math::

    x'' + \\tfrac54 x^{3/2} + b\\sqrt{x}\\,x' = 0,\\qquad x(0)=0,\\; x'(0)=1,
    \\qquad e = -x'(\\tau_c).

Two ends of the collision are offered (the force criterion is the default):

``end="force"``
    the total normal force (5/4) x^{3/2} + b sqrt(x) x' first falls to zero; the
    spheres then separate freely (Schwager & Pöschel 2008, delayed recovery).
``end="geometric"``
    x returns to zero (Ramírez, Pöschel, Brilliantov & Schwager 1999).

``method="ode"`` integrates with diffrax (:mod:`collide.ode`); ``method="fast"``
evaluates the shipped approximant (:mod:`collide.fast`), generated from the
mpmath reference (:mod:`collide.reference`) by ``scripts/fit_restitution.py``.

References
----------
T. Pöschel, C. Salueña and T. Schwager, Phys. Rev. E 64, 011308 (2001),
doi:10.1103/PhysRevE.64.011308.
T. Schwager and T. Pöschel, Phys. Rev. E 78, 051304 (2008), doi:10.1103/PhysRevE.78.051304.
R. Ramírez, T. Pöschel, N. V. Brilliantov and T. Schwager, Phys. Rev. E 60, 4465 (1999),
doi:10.1103/PhysRevE.60.4465.
P. Müller and T. Pöschel, Phys. Rev. E 84, 021302 (2011), doi:10.1103/PhysRevE.84.021302.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _generated as gen
from . import _validate as check
from .materials import Material, material, pair
from .scaling import naive_scale, scale

__all__ = ["restitution", "collision", "CollisionResult", "damping_parameter",
           "restitution_for", "restitution_vs_alpha", "collision_for", "pade_restitution",
           "ramirez_series", "pade_variable", "END_CRITERIA", "METHODS", "RAMIREZ_C1",
           "RAMIREZ_C2"]

END_CRITERIA = ("force", "geometric")
METHODS = ("fast", "ode")

#: Ramírez et al. (1999): e = 1 - C1 beta g^(1/5) + C2 beta^2 g^(2/5) - ..., geometric end.
RAMIREZ_C1 = 1.15344
RAMIREZ_C2 = 0.79826
# b = (5/4)^(3/5) beta g^(1/5), with beta = (3/2) A (kappa/m_eff)^(2/5) (eqs. 6-7):
# both conventions use the same kappa (eq. 2); ours adds (5/4)^(3/5) from xi_0, tau_0.
_B_PER_BETA_G = 1.25 ** 0.6

#: Müller & Pöschel (2011) Padé approximants of e in x = sqrt(beta) g^(1/10).
_PADE = {
    "1/4": ([1.0, 0.501086], [1.0, 0.501086, 1.15345, 0.577977, 0.532178]),
    "3/6": ([1.0, 1.07232, 0.574198, 0.141552],
            [1.0, 1.07232, 1.72765, 1.37842, 1.19449, 0.467273, 0.235585]),
}


def _check_b(b):
    arr = np.asarray(b)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        check.finite("b", b)  # raises with the clear message
    return check.nonnegative("b", np.asarray(b, dtype=np.float64))


def _shape_like(out, b):
    out = np.asarray(out, dtype=np.float64)
    return float(out) if np.ndim(b) == 0 else out


@dataclass(frozen=True)
class CollisionResult:
    """Outcome of one collision (or an array of them), dimensionless.

    Attributes
    ----------
    b : float or ndarray
        Damping of eq. (6).
    e : float or ndarray
        Coefficient of normal restitution, -x'(tau_c).
    duration : float or ndarray
        Collision duration tau_c in units of tau_0 (eq. 7).
    max_compression : float or ndarray
        Maximal compression in units of xi_0 (eq. 7).
    end : str
        ``"force"`` or ``"geometric"``.
    end_compression : float or ndarray
        x(tau_c) [xi_0]: 0 for the geometric end, > 0 for the force end (the spheres
        then separate freely at speed e, so the overlap vanishes at tau_c + x(tau_c)/e).
    trajectory : tuple of ndarray or None
        ``(tau, x, v)`` when requested (scalar b only).
    """

    b: float | np.ndarray
    e: float | np.ndarray
    duration: float | np.ndarray
    max_compression: float | np.ndarray
    end: str = "force"
    end_compression: float | np.ndarray | None = None
    trajectory: tuple | None = None


def collision(b, *, end="force", trajectory=False, n_points=201) -> CollisionResult:
    """Integrate the collision of eq. (6) with diffrax (:func:`collide.ode.solve`).

    Parameters
    ----------
    b : float or array_like
        Dimensionless damping, >= 0 and finite (promoted to float64).
    end : {"force", "geometric"}
        End of the collision (see the module docstring).
    trajectory : bool
        Also return ``(tau, x, v)`` at ``n_points`` points (scalar ``b`` only).

    Returns
    -------
    CollisionResult
        e, duration tau_c [tau_0], max_compression [xi_0].
    """
    from . import ode

    check.choice("end", end, END_CRITERIA)
    bb = _check_b(b)
    out = ode.solve(bb, end)
    if not np.all(out["ok"]):
        bad = np.asarray(bb).reshape(-1)[~out["ok"].reshape(-1)][0]
        raise RuntimeError(f"collision at b = {bad!r} did not reach its end event")
    traj = None
    if trajectory:
        if np.ndim(bb) != 0:
            raise ValueError(f"trajectory = {trajectory!r} is invalid: only for a scalar b")
        traj = ode.trajectory(bb, end, n=int(check.positive("n_points", n_points)))
    return CollisionResult(b=_shape_like(bb, b), e=_shape_like(out["e"], b),
                           duration=_shape_like(out["duration"], b),
                           max_compression=_shape_like(out["max_compression"], b),
                           end=end, end_compression=_shape_like(out["end_compression"], b),
                           trajectory=traj)


def restitution(b, *, end="force", method="fast"):
    """Coefficient of normal restitution e(b) of eq. (6).

    Parameters
    ----------
    b : float or array_like
        Dimensionless damping, >= 0 and finite; float32 input is promoted to float64.
    end : {"force", "geometric"}
    method : {"fast", "ode"}
        The shipped approximant (max error 1e-12 on [0, 1e3]) or the diffrax solve.

    Returns
    -------
    float or ndarray of float64
    """
    return _evaluate(b, end, method, "e", "restitution")


def duration(b, *, end="force", method="fast"):
    """Collision duration tau_c(b) in units of tau_0 (eq. 7)."""
    return _evaluate(b, end, method, "duration", "duration")


def _evaluate(b, end, method, field, fast_name):
    """``field`` of :func:`collision` (``method="ode"``) or ``fast.<fast_name>``."""
    check.choice("end", end, END_CRITERIA)
    check.choice("method", method, METHODS)
    bb = _check_b(b)
    if method == "ode":
        return getattr(collision(bb, end=end), field)
    from . import fast

    return _shape_like(getattr(fast, fast_name)(bb, end), b)


def _material(m):
    if m is None or isinstance(m, Material):
        return m
    return material(m)


def _pair(material_1, radius_1, material_2, radius_2, A):
    p = pair(_material(material_1), radius_1, _material(material_2), radius_2, A=A)
    if p.A is None:
        raise ValueError(f"A = None is invalid: the dissipative constant of "
                         f"{_material(material_1).name!r} is unknown; pass A= [s] >= 0 (CLI: --A)")
    return p


def damping_parameter(impact_speed, material_1, radius_1, material_2=None, radius_2=None, *,
                      A=None):
    """Dimensionless damping b of eq. (6) for an impact in SI units.

    .. math:: b = \\tfrac32 \\left(\\tfrac54\\right)^{3/5} A
              \\left(\\kappa/m_{\\rm eff}\\right)^{2/5} g^{1/5}\\quad\\text{(eq. 6)}

    Parameters
    ----------
    impact_speed : float or array_like
        g [m/s], > 0.
    material_1, material_2 : Material or str
        ``material_2`` defaults to ``material_1``.
    radius_1, radius_2 : float
        [m]; ``radius_2`` defaults to ``radius_1``, ``math.inf`` is a wall.
    A : float, optional
        Dissipative constant [s] overriding the materials'.
    """
    g = check.positive("impact_speed", np.asarray(impact_speed, dtype=np.float64))
    p = _pair(material_1, radius_1, material_2, radius_2, A)
    return _shape_like(gen.damping_b(p.A, p.kappa, p.m_eff, g), impact_speed)


def restitution_for(impact_speed, material_1, radius_1, material_2=None, radius_2=None, *,
                    A=None, end="force", method="fast"):
    """Coefficient of restitution of an impact in SI units: e(b(impact_speed, ...)).

    Vectorised over ``impact_speed``; see :func:`damping_parameter`, :func:`restitution`.
    """
    b = damping_parameter(impact_speed, material_1, radius_1, material_2, radius_2, A=A)
    return restitution(b, end=end, method=method)


def collision_for(impact_speed, material_1, radius_1, material_2=None, radius_2=None, *,
                  A=None, end="force", method="fast"):
    """b, e, tau_c and the duration in seconds for an impact in SI units (dict of arrays)."""
    g = check.positive("impact_speed", np.asarray(impact_speed, dtype=np.float64))
    p = _pair(material_1, radius_1, material_2, radius_2, A)
    b = gen.damping_b(p.A, p.kappa, p.m_eff, g)
    if method == "ode":
        res = collision(b, end=end)
        e, tau_c = res.e, res.duration
    else:
        e, tau_c = restitution(b, end=end, method=method), duration(b, end=end, method=method)
    return {"speed": g, "b": b, "e": e, "duration": tau_c,
            "duration_s": tau_c * gen.tau0(p.m_eff, p.kappa, g)}


def restitution_vs_alpha(system, alphas, *, correct=True, end="force", method="fast"):
    """e of a system's typical impact after scaling all lengths by each alpha.

    The impact speed scales as sqrt(alpha) (eq. 10). Under the faithful transform
    (``correct=True``, Table II) b is invariant, so e is constant; under naive
    scaling (material kept) b changes as alpha^(-9/10): alpha < 1 is more damped.

    Parameters
    ----------
    system : collide.scaling.System
        With ``impact_speed`` set and a material with known A.
    alphas : float or array_like
        Scale factors, > 0.

    Returns
    -------
    ndarray of e, shape of ``alphas``.
    """
    if system.impact_speed is None:
        raise ValueError("impact_speed = None is invalid: the system needs an impact speed > 0")
    alphas_arr = check.positive("alphas", np.asarray(alphas, dtype=np.float64))
    transform = scale if correct else naive_scale
    b = []
    for a in np.atleast_1d(alphas_arr).reshape(-1):
        s = transform(system, float(a))
        b.append(damping_parameter(s.impact_speed, s.material, s.radius))
    b = np.asarray(b).reshape(np.shape(alphas_arr))
    return _shape_like(restitution(b, end=end, method=method), alphas)


# --- published approximations -------------------------------------------------------
def pade_variable(b):
    """Müller & Pöschel's x = sqrt(beta) g^(1/10) for our b: x = sqrt(b / (5/4)^(3/5))."""
    return np.sqrt(_check_b(b) / _B_PER_BETA_G)


def pade_restitution(b, order="3/6"):
    """Müller & Pöschel (2011) Padé approximant of e, written in our b.

    .. math:: e \\approx \\frac{\\sum_k p_k x^k}{\\sum_k q_k x^k},\\quad
              x = \\sqrt{\\beta}\\,g^{1/10} = \\sqrt{b\\,(4/5)^{3/5}}

    with beta = (3/2) A (kappa/m_eff)^(2/5). ``order`` is ``"1/4"`` or ``"3/6"``.
    An approximation: see ``benchmarks/work_precision.py`` for its error.
    """
    check.choice("order", order, tuple(_PADE))
    x = pade_variable(b)
    num, den = _PADE[order]
    out = np.polyval(num[::-1], x) / np.polyval(den[::-1], x)
    return _shape_like(out, b)


def ramirez_series(b, order=2):
    """Ramírez et al. (1999) series e = 1 - C1 beta g^(1/5) + C2 (beta g^(1/5))^2 in our b.

    beta g^(1/5) = (4/5)^(3/5) b (their convention, our eqs. 6-7). Geometric end; for
    small b only.
    """
    q = _check_b(b) / _B_PER_BETA_G
    out = 1.0 - RAMIREZ_C1 * q + (RAMIREZ_C2 * q**2 if order >= 2 else 0.0)
    return _shape_like(out, b)
