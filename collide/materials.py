"""Material data with sources, and the pair quantities of a contact.

Only the combination Y/(1-nu^2) and the density enter the contact laws
(eqs. 2-3 of Pöschel, Salueña & Schwager 2001), so two materials with the
same elastic constant Y/(rho(1-nu^2)) and A give the same dynamics.
Where the dissipative constant A is not known for a material, it is ``None``:
we never invent it. A measured A (:func:`collide.calibrate.fit_restitution`)
carries its standard error and source; :func:`save_materials` and
:func:`load_materials` keep such materials in a TOML (or JSON) file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from . import _generated as gen
from . import _validate as check
from ._dims import label, quantity
from .errors import InputError

__all__ = ["Material", "Pair", "MATERIALS", "material", "pair", "load_materials",
           "save_materials"]

_PSS = "Pöschel, Salueña & Schwager, Phys. Rev. E 64, 011308 (2001), doi:10.1103/PhysRevE.64.011308"
_KL = "Kaye & Laby, Tables of Physical and Chemical Constants, 16th ed., Longman (1995), sec. 2.2.2"
_CRC = "CRC Handbook of Chemistry and Physics, 97th ed., CRC Press (2016)"
_POLY = "J. E. Mark (ed.), Physical Properties of Polymers Handbook, 2nd ed., Springer (2007)"


@dataclass(frozen=True)
class Material:
    """An isotropic elastic solid with viscoelastic damping.

    Parameters
    ----------
    name : str
    Y : float
        Young modulus [Pa], > 0.
    nu : float
        Poisson ratio, in (-1, 0.5).
    rho : float
        Density [kg/m^3], > 0.
    A : float or None
        Dissipative constant [s] of eq. (3), >= 0; ``None`` where unknown.
    source : str
        Where the numbers come from.
    A_stderr : float or None
        Standard uncertainty of A [s] where A was measured.
    A_source : str
        Where A comes from (a paper, or the fit that measured it).
    """

    name: str = label()
    Y: float = quantity(L=-1, T=-2, M=1, material=True)
    nu: float = quantity(material=True)
    rho: float = quantity(L=-3, M=1, material=True)
    A: float | None = quantity(T=1, material=True, default=None)
    source: str = label(default="")
    A_stderr: float | None = quantity(T=1, material=True, default=None)
    A_source: str = label(default="")

    def __post_init__(self):
        object.__setattr__(self, "Y", check.positive("Y", self.Y))
        object.__setattr__(self, "nu", check.in_range("nu", self.nu, -1.0, 0.5))
        object.__setattr__(self, "rho", check.positive("rho", self.rho))
        if self.A is not None:
            object.__setattr__(self, "A", check.nonnegative("A", self.A))
        if self.A_stderr is not None:
            if self.A is None:
                raise InputError(f"A_stderr = {self.A_stderr!r} is invalid: A is None")
            object.__setattr__(self, "A_stderr", check.nonnegative("A_stderr", self.A_stderr))

    @property
    def reduced_modulus(self) -> float:
        """Y/(1-nu^2) [Pa]."""
        return self.Y / (1.0 - self.nu**2)

    @property
    def elastic_constant(self) -> float:
        """Y/(rho(1-nu^2)) [m^2/s^2], the quantity that scales as alpha (eq. 15)."""
        return self.reduced_modulus / self.rho

    def replace(self, **changes) -> "Material":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Pair:
    """Quantities of a contact between two spheres (or a sphere and a wall)."""

    kappa: float  #: Hertz prefactor of eq. (2) [N/m^(3/2)]
    r_eff: float  #: effective radius [m]
    m_eff: float  #: effective mass [kg]
    A: float | None  #: dissipative constant [s]


def pair(material_1, radius_1, material_2=None, radius_2=None, *, A=None) -> Pair:
    """Pair quantities of sphere 1 (radius [m]) touching sphere 2.

    ``material_2`` defaults to ``material_1`` and ``radius_2`` to ``radius_1``;
    ``radius_2 = math.inf`` is a flat wall of material 2 (R_eff = R_1, m_eff = m_1,
    the limits of the generated formulas). ``A`` [s] overrides the pair's
    dissipative constant; otherwise both materials must agree on it.
    """
    material_2 = material_1 if material_2 is None else material_2
    r1 = check.positive("radius_1", radius_1)
    r2 = r1 if radius_2 is None else check.positive("radius_2", radius_2, allow_inf=True)
    m1 = gen.sphere_mass(material_1.rho, r1)
    if r2 == math.inf:
        r_eff, m_eff = r1, m1
    else:
        r_eff = gen.effective_radius(r1, r2)
        m_eff = gen.effective_mass(m1, gen.sphere_mass(material_2.rho, r2))
    kappa = gen.hertz_kappa(material_1.Y, material_1.nu, material_2.Y, material_2.nu, r_eff)
    if A is None:
        if material_1.A != material_2.A:
            raise ValueError(
                f"A = ({material_1.A!r}, {material_2.A!r}) is invalid: the two materials must "
                "share one dissipative constant, or pass A= for the pair")
        A = material_1.A
    else:
        A = check.nonnegative("A", A)
    return Pair(kappa=kappa, r_eff=r_eff, m_eff=m_eff, A=A)


def _m(name, Y, nu, rho, source, A=None):
    return Material(name=name, Y=Y, nu=nu, rho=rho, A=A, source=source)


#: Real materials with textbook values (room temperature). A is known only for
#: the paper's chute material.
MATERIALS: dict[str, Material] = {m.name: m for m in [
    _m("steel", 20.6e10, 0.29, 7700.0, _PSS + " (worked example)"),
    _m("plexiglass", 0.32e10, 0.35, 1200.0, _PSS + " (worked example)"),
    _m("glass", 7.1e10, 0.22, 2500.0, _KL + " (crown glass)"),
    _m("quartz", 7.3e10, 0.17, 2200.0, _CRC + " (fused quartz)"),
    _m("granite", 5.0e10, 0.25, 2650.0,
       "Jaeger, Cook & Zimmerman, Fundamentals of Rock Mechanics, 4th ed., Blackwell (2007)"),
    _m("aluminium", 7.03e10, 0.345, 2700.0, _KL),
    _m("brass", 10.06e10, 0.35, 8500.0, _KL + " (70Cu/30Zn)"),
    _m("copper", 12.98e10, 0.343, 8960.0, _KL),
    _m("lead", 1.61e10, 0.44, 11340.0, _KL),
    _m("titanium", 11.6e10, 0.32, 4510.0, _CRC),
    _m("ice", 9.3e9, 0.33, 917.0, "Petrenko & Whitworth, Physics of Ice, Oxford (1999)"),
    _m("nylon", 2.8e9, 0.40, 1140.0, _POLY + " (nylon 6,6)"),
    _m("ptfe", 0.5e9, 0.46, 2200.0, _POLY),
    _m("polypropylene", 1.5e9, 0.42, 905.0, _POLY),
    _m("rubber", 5.0e6, 0.49, 930.0,
       "A. N. Gent (ed.), Engineering with Rubber, 3rd ed., Hanser (2012) (natural, vulcanised)"),
    # Table I gives only Y/(1-nu^2) = 8 GPa; nu = 0 puts all of it in Y.
    _m("chute", 8.0e9, 0.0, 2000.0, _PSS + ", Table I (original system)", A=2e-5),
]}

_ALIASES = {"pmma": "plexiglass", "acrylic": "plexiglass", "aluminum": "aluminium",
            "teflon": "ptfe", "silica": "quartz", "paper": "chute"}


def material(name: str, table: dict | None = None) -> Material:
    """The material called ``name`` (case-insensitive) from ``table``, then :data:`MATERIALS`.

    ``table`` is an extra ``{name: Material}`` mapping, e.g. from :func:`load_materials`;
    its entries take precedence.
    """
    key = str(name).strip().lower()
    extra = {k.lower(): v for k, v in (table or {}).items()}
    if key in extra:
        return extra[key]
    key = _ALIASES.get(key, key)
    if key not in MATERIALS:
        known = sorted(set(MATERIALS) | {m.name for m in (table or {}).values()})
        close = check.closest_names(key, known + list(_ALIASES))
        raise InputError(f"material = {name!r} is unknown: must be one of {known}"
                         f" (closest: {', '.join(close) or 'none'})")
    return MATERIALS[key]


_FIELDS = ("Y", "nu", "rho", "A", "A_stderr", "source", "A_source")


def load_materials(path) -> dict[str, Material]:
    """Materials from a TOML or JSON file written by :func:`save_materials`.

    One table per material: ``[name]`` with ``Y`` [Pa], ``nu``, ``rho`` [kg/m^3] and
    optionally ``A`` [s], ``A_stderr`` [s], ``source``, ``A_source``. A ``.json`` file
    holds the same as ``{name: {...}}``.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"materials = {str(path)!r} is invalid: cannot be read "
                         f"({exc.strerror})") from None
    try:
        data = json.loads(raw) if path.suffix.lower() == ".json" else tomllib.loads(raw.decode())
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"materials = {str(path)!r} is invalid: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"materials = {str(path)!r} is invalid: must map names to tables")
    out = {}
    for name, entry in data.items():
        if not isinstance(entry, dict):
            raise InputError(f"material {name!r} in {path.name} is invalid: must be a table")
        unknown = set(entry) - set(_FIELDS)
        missing = {"Y", "nu", "rho"} - set(entry)
        if unknown or missing:
            raise InputError(f"material {name!r} in {path.name} is invalid: "
                             + (f"unknown keys {sorted(unknown)}" if unknown else
                                f"missing keys {sorted(missing)}")
                             + f" (keys: {', '.join(_FIELDS)})")
        out[name] = Material(name=name, **entry)
    return out


def _toml_value(v):
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a TOML basic string
    return repr(float(v))


def save_materials(path, materials, *, merge: bool = True) -> Path:
    """Write materials (a Material, an iterable of them, or a dict) to TOML or JSON.

    The TOML is flat (one table per material, numbers and strings only), so the
    few lines of writing here suffice; :func:`load_materials` reads it with
    ``tomllib``. With ``merge`` an existing file's other materials are kept.
    The file is replaced atomically.
    """
    path = Path(path)
    if isinstance(materials, Material):
        materials = [materials]
    elif isinstance(materials, dict):
        materials = list(materials.values())
    table = load_materials(path) if merge and path.exists() else {}
    for m in materials:
        table[m.name] = m
    rows = {name: {k: getattr(m, k) for k in _FIELDS if getattr(m, k) not in (None, "")}
            for name, m in table.items()}
    if path.suffix.lower() == ".json":
        text = json.dumps(rows, indent=2, ensure_ascii=False) + "\n"
    else:
        parts = ["# collide materials (collide.materials.save_materials); SI units"]
        for name, row in rows.items():
            parts.append(f"\n[{json.dumps(name, ensure_ascii=False)}]")
            parts += [f"{k} = {_toml_value(v)}" for k, v in row.items()]
        text = "\n".join(parts) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path
