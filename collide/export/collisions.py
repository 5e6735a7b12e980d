"""Two-sphere collisions in LAMMPS: the restitution of our contact law, measured there.

One deck holds one head-on pair per impact speed, far apart from each other, so one
LAMMPS run measures e(g) at every speed. Each pair starts just out of contact with
relative speed g along x (in its centre-of-mass frame, or sphere 1 against a frozen
sphere 2); after the run the relative velocity gives

.. math:: e = -\\frac{v_2' - v_1'}{v_2 - v_1},

and the time in contact (sampled every step) the duration. With ``limit_damping`` the
normal force is clipped at zero, so the spheres separate when the force vanishes:
this is our ``end="force"`` (Schwager & Pöschel, Phys. Rev. E 78, 051304 (2008),
doi:10.1103/PhysRevE.78.051304). Here eta_n0 is exact for the pair's masses.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np

from .. import _generated as gen
from .. import _validate as check
from ..materials import pair as _pair
from .deck import HEADER, fmt, write_data
from .run import log_prints, run_lammps
from ..errors import InputError

__all__ = ["two_sphere_deck", "read_two_sphere", "two_sphere_restitution"]

_META = "collisions.json"


def two_sphere_deck(folder, impact_speeds, material, radius_1, material_2=None, radius_2=None,
                    *, frozen: bool = False, dt: float | None = None,
                    steps_per_collision: int = 4000) -> Path:
    """Write a deck of head-on collisions, one pair per impact speed.

    Parameters
    ----------
    folder : path
        Created if missing; receives ``in.lammps``, ``data.lammps`` and ``collisions.json``.
    impact_speeds : array_like, shape (s,)
        Relative normal speeds g [m/s], > 0.
    material, material_2 : Material
        Materials of sphere 1 and 2 (they must share A); ``material_2`` defaults to ``material``.
    radius_1, radius_2 : float
        Radii [m]; ``radius_2`` defaults to ``radius_1``.
    frozen : bool
        Sphere 2 is frozen (``fix freeze``): m_eff = m_1 as for a base particle.
    dt : float, optional
        Step [s]; default the shortest elastic duration / ``steps_per_collision``.
    steps_per_collision : int
        Resolution of the default step (4000 gives e to about 1e-6 here).

    Returns
    -------
    Path
        The deck.
    """
    folder = Path(folder)
    g = check.positive("impact_speeds", np.atleast_1d(impact_speeds))
    mat2 = material if material_2 is None else material_2
    r1 = check.positive("radius_1", radius_1)
    r2 = r1 if radius_2 is None else check.positive("radius_2", radius_2)
    pr = _pair(material, r1, mat2, r2)
    if pr.A is None:
        raise InputError(f"material.A = None is invalid: material {material.name!r} has no "
                         "known A")
    m1, m2 = gen.sphere_mass(material.rho, r1), gen.sphere_mass(mat2.rho, r2)
    m_eff = m1 if frozen else gen.effective_mass(m1, m2)
    # E and nu for hertz/material: ours when one material, else 2 E_eff with nu = 0
    if mat2 == material:
        E, nu = material.Y, material.nu
    else:
        E, nu = 1.5 * pr.kappa / math.sqrt(pr.r_eff), 0.0
    two_e_eff = 1.5 * pr.kappa / math.sqrt(pr.r_eff)  # = Y/(1-nu^2) for one material
    eta = pr.A * two_e_eff / m_eff
    tau_c = gen.elastic_duration(m_eff, pr.kappa, g)  # elastic Hertz durations
    if dt is None:
        dt = float(tau_c.min()) / steps_per_collision
    dt = check.positive("dt", dt)
    n_steps = int(math.ceil(1.5 * tau_c.max() / dt)) + 10

    s = g.size
    pitch = 3.0 * (r1 + r2)
    ids = np.arange(1, 2 * s + 1)
    types = np.tile([1, 2], s)
    radii = np.tile([r1, r2], s)
    pos = np.zeros((2 * s, 3))
    vel = np.zeros((2 * s, 3))
    gap = 0.5 * g * dt  # contact starts within the first step
    pos[0::2, 0] = -(r1 + 0.5 * gap)
    pos[1::2, 0] = r2 + 0.5 * gap
    pos[0::2, 1] = pos[1::2, 1] = pitch * np.arange(s)
    w1 = 1.0 if frozen else m2 / (m1 + m2)
    vel[0::2, 0] = g * w1
    vel[1::2, 0] = -g * (1.0 - w1)
    box = ((-2 * pitch, 2 * pitch), (-pitch, pitch * s), (-pitch, pitch))
    folder.mkdir(parents=True, exist_ok=True)
    # one density per type would need two data sections; set masses by density per atom
    data = folder / "data.lammps"
    write_data(data, ids=ids, types=types, radii=radii, rho=material.rho, positions=pos,
               velocities=vel, spins=np.zeros((2 * s, 3)), box=box, n_types=2,
               title=f"{s} head-on pairs")
    coeff = (f"hertz/material {fmt(E)} {{eta}} {fmt(nu)} damping viscoelastic "
             "tangential linear_nohistory 0.0 0.0 limit_damping")
    lines = [HEADER.format(what="two-sphere collisions", dimension=3, boundary="p p p"),
             "read_data       data.lammps",
             f"set             type 2 density {fmt(mat2.rho)}",
             "pair_style      granular",
             # pairs of one type never touch; give them the cross value so the table is full
             "pair_coeff      * * " + coeff.format(eta=fmt(eta)),
             f"neighbor        {fmt(0.1 * min(r1, r2))} bin",
             "neigh_modify    delay 0 every 1 check yes",
             f"timestep        {fmt(dt)}",
             "group           one type 1",
             "group           two type 2"]
    if frozen:
        lines += ["fix             wall two freeze", "fix             move one nve/sphere"]
    else:
        lines += ["fix             move all nve/sphere"]
    touch = []
    for k in range(s):
        a, b = 2 * k + 1, 2 * k + 2
        lines.append(f"variable        t{k} equal \"(x[{b}]-x[{a}]) < {fmt(r1 + r2)}\"")
        touch.append(f"v_t{k}")
    lines += [f"fix             contact all ave/time 1 {n_steps} {n_steps} {' '.join(touch)}",
              "thermo          1000",
              f"run             {n_steps}"]
    for k in range(s):
        a, b = 2 * k + 1, 2 * k + 2
        lines += [f"variable        va{k} equal vx[{a}]", f"variable        vb{k} equal vx[{b}]",
                  f"variable        d{k} equal f_contact[{k + 1}]*{n_steps}*dt",
                  f"print           \"COLLIDE_PAIR {k} ${{va{k}}} ${{vb{k}}} ${{d{k}}}\""]
    (folder / "in.lammps").write_text("\n".join(lines) + "\n")
    (folder / _META).write_text(json.dumps({"impact_speeds": g.tolist(), "dt": dt,
                                            "n_steps": n_steps, "eta_n0": eta,
                                            "frozen": frozen}))
    return folder / "in.lammps"


def read_two_sphere(folder) -> dict:
    """Restitution and contact duration per impact speed from a finished run.

    Returns
    -------
    dict
        ``impact_speeds`` (s,), ``e`` (s,), ``duration`` (s,) [s], ``dt`` [s].
    """
    folder = Path(folder)
    meta = json.loads((folder / _META).read_text())
    rows = log_prints((folder / "log.lammps").read_text(), "COLLIDE_PAIR")
    g = np.asarray(meta["impact_speeds"])
    if len(rows) != g.size:
        raise InputError(f"folder = {str(folder)!r} is invalid: its log holds {len(rows)} "
                         f"results for {g.size} pairs (did the run finish?)")
    arr = np.array([[float(x) for x in r[1:4]] for r in rows])
    e = (arr[:, 1] - arr[:, 0]) / g
    return {"impact_speeds": g, "e": e, "duration": arr[:, 2], "dt": meta["dt"]}


def two_sphere_restitution(impact_speeds, material, radius_1, material_2=None, radius_2=None,
                           *, frozen: bool = False, dt: float | None = None, folder=None,
                           lmp: str | None = None) -> dict:
    """Run LAMMPS on head-on collisions and return e(g) and durations.

    Same parameters as :func:`two_sphere_deck`; ``folder`` defaults to a temporary one.
    Needs ``lmp`` (Debian's ``lammps`` package).
    """
    def go(path):
        two_sphere_deck(path, impact_speeds, material, radius_1, material_2, radius_2,
                        frozen=frozen, dt=dt)
        run_lammps(path, lmp=lmp)
        return read_two_sphere(path)

    if folder is not None:
        return go(Path(folder))
    with tempfile.TemporaryDirectory(prefix="collide-lammps-") as tmp:
        return go(Path(tmp))
