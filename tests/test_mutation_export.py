"""The LAMMPS deck's time step against its bound, and its tangential factor, hand-worked.

Written for the blind spots the mutation run found (docs/mutation.md). References: the
collision duration tau_c(b) tau_0 of the two smallest spheres (eqs. 6-7) from the mpmath
reference with b, kappa and m_eff from textbook formulas, and LAMMPS's
linear_nohistory damping x_gamma eta_n0 m_eff sqrt(R_eff delta) set equal to gamma_t at
the static overlap delta = (m G / kappa)^(2/3). No LAMMPS binary is needed.
"""

import math
import re

import numpy as np
import pytest

from collide.dem import chute_scene
from collide.export import lammps
from collide.reference import reference
from collide.scaling import scale

# mean_diameter, polydispersity: a small polydisperse chute, cheap to write
KW = dict(n_particles=40, length=2.0, duration=0.05, output_interval=0.01, seed=5)


def tau_c(scene):
    """Shortest collision: two of the smallest spheres at scene.impact_speed, force end."""
    mat, r, g = scene.material, float(min(scene.radii.min(), scene.base_radii.min())), \
        scene.impact_speed
    kappa = 2 / 3 * mat.Y / (1 - mat.nu**2) * math.sqrt(r / 2)  # E* = Y/(2(1-nu^2))
    m_eff = 0.5 * 4 / 3 * math.pi * mat.rho * r**3
    b = 1.5 * 1.25**0.6 * mat.A * (kappa / m_eff) ** 0.4 * g**0.2
    tau0 = (1.25 * m_eff / kappa) ** 0.4 * g**-0.2
    return float(reference(b, geometric=False).duration_force) * tau0


def deck_timestep(folder):
    deck = (folder / "in.lammps").read_text()
    return float(re.search(r"^timestep\s+(\S+)$", deck, re.M).group(1)), deck


@pytest.mark.parametrize("alpha", [1.0, 1 / 16])
def test_deck_timestep_within_its_bound(tmp_path, alpha):
    """Default step: the largest one <= tau_c/k (k = the DEM's documented
    ``STEPS_PER_COLLISION``) that divides the output interval."""
    scene = scale(chute_scene(**KW), alpha)
    out = lammps(scene, tmp_path)
    dt, deck = deck_timestep(tmp_path)
    from collide.dem.simulate import STEPS_PER_COLLISION

    bound = tau_c(scene) / STEPS_PER_COLLISION
    assert dt == out.dt
    assert dt <= bound * (1 + 1e-9)
    per_output = scene.output_interval / dt
    assert per_output == pytest.approx(round(per_output), rel=1e-9)
    assert out.output_every == round(per_output)
    assert dt > bound * out.output_every / (out.output_every + 1) * (1 - 1e-9)  # the largest
    # the run covers the duration, ending on an output
    assert out.n_steps * dt == pytest.approx(scene.duration, rel=1e-9)
    assert f"run             {out.n_steps}" in deck


def test_deck_refuses_a_step_above_tau_c_over_20(tmp_path):
    scene = chute_scene(**KW)
    limit = tau_c(scene) / 20
    ok = lammps(scene, tmp_path / "ok", dt=0.9 * limit)
    assert ok.dt <= 0.9 * limit * (1 + 1e-12)
    with pytest.raises(ValueError, match="dt"):
        lammps(scene, tmp_path / "bad", dt=1.2 * limit)


def test_tangential_factor_hand_worked(tmp_path):
    scene = chute_scene(**dict(KW, gamma_t=3.0))
    out = lammps(scene, tmp_path)
    mat, G = scene.material, scene.gravity
    r = float(np.mean(scene.radii))
    r_eff = r / 2  # two mean spheres
    kappa = 2 / 3 * mat.Y / (1 - mat.nu**2) * math.sqrt(r_eff)
    m = 4 / 3 * math.pi * mat.rho * r**3
    delta = (m * G / kappa) ** (2 / 3)
    x_gamma = scene.gamma_t / (mat.A * mat.Y / (1 - mat.nu**2) * math.sqrt(r_eff * delta))
    assert out.tangential_overlap == pytest.approx(delta, rel=1e-12)
    assert out.x_gamma == pytest.approx(x_gamma, rel=1e-12)
    deck = (tmp_path / "in.lammps").read_text()
    line = re.search(r"^pair_coeff 1 1 hertz/material (\S+) (\S+) (\S+) damping viscoelastic "
                     r"tangential linear_nohistory (\S+) (\S+) limit_damping$", deck, re.M)
    Y, eta, nu, xg, mu = (float(line.group(k)) for k in range(1, 6))
    assert (Y, nu, mu) == (mat.Y, mat.nu, scene.mu)
    assert xg == pytest.approx(x_gamma, rel=1e-12)


def test_deck_without_gravity_has_no_gravity_fix(tmp_path):
    scene = chute_scene(**dict(KW, gravity=0.0, impact_speed=0.5))
    lammps(scene, tmp_path)
    deck = (tmp_path / "in.lammps").read_text()
    assert "gravity" not in deck.replace("# ", "").split("fix             move")[1]
    assert "fix             move free nve/sphere" in deck


def test_timestep_fallback_without_the_dem_is_tau_c_over_50(monkeypatch):
    """Where collide.dem cannot be imported (simulated here), timestep_for falls back to
    tau_c/50 of two of the smallest mobile spheres at the impact speed, tau_c the elastic
    Hertz duration (collide.contact's laws, checked against the paper in
    tests/test_symbolic.py); a given dt is used as it is."""
    import sys

    from collide import contact
    from collide.export import timestep_for

    scene = chute_scene(**KW)
    monkeypatch.setitem(sys.modules, "collide.dem.simulate", None)  # the import now fails
    mat, r, g = scene.material, float(scene.radii.min()), scene.impact_speed
    kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, contact.effective_radius(r, r))
    m = contact.sphere_mass(mat.rho, r)
    tau_c = contact.elastic_duration(contact.effective_mass(m, m), kappa, g)
    assert timestep_for(scene) == pytest.approx(tau_c / 50, rel=1e-12, abs=0)
    assert timestep_for(scene, dt=1e-6) == 1e-6
