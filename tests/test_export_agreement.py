"""Both engines on one chute (needs ``lmp``, Debian's ``lammps``): collide.dem.run vs LAMMPS.

Deterministic part: from the same initial state and with the same step, the early
trajectories (the spheres fall onto the base and bounce) must agree. Without friction
and with one size class per sphere (eta_n0 exact) both engines integrate the same
equations, so the difference is the integrators' O(dt) difference and must shrink
with dt. With friction LAMMPS's ``linear_nohistory`` damping grows as sqrt(delta)
where our gamma_t is constant (collide.export.deck), a model difference that stays.

Statistical part: a small flowing chute, run for the same simulated time in both,
gives density profiles that agree within the noise, taken as the spread between time
windows (collide.export.profile_noise).
"""

import numpy as np
import pytest

from collide.dem import chute_scene, run
from collide.export import (LAMMPS_PACKAGE, find_lmp, lammps, lammps_frames, profile_noise,
                            run_lammps, write_results)
from collide.dem import observe

pytestmark = [pytest.mark.lammps,
              pytest.mark.skipif(find_lmp() is None,
                                 reason=f"lmp is not installed: install {LAMMPS_PACKAGE}")]


def _both(scene, folder, dt=None, **export):
    ex = lammps(scene, folder, dt=dt, **export)
    run_lammps(folder)
    ours = run(scene, dt=ex.dt, progress=False).frames
    return lammps_frames(folder), ours, ex


def _max_dx(a, b, length):
    d = a.positions - b.positions
    d[..., 0] -= length * np.round(d[..., 0] / length)
    return np.abs(d).max()


@pytest.fixture(scope="module")
def falling():
    # 200 spheres fall onto the base: first impacts at t ~ 0.05 s
    return chute_scene(n_particles=200, length=4.0, duration=0.1, output_interval=0.025, seed=5)


def test_frictionless_trajectories_converge_together(falling, tmp_path):
    sc = falling.replace(friction=False)
    lam, ours, ex = _both(sc, tmp_path / "a", tolerance=1e-9)
    assert ex.n_classes == sc.n  # every sphere its own class: eta_n0 exact
    assert np.abs(ours.positions[-1] - ours.positions[0]).max() > 0.02  # it moved
    d1 = _max_dx(lam, ours, sc.length)
    np.testing.assert_array_equal(lam.times, ours.times)
    assert d1 < 1e-4 * 0.1  # 1e-4 of a diameter (measured 1.2e-6 m)
    lam4, ours4, _ = _both(sc, tmp_path / "b", dt=ex.dt / 4, tolerance=1e-9)
    d4 = _max_dx(lam4, ours4, sc.length)
    assert d4 < d1 / 3  # first order in dt (LAMMPS's damping sees the half-step velocity)


def test_default_deck_trajectories_stay_close(falling, tmp_path):
    """Friction on, 1 % size classes: the model differences (tangential damping, the
    class error of A) leave the early trajectories within 1e-3 diameters (measured 9e-5 m)."""
    lam, ours, ex = _both(falling, tmp_path)
    assert ex.a_error <= 0.01
    assert _max_dx(lam, ours, falling.length) < 1e-3 * 0.1 * 5


def test_small_chute_density_profiles_agree_within_noise(tmp_path):
    """A 150-sphere chute flowing for 3 s in both engines (the same seed: the runs become
    independent realizations after a few tenths of a second, by chaos). Profiles averaged
    over [1, 3] s; sigma is the spread between 4 time windows of each run, combined in
    quadrature. Criterion: |delta phi| <= 3 sigma in >= 80 % of the bins inside the flow
    and rms delta phi <= 0.035. Calibration (scratch runs, this LAMMPS): seeds 1, 2, 3, 4, 6
    give 86-100 % and rms 0.009-0.025; LAMMPS with A/2 gives 53 % and 0.057, with mu = 0.05
    57-67 %: the test fails on a wrong damping or friction. Window spread underestimates
    the realization noise of so short a run (different seeds differ by rms up to 0.035),
    hence 80 %, not 99.7 %."""
    sc = chute_scene(n_particles=150, length=3.0, duration=3.0, output_interval=0.05, seed=1)
    ex = lammps(sc, tmp_path / "lammps")
    run_lammps(tmp_path / "lammps")
    write_results(tmp_path / "lammps")
    ours = run(sc, dt=ex.dt, progress=False).frames
    lam = observe.load_frames(tmp_path / "lammps")  # the results-folder reader of our runs
    r = float(np.mean(sc.radii))
    kw = dict(t_min=1.0, windows=4, bin_width=0.4 * r, height=12 * 2 * r)
    z, phi_l, s_l = profile_noise(lam, **kw)
    _, phi_o, s_o = profile_noise(ours, **kw)
    sigma = np.hypot(s_l, s_o)
    body = (phi_l + phi_o) > 0.1  # bins inside the flow
    dphi = (phi_l - phi_o)[body]
    within = np.mean(np.abs(dphi) <= 3 * sigma[body])
    rms = float(np.sqrt(np.mean(dphi**2)))
    assert within >= 0.8 and rms <= 0.035, (within, rms)
    # a meaningful comparison: the flow is dense and the noise is small
    assert phi_o[body].max() > 0.5 and np.median(sigma[body]) < 0.05
