"""How exact must a lab analogue be? The measured tolerance band of the chute.

A correctly scaled analogue needs (Y/(rho(1-nu^2)))' = alpha Y/(rho(1-nu^2)) and
A' = sqrt(alpha) A (Table II, eqs. 14-17). A real material misses them by factors

    f_E = E_candidate / E_required,   f_A = A_candidate / A_required,

with E = Y/(rho(1-nu^2)). The two-body collision depends on b (eq. 6), and
b ∝ A (kappa/m_eff)^(2/5) ∝ A E^(2/5), so the analogue's b is off by
f_b = f_A f_E^(2/5) (:func:`b_ratio`) and its elastic time scale tau_0 ∝ E^(-2/5) by
f_E^(-2/5).

``paper_figures/analogue_tolerance.py`` measured which (f_E, f_A) reproduce the
paper's chute scaled by alpha = 0.1 within the noise of an ensemble of the original
(paired tests, see that script); the band it found is shipped as
``collide/data/analogue_band.json`` and tested against by :func:`within_band`. The band
is an empirical statement about that flow (its size, duration and noise are in the
file), not a law for every granular system.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from . import _validate as check

__all__ = ["b_exponent", "b_ratio", "load_band", "within_band", "BandVerdict"]


@lru_cache(maxsize=None)
def b_exponent() -> float:
    """The exponent of kappa (so of E = Y/(rho(1-nu^2))) in b (eq. 6): 2/5, from
    :data:`collide.symbolic.b_expr`."""
    from . import symbolic  # (sympy: on first use)

    return float(symbolic.b_expr.as_powers_dict()[symbolic.kappa])


def b_ratio(elastic_ratio: float, A_ratio: float = 1.0) -> float:
    """f_b = f_A f_E^(2/5): the factor by which a mismatched analogue's b is off (eq. 6).

    Parameters
    ----------
    elastic_ratio : float
        f_E, the candidate's Y/(rho(1-nu^2)) over the required one, > 0.
    A_ratio : float
        f_A, the candidate's A over the required sqrt(alpha) A, > 0.
    """
    fe = check.positive("elastic_ratio", elastic_ratio)
    fa = check.positive("A_ratio", A_ratio)
    return fa * fe ** b_exponent()


@lru_cache(maxsize=1)
def load_band() -> dict:
    """The shipped band (``collide/data/analogue_band.json``): ``{"parameters", "data"}``."""
    text = resources.files("collide").joinpath("data/analogue_band.json").read_text()
    return json.loads(text)


@dataclass(frozen=True)
class BandVerdict:
    """Is an analogue inside the measured band?

    Attributes
    ----------
    inside : bool
        Both f_E and f_b lie within the tested points that were indistinguishable
        from the original.
    elastic_ratio, A_ratio, b_ratio : float
        f_E, f_A (1.0 when A was not given: the required A is assumed), f_b.
    A_known : bool
        Whether ``A_ratio`` was given.
    reason : str
        Which limit, if any, is exceeded.
    """

    inside: bool
    elastic_ratio: float
    A_ratio: float
    b_ratio: float
    A_known: bool
    reason: str


def within_band(elastic_ratio: float, A_ratio: float | None = None,
                band: dict | None = None) -> BandVerdict:
    """Test a candidate analogue against the measured tolerance band.

    Parameters
    ----------
    elastic_ratio : float
        f_E = candidate Y/(rho(1-nu^2)) / required (alpha times the original's), > 0.
    A_ratio : float, optional
        f_A = candidate A / required (sqrt(alpha) times the original's), > 0. ``None``
        (A unknown) assumes the required A: the verdict then holds only for an analogue
        whose A is tuned (or happens) to match.
    band : dict, optional
        The band's ``data`` (as in ``analogue_band.json``); default :func:`load_band`.

    Returns
    -------
    BandVerdict
        ``inside`` when f_E lies in ``band["elastic_factor"]["tested_inside"]`` and f_b in
        ``band["b_ratio"]["tested_inside"]`` (the theory says b and the elastic time
        scale are what a mismatch changes; the band was measured along f_E, f_A and
        combinations, so both limits apply).
    """
    fe = check.positive("elastic_ratio", elastic_ratio)
    known = A_ratio is not None
    fa = check.positive("A_ratio", A_ratio) if known else 1.0
    data = load_band()["data"] if band is None else band
    fb = b_ratio(fe, fa)
    e_lo, e_hi = data["elastic_factor"]["tested_inside"]
    b_lo, b_hi = data["b_ratio"]["tested_inside"]
    tol = 1e-9
    reasons = []
    if not e_lo * (1 - tol) <= fe <= e_hi * (1 + tol):
        reasons.append(f"f_E = {fe:.4g} outside the measured [{e_lo:g}, {e_hi:g}]")
    if not b_lo * (1 - tol) <= fb <= b_hi * (1 + tol):
        reasons.append(f"f_b = {fb:.4g} outside the measured [{b_lo:.4g}, {b_hi:.4g}]")
    if math.isnan(fb):  # pragma: no cover - positive inputs exclude it
        reasons.append("f_b is NaN")
    return BandVerdict(inside=not reasons, elastic_ratio=fe, A_ratio=fa, b_ratio=fb,
                       A_known=known, reason="; ".join(reasons) or "inside")
