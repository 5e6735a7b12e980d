"""The LAMMPS deck of a scene (collide.export.lammps), checked by parsing it back, without LAMMPS.

The references are independent of the writer: masses recomputed from the data file's
diameter and density columns, and our law's damping prefactor A Y/(1-nu^2) (eq. 3:
(3/2) A kappa sqrt(xi) = A Y/(1-nu^2) sqrt(R_eff xi)), which LAMMPS applies as
eta_n0 m_eff sqrt(R_eff xi).
"""

import math
import re

import numpy as np
import pytest

from collide.dem import chute_scene
from collide.export import lammps
from collide.scaling import naive_scale, scale


def parse_deck(folder):
    deck = (folder / "in.lammps").read_text()
    coeff = {}
    for m in re.finditer(r"^pair_coeff (\d+) (\d+) hertz/material (\S+) (\S+) (\S+) damping "
                         r"viscoelastic tangential linear_nohistory (\S+) (\S+) limit_damping$",
                         deck, re.M):
        i, j = int(m.group(1)), int(m.group(2))
        coeff[(i, j)] = coeff[(j, i)] = [float(m.group(k)) for k in range(3, 8)]
    lines = (folder / "data.lammps").read_text().splitlines()
    start = lines.index("Atoms # sphere") + 2
    n = int(lines[2].split()[0])
    atoms = np.array([[float(x) for x in ln.split()] for ln in lines[start:start + n]])
    return deck, coeff, atoms


@pytest.fixture(scope="module")
def small_scene():
    return chute_scene(n_particles=120, length=3.0, duration=0.02, output_interval=0.005, seed=3)


def test_every_free_pair_gets_our_damping_within_the_bound(small_scene, tmp_path):
    ex = lammps(small_scene, tmp_path, tolerance=0.01)
    deck, coeff, atoms = parse_deck(tmp_path)
    K = ex.n_classes
    assert len(coeff) == (K + 1) ** 2  # every ordered type pair, base included
    n = small_scene.n
    types = atoms[:, 1].astype(int)
    mass = atoms[:, 3] * 4 / 3 * math.pi * (atoms[:, 2] / 2) ** 3  # density x sphere volume
    np.testing.assert_allclose(mass[:n], small_scene.masses, rtol=1e-14)
    mat = small_scene.material
    prefactor = mat.A * mat.Y / (1 - mat.nu**2)
    eta = np.array([[coeff[(a, b)][1] for b in types[:n]] for a in types[:n]])
    meff = mass[:n, None] * mass[None, :n] / (mass[:n, None] + mass[None, :n])
    err_pairs = np.abs(eta * meff / prefactor - 1)
    base_type = K + 1
    assert np.all(types[n:] == base_type)
    eta_base = np.array([coeff[(a, base_type)][1] for a in types[:n]])
    err_base = np.abs(eta_base * mass[:n] / prefactor - 1)  # frozen partner: m_eff = m
    assert max(err_pairs.max(), err_base.max()) <= 0.01 * (1 + 1e-12)
    assert max(err_pairs.max(), err_base.max()) == pytest.approx(ex.a_error, rel=1e-6)
    # Hertz part: E = Y, nu = nu, mu as in the scene
    E, nu, mu = coeff[(1, 1)][0], coeff[(1, 1)][2], coeff[(1, 1)][4]
    assert (E, nu, mu) == (mat.Y, mat.nu, small_scene.mu)
    assert "fix             base_fixed base freeze" in deck and "enforce2d" in deck
    assert f"exclude type {base_type} {base_type}" in deck


def test_dumps_fall_on_the_output_times(small_scene, tmp_path):
    ex = lammps(small_scene, tmp_path)
    assert ex.dt * ex.output_every == pytest.approx(small_scene.output_interval, rel=1e-14)
    assert ex.n_steps * ex.dt == pytest.approx(small_scene.duration, rel=1e-12)
    deck = (tmp_path / "in.lammps").read_text()
    assert f"timestep        {ex.dt!r}" in deck
    assert f"dump            traj free custom {ex.output_every} " in deck
    assert f"run             {ex.n_steps}" in deck


def test_gravity_along_the_slope(small_scene, tmp_path):
    lammps(small_scene, tmp_path)
    deck = (tmp_path / "in.lammps").read_text()
    m = re.search(r"fix +grav free gravity (\S+) vector (\S+) (\S+) 0.0", deck)
    G, gx, gy = map(float, m.groups())
    th = math.radians(small_scene.slope_deg)
    np.testing.assert_allclose([G * gx, G * gy], [9.81 * math.sin(th), -9.81 * math.cos(th)],
                               rtol=1e-15)


@pytest.mark.parametrize("alpha", [1 / 16, 16.0])
def test_faithful_scaling_keeps_the_dimensionless_deck(small_scene, tmp_path, alpha):
    """Under the similarity transform every dimensionless number of the deck is invariant:
    x_gamma, the class structure and its A error, steps per output and in total."""
    a = lammps(small_scene, tmp_path / "orig")
    b = lammps(scale(small_scene, alpha), tmp_path / "scaled")
    assert b.x_gamma == pytest.approx(a.x_gamma, rel=1e-12)
    assert b.n_classes == a.n_classes and b.a_error == pytest.approx(a.a_error, rel=1e-9)
    assert (b.output_every, b.n_steps) == (a.output_every, a.n_steps)
    assert b.dt == pytest.approx(a.dt * math.sqrt(alpha), rel=1e-12)
    assert b.tangential_overlap == pytest.approx(a.tangential_overlap * alpha, rel=1e-12)


def test_naive_scaling_changes_the_deck(small_scene, tmp_path):
    a = lammps(small_scene, tmp_path / "orig")
    b = lammps(naive_scale(small_scene, 1 / 16).replace(dt=None), tmp_path / "naive")
    assert b.x_gamma != pytest.approx(a.x_gamma, rel=1e-3)


def test_tangential_factor_matches_gamma_t_at_the_reference_overlap(small_scene, tmp_path):
    ex = lammps(small_scene, tmp_path)
    mat = small_scene.material
    r = float(np.mean(small_scene.radii))
    lammps_gamma = (ex.x_gamma * mat.A * mat.Y / (1 - mat.nu**2)
                    * math.sqrt(r / 2 * ex.tangential_overlap))
    assert lammps_gamma == pytest.approx(small_scene.gamma_t, rel=1e-12)
    # delta_ref is the static overlap of a mean sphere resting on another under its weight
    kappa = 2 / 3 * mat.Y / (1 - mat.nu**2) * math.sqrt(r / 2)
    weight = 4 / 3 * math.pi * r**3 * mat.rho * small_scene.gravity
    assert kappa * ex.tangential_overlap**1.5 == pytest.approx(weight, rel=1e-12)


def test_friction_without_damping_is_refused(small_scene, tmp_path):
    with pytest.raises(ValueError, match="damping"):
        lammps(small_scene.replace(damping=False), tmp_path)


def test_bad_tolerance(small_scene, tmp_path):
    with pytest.raises(ValueError, match="tolerance"):
        lammps(small_scene, tmp_path, tolerance=2.0)
