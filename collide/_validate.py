"""Input checks shared by every layer: a clear :class:`~collide.errors.InputError`
(a ``ValueError``) naming the parameter, its value and the valid range, never a NaN
further down."""

from __future__ import annotations

import difflib
import math

import numpy as np

from .errors import InputError

__all__ = ["positive", "nonnegative", "finite", "in_range", "choice", "closest_names", "number",
           "integer", "flag", "result"]


def _bad(name, value, valid):
    raise InputError(f"{name} = {value!r} is invalid: must be {valid}")


def _as_array(name, value):
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        _bad(name, value, "a real number")
    if arr.size == 0:
        _bad(name, value, "non-empty")
    return arr


def _first_bad(arr, ok):
    bad = arr[~ok]
    return bad.flat[0] if bad.size else None


def finite(name, value):
    """Return ``value`` as float64 (scalar or array), refusing NaN and infinities."""
    arr = _as_array(name, value)
    ok = np.isfinite(arr)
    if not ok.all():
        _bad(name, float(_first_bad(arr, ok)), "finite")
    return arr if arr.ndim else float(arr)


def positive(name, value, allow_inf=False):
    """Finite (or +inf when ``allow_inf``) and > 0."""
    arr = _as_array(name, value)
    ok = (arr > 0) & (np.isfinite(arr) | (allow_inf & np.isposinf(arr)))
    if not ok.all():
        _bad(name, float(_first_bad(arr, ok)), "finite and > 0" if not allow_inf else "> 0")
    return arr if arr.ndim else float(arr)


def nonnegative(name, value):
    """Finite and >= 0."""
    arr = _as_array(name, value)
    ok = np.isfinite(arr) & (arr >= 0)
    if not ok.all():
        _bad(name, float(_first_bad(arr, ok)), "finite and >= 0")
    return arr if arr.ndim else float(arr)


def in_range(name, value, lo, hi, *, lo_open=True, hi_open=True):
    """Finite and inside the interval lo .. hi (open ends by default)."""
    arr = _as_array(name, value)
    ok = np.isfinite(arr)
    ok &= (arr > lo) if lo_open else (arr >= lo)
    ok &= (arr < hi) if hi_open else (arr <= hi)
    if not ok.all():
        interval = f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"
        _bad(name, float(_first_bad(arr, ok)), f"in {interval}")
    return arr if arr.ndim else float(arr)


def closest_names(name, known):
    return difflib.get_close_matches(name, list(known), n=3, cutoff=0.3)


def choice(name, value, options):
    """``value`` must be one of ``options``; the error names the closest ones."""
    if value not in options:
        close = closest_names(str(value), options) or sorted(options)
        raise InputError(f"{name} = {value!r} is invalid: must be one of {sorted(options)}"
                         f" (closest: {', '.join(close)})")
    return value


def is_number(value) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)


def number(name, value) -> float:
    """A real scalar (int or float, not bool, str, complex or an array) as float."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)) and not (
            isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"):
        raise InputError(f"{name} = {value!r} is invalid: must be a real number "
                         f"(got {type(value).__name__})")
    try:
        return float(value)
    except OverflowError:  # an int beyond float range
        raise InputError(f"{name} = {value!r} is invalid: must be a finite real number") from None


def integer(name, value, lo=None, hi=None) -> int:
    """An integer (not bool, not a float) with lo <= value <= hi."""
    rng = ("" if lo is None and hi is None else f" >= {lo}" if hi is None
           else f" <= {hi}" if lo is None else f" in [{lo}, {hi}]")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} = {value!r} is invalid: must be an integer{rng} "
                         f"(got {type(value).__name__})")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise InputError(f"{name} = {value!r} is invalid: must be an integer{rng}")
    return value


def flag(name, value) -> bool:
    """True or False (a bool or NumPy bool only)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} = {value!r} is invalid: must be True or False")
    return bool(value)


def result(name, value, cause, valid):
    """A derived quantity that must be finite and > 0; else the input that caused it is named.

    ``cause`` is ``(parameter, value)`` the user gave; ``valid`` its valid range in words.
    """
    arr = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(arr) & (arr > 0)):
        bad = float(arr[~(np.isfinite(arr) & (arr > 0))].flat[0]) if arr.ndim else float(arr)
        raise InputError(f"{cause[0]} = {cause[1]!r} is invalid: it makes {name} = {bad!r} "
                         f"(must be {valid})")
    return value


del math
