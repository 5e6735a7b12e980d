"""LAMMPS runs of exported decks agree with collide (needs ``lmp``: Debian's ``lammps``).

References: our two-body solver (``collide.collision``, diffrax ODE with the force end
criterion) and the exact similarity symmetry of the equations of motion.
"""

import math

import numpy as np
import pytest

from collide import _generated as gen
from collide.collision import collision_for, restitution, restitution_for
from collide.dem import chute_scene, suggest_timestep
from collide.export import (LAMMPS_PACKAGE, find_lmp, lammps, read_lammps_dump, run_lammps,
                            two_sphere_restitution)
from collide.materials import material, pair
from collide.scaling import naive_scale, scale

pytestmark = [pytest.mark.lammps,
              pytest.mark.skipif(find_lmp() is None,
                                 reason=f"lmp is not installed: install {LAMMPS_PACKAGE}")]

SPEEDS = np.geomspace(0.01, 10.0, 7)
CHUTE = material("chute")


def test_literature_values():
    """The numbers measured with this LAMMPS version at dt = 1e-7 s (shared/literature.md)."""
    res = two_sphere_restitution([0.01, 0.1, 1.0, 10.0], CHUTE, 0.05, dt=1e-7)
    np.testing.assert_allclose(res["e"], [0.936378, 0.901662, 0.850200, 0.776814], atol=1.5e-6)
    np.testing.assert_allclose(res["duration"], [1.69e-3, 1.07e-3, 6.8e-4, 4.3e-4], rtol=0.02)


STIFF = CHUTE.replace(name="stiff", Y=3.2e10, nu=0.3, rho=7000.0)  # same A, other E, nu, rho


@pytest.mark.parametrize("material_2, radius_2", [(CHUTE, 0.05), (CHUTE, 0.1), (STIFF, 0.03)])
def test_two_spheres_match_force_end_restitution(material_2, radius_2):
    """1e-4 over 0.01 .. 10 m/s: the step error of nve/sphere is O(dt) (damping sees the
    half-step velocity), about 4e-6 at the default 4000 steps per collision. Two
    materials go in as 2 E_eff with nu = 0 (collide.export.collisions)."""
    res = two_sphere_restitution(SPEEDS, CHUTE, 0.05, material_2, radius_2)
    ours = restitution_for(SPEEDS, CHUTE, 0.05, material_2, radius_2, end="force",
                           method="ode")
    np.testing.assert_allclose(res["e"], ours, atol=1e-4, rtol=0)
    assert np.all(np.diff(res["e"]) < 0)  # e falls with impact speed (b grows as g^(1/5))


def test_overlap_outlasts_the_force_by_three_halves_A():
    """After the force vanishes (xi + (3/2) A xi' = 0) the spheres fly apart at constant
    speed from the residual overlap (3/2) A |xi'|: they touch (3/2) A longer than the
    force-end duration of our solver."""
    res = two_sphere_restitution(SPEEDS, CHUTE, 0.05)
    ours = collision_for(SPEEDS, CHUTE, 0.05, end="force", method="ode")["duration_s"]
    np.testing.assert_allclose(res["duration"], ours + 1.5 * CHUTE.A, rtol=0,
                               atol=3 * res["dt"])


def test_frozen_partner_has_the_free_mass():
    """A sphere against a frozen one (the chute's base): LAMMPS uses m_eff = m_1; so does
    eta_n0, and e is e(b) with b from m_1 and the pair's R_eff."""
    res = two_sphere_restitution(SPEEDS, CHUTE, 0.05, radius_2=0.04, frozen=True)
    p = pair(CHUTE, 0.05, CHUTE, 0.04)
    b = gen.damping_b(CHUTE.A, p.kappa, gen.sphere_mass(CHUTE.rho, 0.05), SPEEDS)
    np.testing.assert_allclose(res["e"], restitution(b, end="force", method="ode"), atol=1e-4)


def test_masses_in_2d_are_sphere_masses(tmp_path):
    scene = chute_scene(n_particles=30, length=2.0, duration=0.0, seed=1)
    lammps(scene, tmp_path)
    run_lammps(tmp_path)
    d = read_lammps_dump(tmp_path)
    assert d.times.size == 1
    np.testing.assert_allclose(d.columns["mass"][0], scene.masses, rtol=1e-15)
    np.testing.assert_allclose(d.positions[0], scene.positions, rtol=1e-15)


def _final_positions(scene, folder):
    ex = lammps(scene, folder)
    run_lammps(folder)
    d = read_lammps_dump(folder)
    assert d.times[-1] == pytest.approx(ex.n_steps * ex.dt)
    return d


@pytest.fixture(scope="module")
def falling_chute():
    # the spheres fall onto the base and collide with it and each other within 0.1 s;
    # dt fixed before scaling, so that it scales with everything else
    sc = chute_scene(n_particles=60, length=2.0, duration=0.1, output_interval=0.05, seed=2)
    return sc.replace(dt=suggest_timestep(sc))


def test_faithfully_scaled_runs_collapse(falling_chute, tmp_path):
    """Similarity is an exact symmetry of the equations of motion (eqs. 10-18): with
    lengths / alpha and times / sqrt(alpha) the scaled LAMMPS runs reproduce the original
    run, while the naively scaled one differs. For alpha = 16 and 1/16 every scale factor
    is a power of 2, so every IEEE operation scales exactly: the runs are bit-for-bit
    the original's (the export computes x_gamma through an invariant to keep this)."""
    ref = _final_positions(falling_chute, tmp_path / "orig")
    moved = np.abs(ref.positions[-1] - ref.positions[0]).max()
    assert moved > 0.02  # the check below is about dynamics, not a scene at rest
    for alpha in (1 / 16, 16.0):
        d = _final_positions(scale(falling_chute, alpha), tmp_path / f"a{alpha:g}")
        np.testing.assert_allclose(d.times / math.sqrt(alpha), ref.times, rtol=1e-12)
        np.testing.assert_array_equal(d.positions / alpha, ref.positions)
        np.testing.assert_array_equal(d.velocities / math.sqrt(alpha), ref.velocities)
        np.testing.assert_array_equal(d.spins * math.sqrt(alpha), ref.spins)
    naive = _final_positions(naive_scale(falling_chute, 1 / 16).replace(dt=None),
                             tmp_path / "naive")
    assert np.abs(naive.positions[-1] * 16 - ref.positions[-1]).max() > 1e-4
