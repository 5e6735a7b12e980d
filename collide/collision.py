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

JAX transformations
-------------------
:func:`restitution`, :func:`duration`, :func:`damping_parameter`,
:func:`restitution_for`, :func:`collision_for` and the pure SI function
:func:`restitution_si` work under ``jax.jit``, ``jax.vmap`` and ``jax.grad``.
The rule: a NumPy or Python number in gives NumPy out (a float for a float, an
array of the same shape for an array), validated with a clear
:class:`~collide.errors.InputError`; a jax array (or tracer) in gives a jax
array out, computed in jax.numpy (float64). Concrete jax arrays are validated
like NumPy input; traced values cannot be inspected, so they are checked at run
time with ``equinox.error_if`` (an out-of-range value raises when the compiled
function runs; the message names the parameter and the valid range).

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

import sys
from dataclasses import dataclass

import numpy as np

from . import _generated as gen
from . import _validate as check
from .errors import InputError, SolverError
from .materials import Material, material, pair
from .scaling import naive_scale, scale

__all__ = ["restitution", "duration", "collision", "CollisionResult", "damping_parameter",
           "restitution_for", "restitution_si", "damping_si", "restitution_vs_alpha",
           "collision_for", "pade_restitution",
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


def _is_jax(*values):
    """True when any value is a jax array or tracer: the jax.numpy route. (Without jax
    imported there is none: collide imports jax only for the values that need it.)"""
    jax = sys.modules.get("jax")
    return jax is not None and any(isinstance(v, jax.Array) for v in values)


def _check_jax(name, value, valid, ok):
    """Validate a jax value: concretely (InputError) or, traced, with eqx.error_if."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    if not isinstance(value, jax.core.Tracer):
        arr = np.asarray(value)
        if arr.dtype == bool or np.iscomplexobj(arr):
            raise InputError(f"{name} = {value!r} is invalid: must be a real number "
                             f"(got {arr.dtype})")
        if arr.dtype == object or not np.issubdtype(arr.dtype, np.number):
            check.finite(name, value)
        checker = {"finite and >= 0": check.nonnegative, "finite and > 0": check.positive}
        checker[valid](name, np.asarray(arr, dtype=np.float64))
        return jnp.asarray(value, dtype=jnp.float64)
    x = jnp.asarray(value, dtype=jnp.float64)
    return eqx.error_if(x, ~(ok(x) & jnp.isfinite(x)), f"{name} is invalid: must be {valid}")


def _check_b_jax(b):
    return _check_jax("b", b, "finite and >= 0", lambda x: x >= 0)


def _check_b(b):
    try:
        arr = np.asarray(b)
    except (TypeError, ValueError):  # ragged nested lists and the like
        raise InputError(f"b = {b!r} is invalid: must be a real number or an array of "
                         "them, >= 0") from None
    if isinstance(b, (bool, np.bool_)) or arr.dtype == bool:
        raise InputError(f"b = {b!r} is invalid: must be a real number >= 0 (not a bool)")
    if np.iscomplexobj(arr):
        raise InputError(f"b = {b!r} is invalid: must be a real number >= 0")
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
    out = ode.solve_checked(bb, end)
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
    if _is_jax(b):
        return _evaluate_jax(b, end, method, field, fast_name)
    bb = _check_b(b)
    if method == "ode":
        return getattr(collision(bb, end=end), field)
    from . import fast

    return _shape_like(getattr(fast, fast_name)(bb, end), b)


def _evaluate_jax(b, end, method, field, fast_name):
    from . import fast

    bb = _check_b_jax(b)
    if method == "ode":
        from . import ode

        return ode.differentiable(field, end)(bb)
    return getattr(fast, f"{fast_name}_jax")(bb, end)


def _material(m, name="material_1"):
    if isinstance(m, Material):
        return m
    if not isinstance(m, str):
        raise InputError(f"{name} = {m!r} is invalid: must be a Material or a material name "
                         "(see collide.materials.MATERIALS)")
    try:
        return material(m)
    except InputError:
        raise
    except ValueError as exc:  # materials' own message (it names the closest ones)
        raise InputError(str(exc)) from None


def _pair(material_1, radius_1, material_2, radius_2, A):
    m2 = None if material_2 is None else _material(material_2, "material_2")
    try:
        p = pair(_material(material_1), radius_1, m2, radius_2, A=A)
        bad = not (np.isfinite(p.kappa) and np.isfinite(p.m_eff) and p.kappa > 0
                   and p.m_eff > 0)
    except (OverflowError, ZeroDivisionError):
        bad = True
    if bad:  # an overflow in R^3 or R^(1/2), reported against the radius that caused it
        radii = [("radius_1", radius_1)] + ([] if radius_2 is None or np.isposinf(radius_2)
                                             else [("radius_2", radius_2)])
        name, value = max(radii, key=lambda r: abs(np.log10(float(r[1]))))
        raise InputError(f"{name} = {value!r} is invalid: the pair's mass and stiffness "
                         "overflow: must give a finite mass and stiffness (about "
                         "1e-100 .. 1e100 m)")
    if p.A is None:
        raise ValueError(f"A = None is invalid: the dissipative constant of "
                         f"{_material(material_1).name!r} is unknown; pass A= [s] >= 0 (CLI: --A)")
    return p


def _pair_jax(material_1, radius_1, material_2, radius_2, A):
    """(kappa, m_eff, A) as jax values: radii and A may be traced (the materials' numbers
    are concrete); ``radius_2 = inf`` (concrete) is a wall."""
    m1 = _material(material_1)
    m2 = m1 if material_2 is None else _material(material_2, "material_2")
    if A is None:
        p = _pair(m1, 1.0, m2, None if radius_2 is None else 1.0, None)  # checks A
        A = p.A
    wall = radius_2 is not None and not _is_jax(radius_2) and np.isposinf(radius_2)
    return _pair_arrays(Y_1=m1.Y, nu_1=m1.nu, rho_1=m1.rho, radius_1=radius_1, Y_2=m2.Y,
                        nu_2=m2.nu, rho_2=m2.rho, radius_2=None if wall else radius_2,
                        wall=wall, A=A)


def _pair_arrays(*, Y_1, nu_1, rho_1, radius_1, Y_2, nu_2, rho_2, radius_2, wall, A):
    """kappa [N/m^(3/2)], m_eff [kg] and A [s] (jax), from the generated formulas (eq. 2)."""
    import jax.numpy as jnp

    pos = "finite and > 0"
    Y_1, rho_1, radius_1 = (_check_jax(n, v, pos, lambda x: x > 0) for n, v in
                            (("Y", Y_1), ("rho", rho_1), ("radius_1", radius_1)))
    nu_1 = _check_nu(nu_1, "nu")
    Y_2 = Y_1 if Y_2 is None else _check_jax("Y_2", Y_2, pos, lambda x: x > 0)
    nu_2 = nu_1 if nu_2 is None else _check_nu(nu_2, "nu_2")
    rho_2 = rho_1 if rho_2 is None else _check_jax("rho_2", rho_2, pos, lambda x: x > 0)
    A = _check_jax("A", A, "finite and >= 0", lambda x: x >= 0)
    m1 = gen.sphere_mass(rho_1, radius_1)
    if wall:
        r_eff, m_eff = radius_1, m1
    else:
        r2 = radius_1 if radius_2 is None else _check_jax("radius_2", radius_2, pos,
                                                          lambda x: x > 0)
        r_eff = gen.effective_radius(radius_1, r2)
        m_eff = gen.effective_mass(m1, gen.sphere_mass(rho_2, r2))
    kappa = gen.hertz_kappa(Y_1, nu_1, Y_2, nu_2, r_eff)
    return jnp.asarray(kappa), jnp.asarray(m_eff), A


def _check_nu(nu, name):
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    if not isinstance(nu, jax.core.Tracer):
        check.in_range(name, nu, -1.0, 0.5)
        return jnp.asarray(nu, dtype=jnp.float64)
    x = jnp.asarray(nu, dtype=jnp.float64)
    return eqx.error_if(x, ~((x > -1) & (x < 0.5)), f"{name} is invalid: must be in (-1, 0.5)")


def _speed_jax(impact_speed):
    return _check_jax("impact_speed", impact_speed, "finite and > 0", lambda x: x > 0)


def restitution_si(impact_speed, *, Y, nu, rho, A, radius_1, radius_2=None, Y_2=None,
                   nu_2=None, rho_2=None, wall=False, end="force", method="fast"):
    """e of an impact from plain SI numbers: a pure function for ``jax.grad`` and fits.

    Signature (keywords after the speed)::

        restitution_si(impact_speed, *, Y, nu, rho, A, radius_1, radius_2=None,
                       Y_2=None, nu_2=None, rho_2=None, wall=False, end="force",
                       method="fast")

    Differentiable (``jax.grad``, ``jax.jacfwd``) in ``impact_speed``, ``Y``, ``nu``,
    ``rho``, ``A``, the radii and the second body's constants; vectorised by
    broadcasting or ``jax.vmap``. NumPy input gives NumPy output (checked,
    :class:`~collide.errors.InputError`); jax input gives jax output (traced values
    checked at run time, see the module docstring).

    .. math:: e = e(b),\\quad b = \\tfrac32 \\left(\\tfrac54\\right)^{3/5} A
              \\left(\\kappa/m_{\\rm eff}\\right)^{2/5} g^{1/5}\\quad\\text{(eq. 6)},

    kappa from eq. (2) with R_eff = R_1 R_2/(R_1 + R_2), m_eff = m_1 m_2/(m_1 + m_2).

    Parameters
    ----------
    impact_speed : float or array
        g [m/s], > 0.
    Y, nu, rho : float or array
        Young modulus [Pa] > 0, Poisson ratio in (-1, 0.5), density [kg/m^3] > 0 of
        sphere 1.
    A : float or array
        Dissipative constant [s], >= 0 (eq. 3).
    radius_1 : float or array
        [m], > 0.
    radius_2 : float or array, optional
        [m], > 0; defaults to ``radius_1``. Ignored when ``wall=True``.
    Y_2, nu_2, rho_2 : float or array, optional
        Body 2 (or the wall's material, which enters kappa through Y_2, nu_2);
        default: body 1's.
    wall : bool
        A sphere on a flat rigid wall: R_eff = R_1, m_eff = m_1 (the usual lab drop).
    end : {"force", "geometric"}
    method : {"fast", "ode"}

    Returns
    -------
    float, ndarray or jax array
    """
    b = damping_si(impact_speed, Y=Y, nu=nu, rho=rho, A=A, radius_1=radius_1,
                   radius_2=radius_2, Y_2=Y_2, nu_2=nu_2, rho_2=rho_2, wall=wall)
    return restitution(b, end=end, method=method)


def damping_si(impact_speed, *, Y, nu, rho, A, radius_1, radius_2=None, Y_2=None, nu_2=None,
               rho_2=None, wall=False):
    """b of eq. (6) from plain SI numbers (arguments as :func:`restitution_si`)."""
    import jax.numpy as jnp

    values = (impact_speed, Y, nu, rho, A, radius_1, radius_2, Y_2, nu_2, rho_2)
    as_numpy = not _is_jax(*values)
    if wall is not True and wall is not False:
        raise InputError(f"wall = {wall!r} is invalid: must be True or False")
    if radius_2 is not None and not _is_jax(radius_2) and np.isposinf(radius_2):
        wall = True
    kappa, m_eff, A = _pair_arrays(Y_1=Y, nu_1=nu, rho_1=rho, radius_1=radius_1, Y_2=Y_2,
                                   nu_2=nu_2, rho_2=rho_2, radius_2=radius_2, wall=wall, A=A)
    g = _speed_jax(impact_speed)
    b = gen.damping_b(A, kappa, m_eff, g)
    if as_numpy:
        return _finite_b(np.asarray(b), impact_speed, radius_1)
    return jnp.asarray(b)


def _finite_b(b, impact_speed, radius):
    """NumPy b: an overflow reported against the inputs that caused it."""
    if not np.all(np.isfinite(b)) or np.any(b < 0):
        flat = np.asarray(b).reshape(-1)  # (name the first bad value of an array)
        raise InputError(
            f"radius_1 = {radius!r}, impact_speed = {impact_speed!r} are invalid: "
            f"b = {flat[~(np.isfinite(flat) & (flat >= 0))][0]!r} is not a finite number "
            "(overflow); keep R, g within about 1e-100 .. 1e100")
    return _shape_like(b, b)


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

    Notes
    -----
    ``impact_speed``, the radii and ``A`` may be jax arrays or tracers (``jax.grad``
    works in each); to differentiate in Y, nu, rho use :func:`restitution_si`.
    """
    if _is_jax(impact_speed, radius_1, radius_2, A):
        import jax.numpy as jnp

        kappa, m_eff, AA = _pair_jax(material_1, radius_1, material_2, radius_2, A)
        return jnp.asarray(gen.damping_b(AA, kappa, m_eff, _speed_jax(impact_speed)))
    g = np.asarray(check.positive("impact_speed", impact_speed), dtype=np.float64)
    p = _pair(material_1, radius_1, material_2, radius_2, A)
    b = gen.damping_b(p.A, p.kappa, p.m_eff, g)
    _finite_b(b, impact_speed, radius_1)
    return _shape_like(b, impact_speed)


def restitution_for(impact_speed, material_1, radius_1, material_2=None, radius_2=None, *,
                    A=None, end="force", method="fast"):
    """Coefficient of restitution of an impact in SI units: e(b(impact_speed, ...)).

    Vectorised over ``impact_speed``; see :func:`damping_parameter`, :func:`restitution`.
    Differentiable in ``impact_speed``, the radii and ``A`` (pass jax values); in the
    material constants through :func:`restitution_si`.
    """
    b = damping_parameter(impact_speed, material_1, radius_1, material_2, radius_2, A=A)
    return restitution(b, end=end, method=method)


def collision_for(impact_speed, material_1, radius_1, material_2=None, radius_2=None, *,
                  A=None, end="force", method="fast"):
    """b, e, tau_c and the duration in seconds for an impact in SI units (dict of arrays).

    jax values for ``impact_speed``, the radii or ``A`` give jax values (jit/grad/vmap).
    """
    check.choice("end", end, END_CRITERIA)
    check.choice("method", method, METHODS)
    if _is_jax(impact_speed, radius_1, radius_2, A):
        kappa, m_eff, AA = _pair_jax(material_1, radius_1, material_2, radius_2, A)
        g = _speed_jax(impact_speed)
        b = gen.damping_b(AA, kappa, m_eff, g)
        e, tau_c = restitution(b, end=end, method=method), duration(b, end=end, method=method)
        return {"speed": g, "b": b, "e": e, "duration": tau_c,
                "duration_s": tau_c * gen.tau0(m_eff, kappa, g)}
    g = np.asarray(check.positive("impact_speed", impact_speed), dtype=np.float64)
    p = _pair(material_1, radius_1, material_2, radius_2, A)
    b = gen.damping_b(p.A, p.kappa, p.m_eff, g)
    _finite_b(b, impact_speed, radius_1)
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
