"""Calibration: the dissipative constant A (with its uncertainty) from measured e(v).

The restitution of two viscoelastic spheres depends on one number (eq. 6 of
Pöschel, Salueña & Schwager 2001),

.. math:: b = \\tfrac32\\left(\\tfrac54\\right)^{3/5} A
          \\left(\\frac{\\kappa}{m_{\\rm eff}}\\right)^{2/5} g^{1/5},\\qquad e = e(b),

so measured coefficients e_i at impact speeds g_i determine A once the elastic
constants (in kappa, eq. 2), the radii and the masses are known. :func:`fit_restitution`
minimises

.. math:: \\chi^2(\\theta) = \\sum_i \\left(\\frac{e_i - e_{\\rm model}(g_i;\\theta)}
          {\\sigma_i}\\right)^2,\\qquad \\theta = (\\ln A,\\ [\\ln Y],\\ [e_0]),

with ``scipy.optimize.least_squares`` (Levenberg-Marquardt) from the best point of a
scan in b. Standard errors come from the Jacobian by JAX (through
:func:`collide.fast.restitution_jax`; Gauss-Newton covariance (J^T J)^{-1} of the
whitened residuals, i.e. times s^2 when sigma is estimated from the residuals); the 95 %
intervals from the profile likelihood: Delta chi^2 = chi^2_{1, 0.95} = 3.84 when
sigma is given, and Delta RSS / s^2 = F_{1, n-p, 0.95} when sigma is estimated.

Identifiability. e depends on A and the elastic constants only through b, i.e.
through A kappa^(2/5): measured e(v) alone cannot separate A from Y (their
correlation is exactly -1). ``fit=("A", "Y")`` therefore needs a second
observable, the contact durations tau_c(g) [s] (tau_c tau_0, eq. 7), which scale
as (m_eff/kappa)^(2/5) g^(-1/5) and pin kappa.

Misfit. Real data show losses the model has not (e(v -> 0) < 1: plasticity,
adhesion, vibration of the target). The result reports chi^2/dof (and its p-value
when sigma is given), a Spearman and a runs test of the residuals against speed,
and the speeds where the model misses by more than two sigma. The empirical
extension e = e0 e_visco(b(v)) (``fit=("A", "e0")`` or ``extension="e0"``) is
offered, labelled, and never used unless asked for.
"""

from __future__ import annotations

import csv
import math
import warnings
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy import optimize, stats

from . import _generated as gen
from . import _validate as check
from .errors import InputError
from .materials import Material, pair
from .materials import material as _material_by_name

__all__ = ["fit_restitution", "FitResult", "read_csv", "example_data", "ValidityWarning",
           "model_restitution", "yield_speed", "plot_fit", "PARAMETERS", "EXAMPLES"]

PARAMETERS = ("A", "Y", "e0")
#: shipped real data sets (collide/data/<name>.csv)
EXAMPLES = ("gugan_croquet_wood",)
_DATA = Path(__file__).with_name("data")

#: b above which A is not small against the collision time: A/tau_c = b/5.0 at the
#: elastic duration (eqs. 6-7), so b > 1 means A > 0.2 tau_c and the quasi-static
#: viscoelastic force of eq. (3) is not justified (Brilliantov et al. 1996).
B_MAX_PHYSICAL = 1.0
#: Hertz contact is quasi-static: impact speeds must be far below the sound speed.
SOUND_FRACTION = 0.01


class ValidityWarning(UserWarning):
    """The fitted model is used outside the range where it is physical."""


# --- data ----------------------------------------------------------------------------
def example_data(name: str = "gugan_croquet_wood") -> Path:
    """Path of a shipped measured data set (CSV with its source in ``#`` lines)."""
    check.choice("name", name, EXAMPLES)
    return _DATA / f"{name}.csv"


_COLUMNS = {"impact_speed": "speeds", "restitution": "e", "sigma": "sigma",
            "duration": "durations", "duration_sigma": "duration_sigma"}


def read_csv(path, *, with_durations: bool = False):
    """Read measured restitution: ``(speeds [m/s], e, sigma or None)``.

    Columns ``impact_speed`` [m/s] and ``restitution`` are required, ``sigma``
    (standard uncertainty of e) optional; ``duration`` [s] and ``duration_sigma`` [s]
    are read with ``with_durations=True`` (then a 5-tuple ending with durations and
    their sigma, each None if absent). Lines starting with ``#`` are comments. The
    order of the rows does not matter; repeated speeds are fine.

    Raises
    ------
    InputError
        Naming the file, line and column of a missing column, an empty or
        non-numeric cell, a negative speed or an e outside (0, 1].
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a spreadsheet's BOM is fine
    except OSError as exc:
        raise InputError(f"data = {str(path)!r} is invalid: cannot be read ({exc.strerror})")
    lines = [(k + 1, ln) for k, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"data = {str(path)!r} is invalid: no header line "
                         "(need columns impact_speed, restitution[, sigma])")
    header = [h.strip().lower() for h in next(csv.reader([lines[0][1]]))]
    for need in ("impact_speed", "restitution"):
        if need not in header:
            raise InputError(f"column {need!r} is missing in {path.name} line {lines[0][0]}: "
                             f"found {header}, need impact_speed, restitution[, sigma]")
    cols = {name: [] for name in header if name in _COLUMNS}
    for lineno, ln in lines[1:]:
        cells = next(csv.reader([ln]))
        if len(cells) != len(header):
            raise InputError(f"{path.name} line {lineno} = {ln!r} is invalid: has {len(cells)} "
                             f"cells, the header has {len(header)}")
        for name, cell in zip(header, cells):
            if name not in cols:
                continue
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"column {name!r} in {path.name} line {lineno} = {cell.strip()!r}"
                                 " is invalid: must be a number") from None
            if not math.isfinite(value):
                raise InputError(f"column {name!r} in {path.name} line {lineno} = {value!r} "
                                 "is invalid: must be finite")
            cols[name].append(value)
    if not cols["impact_speed"]:
        raise InputError(f"data = {str(path)!r} is invalid: no data rows")
    arrays = {k: np.asarray(v) for k, v in cols.items()}
    _check_data(arrays["impact_speed"], arrays["restitution"], arrays.get("sigma"),
                names=("impact_speed", "restitution"),
                where=lambda i: f" ({path.name} line {lines[1 + i][0]})")
    out = (arrays["impact_speed"], arrays["restitution"], arrays.get("sigma"))
    if with_durations:
        out = out + (arrays.get("duration"), arrays.get("duration_sigma"))
    return out


def _check_data(g, e, sigma, where=lambda i: "", names=("speeds", "e")):
    """Speeds > 0, e in (0, 1], sigma > 0, all finite; ``names``: the parameters (library)
    or the CSV columns the user gave."""
    for name, arr, ok, valid in ((names[0], g, g > 0, "> 0 [m/s]"),
                                 (names[1], e, (e > 0) & (e <= 1), "in (0, 1]")):
        bad = np.flatnonzero(~(ok & np.isfinite(arr)))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{name}[{i}] = {float(arr[i])!r} is invalid: must be {valid}"
                             f"{where(i)}")
    if sigma is not None:
        bad = np.flatnonzero(~((sigma > 0) & np.isfinite(sigma)))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"sigma[{i}] = {float(sigma[i])!r} is invalid: must be finite and > 0"
                             f"{where(i)}")


# --- model ---------------------------------------------------------------------------
def _jax_of_b(quantity: str, end: str):
    """e(b) or tau_c(b) as a JAX function of b (jit/grad-able): :mod:`collide.fast`'s
    jax.numpy back end, from the same shipped table as the NumPy one."""
    from . import fast

    return partial(fast.restitution_jax if quantity == "e" else fast.duration_jax, end=end)


@dataclass(frozen=True)
class _Setup:
    """Everything fixed in a fit: geometry, materials, end, which parameters vary.

    The model is written once for both array libraries (``xp`` = numpy for values,
    jax.numpy for the Jacobian); the physics is in :mod:`collide._generated`.
    """

    names: tuple  # fitted parameters, in order
    end: str
    Y1: float
    nu1: float
    Y2: float
    nu2: float
    same: bool  # material_2 is material_1 (a fitted Y changes both)
    r_eff: float
    m_eff: float

    def _kappa_A_e0(self, theta, xp):
        p = dict(zip(self.names, [theta[..., k] for k in range(len(self.names))]))
        A = xp.exp(p["A"])
        Y1 = xp.exp(p["Y"]) if "Y" in p else self.Y1
        Y2 = Y1 if self.same else self.Y2
        kappa = gen.hertz_kappa(Y1, self.nu1, Y2, self.nu2, self.r_eff)
        return kappa, A, p.get("e0", 1.0)

    def b(self, theta, g, xp=np):
        kappa, A, _ = self._kappa_A_e0(theta, xp)
        return gen.damping_b(A, kappa, self.m_eff, g)

    def e(self, theta, g, xp=np):
        kappa, A, e0 = self._kappa_A_e0(theta, xp)
        b = gen.damping_b(A, kappa, self.m_eff, g)
        return e0 * (_jax_of_b("e", self.end)(b) if xp is jnp else _fast("e", b, self.end))

    def duration(self, theta, g, xp=np):
        kappa, A, _ = self._kappa_A_e0(theta, xp)
        b = gen.damping_b(A, kappa, self.m_eff, g)
        tau = _jax_of_b("duration", self.end)(b) if xp is jnp else _fast("duration", b, self.end)
        return tau * gen.tau0(self.m_eff, kappa, g)

    def residuals(self, theta, data, xp=np):
        g, y, w_e, tau_y, w_tau = data
        r = (y - self.e(theta, g, xp)) * w_e
        if tau_y is not None:
            r = xp.concatenate([r, (tau_y - self.duration(theta, g, xp)) * w_tau])
        return r


def _fast(quantity, b, end):
    from . import fast

    b = np.asarray(b, dtype=np.float64)
    fn = fast.restitution if quantity == "e" else fast.duration
    return fn(b.reshape(-1), end).reshape(b.shape)


@partial(jax.jit, static_argnums=(0, 1, 2))
def _jacobian_jit(names, end, same, consts, theta, data):
    # the floats of the setup are traced: one compilation per (names, end, shapes)
    Y1, nu1, Y2, nu2, r_eff, m_eff = (consts[k] for k in range(6))
    setup = _Setup(names=names, end=end, Y1=Y1, nu1=nu1, Y2=Y2, nu2=nu2, same=same,
                   r_eff=r_eff, m_eff=m_eff)
    return jax.jacfwd(lambda t: setup.residuals(t, data, jnp))(theta)


def _central_jacobian(fun, t, h=1e-6):
    """Central differences (relative error ~1e-10): the search direction of the optimiser.
    The covariance uses the exact JAX Jacobian (:func:`_jacobian`)."""
    t = np.asarray(t, dtype=np.float64)
    cols = []
    for k in range(t.size):
        d = np.zeros_like(t)
        d[k] = h * max(1.0, abs(t[k]))
        cols.append((fun(t + d) - fun(t - d)) / (2 * d[k]))
    return np.stack(cols, axis=1)


def _jacobian(setup, theta, data):
    """d residuals / d theta by JAX (n_obs, p)."""
    data = tuple(None if d is None else jnp.asarray(d) for d in data)
    consts = jnp.asarray([setup.Y1, setup.nu1, setup.Y2, setup.nu2, setup.r_eff, setup.m_eff])
    return np.asarray(_jacobian_jit(setup.names, setup.end, setup.same, consts,
                                    jnp.asarray(theta), data))


def _geometry(material_1, radius_1, material_2, radius_2, wall):
    """R_eff [m] and m_eff [kg] from :func:`collide.materials.pair`; ``wall``: sphere 1
    against a fixed body (a flat wall, or a frozen sphere of ``radius_2``), m_eff = m_1."""
    r2 = math.inf if wall and radius_2 is None else radius_2
    p = pair(material_1, radius_1, material_2, r2, A=0.0)  # A is what the fit finds
    if not wall:
        return p.r_eff, p.m_eff
    return p.r_eff, gen.sphere_mass(material_1.rho, float(radius_1))


def _as_material(m, name):
    if m is None or isinstance(m, Material):
        return m
    if isinstance(m, str):
        return _material_by_name(m)
    raise InputError(f"{name} = {m!r} is invalid: must be a collide.Material or a material name")


def model_restitution(speeds, A, *, material_1, radius_1, material_2=None, radius_2=None,
                      wall=False, e0=1.0, end="force"):
    """e at ``speeds`` [m/s] for dissipative constant ``A`` [s] in the fit's geometry.

    The forward model of :func:`fit_restitution` (``wall=True``: the partner does not
    move, m_eff = m_1; it is flat, R_eff = R_1, unless ``radius_2`` is given).
    """
    m1 = _as_material(material_1, "material_1")
    m2 = _as_material(material_2, "material_2") or m1
    setup = _make_setup(("A", "e0"), end, m1, radius_1, m2, radius_2, wall)
    g = check.positive("speeds", np.asarray(speeds, dtype=np.float64))
    theta = jnp.array([math.log(check.positive("A", A)), float(e0)])
    return setup.e(theta, g)


def _make_setup(names, end, m1, radius_1, m2, radius_2, wall):
    r_eff, m_eff = _geometry(m1, radius_1, m2, radius_2, wall)
    return _Setup(names=tuple(names), end=end, Y1=m1.Y, nu1=m1.nu, Y2=m2.Y, nu2=m2.nu,
                  same=m2 is m1 or m2 == m1, r_eff=float(r_eff), m_eff=float(m_eff))


def yield_speed(yield_stress, *, material_1, radius_1, material_2=None, radius_2=None,
                wall=False):
    """Impact speed [m/s] at which the Hertz pressure first reaches yield (Johnson 1985).

    Yield starts when the maximum contact pressure p_0 = (2 E*/pi) sqrt(xi/R_eff)
    reaches 1.6 Y_yield (Johnson, Contact Mechanics, 1985, sec. 6.2); the
    compression xi_y there follows, and energy conservation
    (1/2) m_eff g^2 = (2/5) kappa xi_y^(5/2) (eq. 2) gives g_y. Here E* =
    (3/4) kappa / sqrt(R_eff) (eq. 2).
    """
    m1 = _as_material(material_1, "material_1")
    m2 = _as_material(material_2, "material_2") or m1
    sy = check.positive("yield_stress", yield_stress)
    r_eff, m_eff = _geometry(m1, radius_1, m2, radius_2, wall)
    kappa = gen.hertz_kappa(m1.Y, m1.nu, m2.Y, m2.nu, r_eff)
    e_star = 0.75 * kappa / math.sqrt(r_eff)
    xi_y = r_eff * (1.6 * sy * math.pi / (2 * e_star)) ** 2
    return math.sqrt(2 * gen.hertz_energy(xi_y, kappa) / m_eff)


# --- result --------------------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_restitution` (all arrays read-only; SI units).

    Attributes
    ----------
    parameters : tuple of str
        Fitted parameters, a subset of ("A", "Y", "e0") with "A" first.
    estimate, stderr : dict
        Best values and standard errors (Jacobian; A [s], Y [Pa], e0).
    interval : dict
        95 % profile-likelihood interval ``(low, high)`` of each parameter.
    correlation : ndarray (p, p)
        Correlation matrix of the estimates (in ln A, ln Y, e0: to first order the
        same as in A, Y, e0).
    chi2, dof, chi2_dof : float, int, float
        chi^2 at the best fit (with the sigma used), n - p and their ratio
        (1 by construction when sigma is estimated).
    chi2_pvalue : float or None
        P(chi^2_dof >= observed) when sigma was given.
    sigma_estimated : bool
        True when no sigma was given: sigma = s = sqrt(RSS/(n - p)) for every point.
    sigma : ndarray
        The sigma used for each point.
    interval_method : str
        How the interval was computed.
    speeds, e, model, residuals : ndarray
        Data, fitted e at the data and e - model.
    rms : float
        Root mean square residual.
    b_range : tuple
        b at the slowest and fastest impact for the fitted A.
    curve : dict
        ``speed``, ``e``, ``low``, ``high``: the fitted curve and its pointwise 95 % band.
    trend : dict
        Spearman rho and p of the residuals against speed; runs test z and p (normal
        approximation) of their signs in order of speed.
    failing_speeds : tuple
        Speeds [m/s] where |residual| > 2 sigma.
    residual_runs : tuple of dict
        Runs of residuals of one sign in order of speed: ``from``, ``to`` [m/s],
        ``sign`` (+1: data above the model), ``mean_z`` (mean residual / sigma). With a
        misfit these are the speed ranges where the model is too high or too low.
    misfit : bool
        The model is rejected at 5 % (chi^2 p-value when sigma is given, or a trend test).
    extension : str or None
        ``"e0"`` when the empirical factor e = e0 e_visco was fitted, with its label.
    warnings : tuple of str
        Validity warnings (also issued as :class:`ValidityWarning`).
    """

    parameters: tuple
    estimate: dict
    stderr: dict
    interval: dict
    correlation: np.ndarray
    chi2: float
    dof: int
    chi2_dof: float
    chi2_pvalue: float | None
    sigma_estimated: bool
    sigma: np.ndarray
    interval_method: str
    speeds: np.ndarray
    e: np.ndarray
    model: np.ndarray
    residuals: np.ndarray
    rms: float
    b_range: tuple
    curve: dict
    trend: dict
    failing_speeds: tuple
    residual_runs: tuple
    misfit: bool
    extension: str | None
    warnings: tuple
    end: str
    geometry: dict = field(default_factory=dict)

    @property
    def A(self) -> float:
        return self.estimate["A"]

    @property
    def A_stderr(self) -> float:
        return self.stderr["A"]

    @property
    def A_interval(self) -> tuple:
        return self.interval["A"]

    @property
    def n_points(self) -> int:
        return int(self.speeds.size)

    def as_material(self, name: str, base: Material, *, source: str = "") -> Material:
        """``base`` with the fitted A (and Y) and its standard error, named ``name``."""
        changes = {"name": name, "A": self.A, "A_stderr": self.A_stderr,
                   "A_source": source or f"collide fit ({self.n_points} points, end="
                                         f"{self.end}, 95% interval {self.A_interval[0]:.4g}-"
                                         f"{self.A_interval[1]:.4g} s)"}
        if "Y" in self.estimate:
            changes["Y"] = self.estimate["Y"]
        return base.replace(**changes)

    def to_dict(self) -> dict:
        """JSON-ready summary (keys A, A_stderr, A_interval, chi2_dof, n_points, ...);
        an unbounded interval side is None."""
        out = {"parameters": list(self.parameters), "n_points": self.n_points, "end": self.end}
        for k in self.parameters:
            out[k] = self.estimate[k]
            out[f"{k}_stderr"] = self.stderr[k]
            out[f"{k}_interval"] = list(self.interval[k])
        if len(self.parameters) > 1:
            out["correlation"] = float(self.correlation[0, 1]) if len(self.parameters) == 2 \
                else self.correlation.tolist()
            out["correlation_matrix"] = self.correlation.tolist()
        out.update(chi2=self.chi2, dof=self.dof, chi2_dof=self.chi2_dof,
                   chi2_pvalue=self.chi2_pvalue, sigma_estimated=self.sigma_estimated,
                   sigma=float(self.sigma[0]) if self.sigma_estimated else self.sigma.tolist(),
                   rms=self.rms, interval_method=self.interval_method,
                   b_range=list(self.b_range), trend=self.trend,
                   failing_speeds=list(self.failing_speeds),
                   residual_runs=list(self.residual_runs), misfit=self.misfit,
                   extension=self.extension, warnings=list(self.warnings),
                   geometry=self.geometry,
                   data={"impact_speed": self.speeds.tolist(), "restitution": self.e.tolist(),
                         "model": self.model.tolist(), "residual": self.residuals.tolist()})
        return _finite_or_none(out)


def _finite_or_none(obj):
    """inf/nan -> None (an unbounded profile side), so that the JSON is strict."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    if isinstance(obj, np.floating):
        return _finite_or_none(float(obj))
    return obj


# --- fit -----------------------------------------------------------------------------
_EXTENSION_LABEL = ("e0: empirical velocity-independent factor, e = e0 * e_visco(b(v)); "
                    "not part of the viscoelastic model")


def _ro(a):
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def fit_restitution(speeds, e, sigma=None, *, material_1, radius_1, material_2=None,
                    radius_2=None, wall=False, fit=("A",), end="force", extension=None,
                    durations=None, duration_sigma=None, yield_stress=None,
                    warn=True) -> FitResult:
    """Fit the dissipative constant A (and optionally Y or e0) to measured e(v).

    Parameters
    ----------
    speeds : array_like, shape (n,)
        Impact speeds g [m/s], > 0 (any order, repeats allowed).
    e : array_like, shape (n,)
        Measured coefficients of normal restitution, in (0, 1].
    sigma : float or array_like, optional
        Standard uncertainty of each e (weighted least squares). Without it, one
        sigma is estimated from the residuals, s^2 = RSS/(n - p), and the result
        says so (``sigma_estimated``).
    material_1 : Material or str
        Material of the sphere (its A is ignored: A is what is fitted).
    radius_1 : float
        Its radius [m].
    material_2 : Material or str, optional
        The partner's material (default: material_1).
    radius_2 : float, optional
        The partner's radius [m] (default radius_1; ``math.inf`` is a flat wall).
    wall : bool
        The partner does not move (m_eff = m_1) and is flat (R_eff = R_1), the
        usual drop test; with ``radius_2`` given, a fixed sphere of that radius.
    fit : tuple of str
        ``("A",)``, ``("A", "Y")`` (Y of material_1; needs ``durations``, see the
        module docstring) or ``("A", "e0")`` (the empirical extension).
    end : {"force", "geometric"}
        End of the collision (:mod:`collide.collision`).
    extension : {None, "e0"}
        Same as adding ``"e0"`` to ``fit``.
    durations, duration_sigma : array_like, optional
        Measured contact durations [s] at ``speeds`` (and their uncertainty).
    yield_stress : float, optional
        Yield stress [Pa] of the softer material: warn if speeds pass the yield speed.
    warn : bool
        Issue the validity warnings as :class:`ValidityWarning` (they are always in
        ``result.warnings``).

    Returns
    -------
    FitResult
    """
    from .collision import END_CRITERIA

    check.choice("end", end, END_CRITERIA)
    names = _parameter_names(fit, extension)
    m1 = _as_material(material_1, "material_1")
    m2 = _as_material(material_2, "material_2") or m1
    if m1 is None:
        raise InputError("material_1 = None is invalid: must be a collide.Material or a name")
    g = check.finite("speeds", np.atleast_1d(np.asarray(speeds, dtype=np.float64)))
    y = check.finite("e", np.atleast_1d(np.asarray(e, dtype=np.float64)))
    if g.shape != y.shape or g.ndim != 1:
        raise InputError(f"e has shape {y.shape}, speeds {g.shape}: must be equal and 1-D")
    sig = None
    if sigma is not None:
        try:
            sig = np.broadcast_to(check.finite("sigma", sigma), g.shape).astype(np.float64)
        except ValueError as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"sigma has shape {np.shape(sigma)}: must be a number or one "
                             f"per point {g.shape}") from None
    _check_data(g, y, sig)
    n, p = g.size, len(names)
    with_tau = durations is not None
    if "Y" in names and not with_tau:
        raise InputError(
            "fit = ('A', 'Y') is invalid without durations: e(v) depends on A and Y only "
            "through b ~ A (Y/(1-nu^2))^(2/5) (eq. 6), so e alone cannot separate them; give "
            "contact durations [s] (column 'duration') or fit A at an assumed Y")
    n_obs = n + (n if with_tau else 0)
    if n_obs < p or (sig is None and n_obs <= p):
        need = p + (sig is None)
        raise InputError(f"n_points = {n} is invalid: fitting {p} parameter(s)"
                         f"{' and estimating sigma' if sig is None else ''} needs at least "
                         f"{need} points")
    setup = _make_setup(names, end, m1, radius_1, m2, radius_2, wall)
    tau_y = None
    if with_tau:
        tau_y = check.positive("durations", np.asarray(durations, dtype=np.float64))
        if tau_y.shape != g.shape:
            raise InputError(f"durations has shape {tau_y.shape}: must be {g.shape}")
    w_e = 1.0 / sig if sig is not None else np.ones(n)
    w_tau = None
    if with_tau:
        w_tau = (1.0 / np.broadcast_to(check.positive("duration_sigma", duration_sigma),
                                       g.shape) if duration_sigma is not None else 1.0 / tau_y)

    def solve(theta0, data):
        res = optimize.least_squares(
            lambda t: setup.residuals(t, data), theta0,
            jac=lambda t: _central_jacobian(lambda x: setup.residuals(x, data), t),
            method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
        return res.x

    data = (g, y, w_e, tau_y, w_tau)
    theta = solve(_start(setup, g, y, w_e, m1), data)
    estimated = sig is None
    if estimated:  # one sigma for e (and one relative sigma for tau), from the residuals
        for _ in range(3 if with_tau else 1):
            r = setup.residuals(theta, (g, y, np.ones(n), tau_y, w_tau))
            dof_e = n - p if not with_tau else max(n - 1, 1)
            # floor: e is known to ~1e-16; exact synthetic data must not give s = 0
            s_e = max(math.sqrt(np.sum(r[:n] ** 2) / dof_e), 1e-15)
            w_e = np.full(n, 1.0 / s_e)
            if with_tau and duration_sigma is None:
                s_t = max(math.sqrt(np.sum(r[n:] ** 2) / max(n - 1, 1)), 1e-15)
                w_tau = w_tau / s_t
            data = (g, y, w_e, tau_y, w_tau)
            theta = solve(theta, data)
    r = setup.residuals(theta, data)
    J = _jacobian(setup, theta, data)
    chi2 = float(r @ r)
    dof = n_obs - p
    cov = _covariance(J, names)
    se_theta = np.sqrt(np.diag(cov))
    if estimated:
        thresh = float(stats.f.ppf(0.95, 1, max(dof, 1)))
        method = ("profile likelihood, Delta RSS/s^2 = F(1, n-p, 0.95) = "
                  f"{thresh:.3f} (sigma estimated from the residuals)")
    else:
        thresh = float(stats.chi2.ppf(0.95, 1))
        method = f"profile likelihood, Delta chi^2 = {thresh:.3f} (sigma given)"
    intervals = {}
    for k, name in enumerate(names):
        lo, hi = _profile(setup, theta, se_theta, k, chi2, thresh, data)
        intervals[name] = (math.exp(lo), math.exp(hi)) if name in ("A", "Y") else (lo, hi)
    est, se = {}, {}
    for k, name in enumerate(names):
        if name in ("A", "Y"):
            est[name] = math.exp(theta[k])
            se[name] = est[name] * float(se_theta[k])
        else:
            est[name] = float(theta[k])
            se[name] = float(se_theta[k])
    corr = cov / np.outer(se_theta, se_theta)
    model = setup.e(theta, g)
    resid = y - model
    sigma_used = 1.0 / np.asarray(w_e)
    b = setup.b(theta, g)
    curve = _curve(setup, theta, cov, g, estimated, dof)
    trend = _trend(g, resid)
    failing = tuple(float(v) for v in np.sort(g[np.abs(resid) > 2 * sigma_used]))
    pval = None if estimated or dof <= 0 else float(stats.chi2.sf(chi2, dof))
    misfit = bool((pval is not None and pval < 0.05) or trend["spearman_p"] < 0.05
                  or trend["runs_p"] < 0.05)
    msgs = _validity(setup, est, se, b, g, m1, m2, yield_stress, radius_1, radius_2, wall)
    if warn:
        for msg in msgs:
            warnings.warn(msg, ValidityWarning, stacklevel=2)
    geometry = {"material_1": m1.name, "material_2": m2.name, "radius_1": float(radius_1),
                "radius_2": None if radius_2 is None else float(radius_2), "wall": bool(wall),
                "r_eff": setup.r_eff, "m_eff": setup.m_eff,
                "b_at_1_m_per_s": float(setup.b(theta, 1.0))}
    return FitResult(
        parameters=names, estimate=est, stderr=se, interval=intervals, correlation=_ro(corr),
        chi2=chi2, dof=dof, chi2_dof=chi2 / dof if dof > 0 else math.inf, chi2_pvalue=pval,
        sigma_estimated=estimated, sigma=_ro(sigma_used), interval_method=method,
        speeds=_ro(g), e=_ro(y), model=_ro(model), residuals=_ro(resid),
        rms=float(np.sqrt(np.mean(resid**2))), b_range=(float(b.min()), float(b.max())),
        curve=curve, trend=trend, failing_speeds=failing,
        residual_runs=_runs(g, resid / sigma_used), misfit=misfit,
        extension=_EXTENSION_LABEL if "e0" in names else None, warnings=tuple(msgs), end=end,
        geometry=geometry)


def _parameter_names(fit, extension):
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(","))
    fit = tuple(fit)
    for name in fit:
        check.choice("fit", name, PARAMETERS)
    if extension is not None:
        check.choice("extension", extension, ("e0",))
        fit = fit + ("e0",) if "e0" not in fit else fit
    if "A" not in fit or len(set(fit)) != len(fit):
        raise InputError(f"fit = {fit!r} is invalid: must contain 'A' once, e.g. ('A',), "
                         "('A', 'Y') or ('A', 'e0')")
    return ("A",) + tuple(n for n in PARAMETERS[1:] if n in fit)


def _start(setup, g, y, w, m1):
    """Best point of a scan in b at the median speed (1e-7 .. 1e3, 61 points, vectorised)."""
    names = setup.names
    base = np.zeros(len(names))
    if "Y" in names:
        base[names.index("Y")] = math.log(m1.Y)
    if "e0" in names:
        base[names.index("e0")] = 1.0
    b_of_A1 = float(setup.b(base, float(np.median(g))))  # b at A = 1 s; b is linear in A
    thetas = np.tile(base, (61, 1))
    thetas[:, 0] = np.log(np.logspace(-7, 3, 61) / b_of_A1)
    f = setup.e(thetas[:, None, :], g[None, :])  # (61, n)
    if "e0" in names:  # e0 enters linearly: its best value in closed form
        k = names.index("e0")
        thetas[:, k] = np.sum(w**2 * y * f, axis=1) / np.sum(w**2 * f**2, axis=1)
        f = thetas[:, k:k + 1] * f
    cost = np.sum((w * (y - f)) ** 2, axis=1)
    return thetas[int(np.argmin(cost))].copy()


def _covariance(J, names):
    JTJ = J.T @ J
    try:
        cov = np.linalg.inv(JTJ)
    except np.linalg.LinAlgError:
        cov = np.full_like(JTJ, np.inf)
    if not np.all(np.isfinite(cov)) or np.linalg.cond(JTJ) > 1e14:
        raise InputError(f"fit = {names!r} is invalid for these data: the parameters are not "
                         "identifiable (singular Jacobian; e depends on A and Y only through b)")
    return cov


def _profile(setup, theta, se, k, chi2_min, thresh, data):
    """95 % profile-likelihood interval of parameter k (in the fit's variables)."""
    p = theta.size
    others = [j for j in range(p) if j != k]
    state = {"x": theta[others].copy()}

    def chi2_at(t):
        if not others:
            r = setup.residuals(np.array([t]), data)
            return float(r @ r)

        def full(x):
            th = np.empty(p)
            th[k], th[others] = t, x
            return th

        if [setup.names[j] for j in others] == ["e0"] and data[3] is None:
            # e0 enters linearly: its best value at this t in closed form
            g, y, w = data[0], data[1], data[2]
            th = full(np.ones(1))
            f = setup.e(th, g)
            e0 = float(np.sum(w**2 * y * f) / np.sum(w**2 * f**2))
            return float(np.sum((w * (y - e0 * f)) ** 2))

        res = optimize.least_squares(
            lambda x: setup.residuals(full(x), data), state["x"],
            jac=lambda x: _central_jacobian(lambda y: setup.residuals(full(y), data), x),
            method="lm", xtol=1e-12, ftol=1e-12)
        state["x"] = res.x
        return float(2 * res.cost)

    def D(t):
        return chi2_at(t) - chi2_min - thresh

    out = []
    for sign in (-1.0, 1.0):
        state["x"] = theta[others].copy()
        step = se[k] * math.sqrt(thresh) if np.isfinite(se[k]) and se[k] > 0 else 0.1
        lo_t, hi_t = theta[k], theta[k] + sign * step
        for _ in range(40):
            if D(hi_t) > 0:
                break
            lo_t, hi_t = hi_t, hi_t + sign * step
            step *= 2.0
        else:
            out.append(sign * math.inf)
            continue
        state["x"] = theta[others].copy()
        out.append(optimize.brentq(D, min(lo_t, hi_t), max(lo_t, hi_t), xtol=1e-12 * max(
            1.0, abs(theta[k])), rtol=1e-12))
    return out[0], out[1]


def _curve(setup, theta, cov, g, estimated, dof, n=200):
    lo, hi = float(g.min()), float(g.max())
    v = np.geomspace(lo / 1.2, hi * 1.2, n) if hi > lo else np.geomspace(lo / 2, lo * 2, n)
    f = setup.e(theta, v)
    Jf = -_jacobian(setup, theta, (v, np.zeros(n), np.ones(n), None, None))  # de/dtheta
    se = np.sqrt(np.einsum("ij,jk,ik->i", Jf, cov, Jf))
    z = float(stats.t.ppf(0.975, max(dof, 1))) if estimated else float(stats.norm.ppf(0.975))
    return {"speed": _ro(v), "e": _ro(f), "low": _ro(f - z * se), "high": _ro(f + z * se)}


def _trend(g, resid):
    """Spearman rank correlation and a Wald-Wolfowitz runs test, residuals vs speed."""
    out = {"spearman_rho": 0.0, "spearman_p": 1.0, "runs": 0, "runs_expected": 0.0,
           "runs_z": 0.0, "runs_p": 1.0}
    if g.size >= 3 and np.ptp(resid) > 0 and np.ptp(g) > 0:
        rho, pv = stats.spearmanr(g, resid)
        out["spearman_rho"], out["spearman_p"] = float(rho), float(pv)
    signs = np.sign(resid[np.argsort(g, kind="stable")])
    signs = signs[signs != 0]
    n1, n2 = int(np.sum(signs > 0)), int(np.sum(signs < 0))
    if n1 and n2:
        runs = 1 + int(np.sum(signs[1:] != signs[:-1]))
        mu = 2.0 * n1 * n2 / (n1 + n2) + 1.0
        var = (mu - 1.0) * (mu - 2.0) / (n1 + n2 - 1.0)
        z = (runs - mu) / math.sqrt(var) if var > 0 else 0.0
        out.update(runs=runs, runs_expected=mu, runs_z=z, runs_p=float(2 * stats.norm.sf(abs(z))))
    return out


def _runs(g, z):
    order = np.argsort(g, kind="stable")
    gs, zs = g[order], z[order]
    out, start = [], 0
    for i in range(1, gs.size + 1):
        if i == gs.size or np.sign(zs[i]) != np.sign(zs[start]):
            out.append({"from": float(gs[start]), "to": float(gs[i - 1]),
                        "sign": int(np.sign(zs[start])), "n": i - start,
                        "mean_z": float(np.mean(zs[start:i]))})
            start = i
    return tuple(out)


def _validity(setup, est, se, b, g, m1, m2, yield_stress, radius_1, radius_2, wall):
    msgs = []
    if b.max() > B_MAX_PHYSICAL:
        msgs.append(f"b = {b.max():.3g} at {g.max():.3g} m/s is > {B_MAX_PHYSICAL:g}: A is "
                    f"not small against the collision time (A/tau_c ~ b/5), outside the "
                    "quasi-static regime of the viscoelastic force (eq. 3)")
    if b.max() < 1e-6:
        msgs.append(f"b = {b.max():.3g} < 1e-6: the data show no measurable viscoelastic "
                    "dissipation at these speeds; A is poorly determined")
    Y1 = est.get("Y", m1.Y)
    c = min(math.sqrt(Y1 / m1.rho), math.sqrt((Y1 if setup.same else m2.Y) / m2.rho))
    if g.max() > SOUND_FRACTION * c:
        msgs.append(f"impact_speed = {g.max():.3g} m/s is {g.max() / c:.2%} of the sound speed "
                    f"sqrt(Y/rho) = {c:.4g} m/s (> {SOUND_FRACTION:.0%}): Hertz's quasi-static "
                    "contact does not hold")
    if yield_stress is not None:
        mat1 = m1.replace(Y=Y1) if "Y" in est else m1
        vy = yield_speed(yield_stress, material_1=mat1, radius_1=radius_1,
                         material_2=(mat1 if setup.same else m2), radius_2=radius_2, wall=wall)
        if g.max() > 0.5 * vy:
            msgs.append(f"impact_speed = {g.max():.3g} m/s reaches {g.max() / vy:.0%} of the "
                        f"yield speed {vy:.3g} m/s (yield_stress = {yield_stress:g} Pa): "
                        "plastic losses are not in the model")
    if "e0" in est and est["e0"] - 2 * se["e0"] > 1:
        msgs.append(f"e0 = {est['e0']:.6g} +- {se['e0']:.2g} > 1 is unphysical: the data do "
                    "not support a velocity-independent loss")
    return msgs



def plot_fit(result: FitResult, path, *, title: str | None = None):
    """Figure of a fit: data with error bars, the fitted curve and its 95 % band, and the
    residuals against speed. Written to ``path`` (PNG/PDF by extension)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, (ax, axr) = plt.subplots(2, 1, figsize=(6.0, 5.2), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.4]})
    c = result.curve
    label = "fit" + (" e0 * e_visco (empirical)" if result.extension else " (viscoelastic)")
    ax.fill_between(c["speed"], c["low"], c["high"], color="C0", alpha=0.25, lw=0,
                    label="95 % band")
    ax.plot(c["speed"], c["e"], color="C0", label=label)
    sig_label = "sigma estimated" if result.sigma_estimated else "sigma given"
    ax.errorbar(result.speeds, result.e, yerr=result.sigma, fmt="o", color="k", ms=4,
                capsize=2, label=f"data ({sig_label})")
    lo, hi = result.A_interval
    txt = (f"A = {result.A:.4g} s  [{lo:.4g}, {hi:.4g}]\n"
           f"chi2/dof = {result.chi2_dof:.3g}, rms = {result.rms:.2g}\n"
           f"Spearman p = {result.trend['spearman_p']:.2g}, runs p = {result.trend['runs_p']:.2g}")
    if "e0" in result.estimate:
        txt += f"\ne0 = {result.estimate['e0']:.4f} +- {result.stderr['e0']:.4f}"
    ax.text(0.02, 0.03, txt, transform=ax.transAxes, fontsize=8, va="bottom")
    ax.set_ylabel("restitution e")
    ax.legend(fontsize=8, loc="upper right")
    if title:
        ax.set_title(title, fontsize=9)
    axr.axhline(0, color="C0", lw=1)
    axr.errorbar(result.speeds, result.residuals, yerr=result.sigma, fmt="o", color="k", ms=4,
                 capsize=2)
    axr.set_xscale("log")
    axr.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    axr.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axr.set_xlabel("impact speed [m/s]")
    axr.set_ylabel("e - fit")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return Path(path)
