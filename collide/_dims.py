"""Dimension tags for dataclass fields, read by :mod:`collide.scaling`.

A field declared as ``quantity(L=1)`` is a length, ``quantity(M=1, T=-1)`` a
damping coefficient in kg/s, and so on. ``material=True`` marks a property of
the material or contact law, which :func:`collide.scaling.naive_scale` leaves
unchanged. Fields declared with :func:`label` are not quantities (names,
flags, sources) and are never scaled.
"""

from __future__ import annotations

import dataclasses

__all__ = ["quantity", "label", "dims_of"]


def quantity(L=0, T=0, M=0, *, material=False, default=dataclasses.MISSING, **kw):
    """A dataclass field with dimension L^L T^T M^M."""
    meta = {"dim": (L, T, M), "material": material}
    return dataclasses.field(default=default, metadata=meta, **kw)


def label(*, default=dataclasses.MISSING, **kw):
    """A dataclass field that is not a physical quantity."""
    return dataclasses.field(default=default, metadata={"dim": None}, **kw)


def dims_of(obj):
    """``{name: (dim, material)}`` of a dataclass instance's declared fields."""
    out = {}
    for f in dataclasses.fields(obj):
        if "dim" not in f.metadata:
            raise TypeError(f"field {type(obj).__name__}.{f.name} declares no dimension")
        out[f.name] = (f.metadata["dim"], f.metadata.get("material", False))
    return out
