"""Runs, results folders, checkpoints and resume, failure handling, observables, CLI."""

import json

import numpy as np
import pytest

from collide.dem import (SimulationError, advance, chute_scene, collision_time, density_profile,
                         initial_state, load_frames, load_series, run, steady_state,
                         suggest_timestep, time_averaged_profiles)
from collide.dem import runner as runner_module
from collide.dem.observe import disc_area_below, granular_temperature

from _dem import touching_pairs


@pytest.fixture(scope="module")
def small():
    """A flowing pack (60 spheres, about 20 contacts: released 0.6 s earlier; straight
    from the lattice the run would have none), 0.05 s simulated in outputs of 0.01 s and
    checkpoints every 0.02 s."""
    s = chute_scene(n_particles=60, length=1.0, seed=5, duration=0.05, output_interval=0.01,
                    checkpoint_interval=0.02)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), int(0.6 / dt), dt)
    assert len(touching_pairs(s, st)) >= 10
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins)


def _same_state(a, b):
    for f in ("positions", "velocities", "spins", "accelerations", "previous_accelerations"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


def test_folder_profiles(small, tmp_path):
    from collide.dem import folder_profiles

    res = run(small, out=tmp_path, progress=False)
    prof = folder_profiles(tmp_path, t_min=0.02)
    direct = time_averaged_profiles(res.frames, bin_width=0.2 * small.radii.mean(),
                                    height=prof.height[-1] + 0.1 * small.radii.mean(),
                                    t_min=0.02)
    np.testing.assert_array_equal(prof.solid_fraction, direct.solid_fraction)


def test_run_writes_folder_and_resume_is_exact(small, tmp_path):
    whole = run(small, progress=False)
    assert whole.folder is None and whole.frames.times.size == whole.series["t"].size == 6
    out = tmp_path / "r"
    first = run(small, 0.03, out=out, progress=False)
    assert first.state.time == pytest.approx(0.03, rel=1e-3)
    for name in ("scene.json", "version.json", "checkpoint.npz", "series.npz", "summary.json"):
        assert (out / name).exists(), name
    assert json.loads((out / "version.json").read_text())["collide"]
    second = run(small, out=out, progress=False)
    assert second.resumed_from == pytest.approx(first.state.time)
    _same_state(second.state, whole.state)
    np.testing.assert_array_equal(load_series(out)["t"], whole.series["t"])
    fr = load_frames(out)
    np.testing.assert_array_equal(fr.times, whole.frames.times)
    np.testing.assert_array_equal(fr.positions, whole.frames.positions)


def test_thinned_frames_and_threads(small, tmp_path):
    """frame_every keeps every k-th output's frame (from t = 0) and every series row,
    also across a resume; threads = 2 gives the serial run's series to rounding."""
    whole = run(small, progress=False)
    out = tmp_path / "thin"
    run(small, 0.03, out=out, progress=False, frame_every=2)
    thin = run(small, out=out, progress=False, frame_every=2)
    np.testing.assert_array_equal(load_series(out)["t"], whole.series["t"])
    fr = load_frames(out)
    np.testing.assert_array_equal(fr.times, whole.frames.times[::2])
    np.testing.assert_array_equal(fr.positions, whole.frames.positions[::2])
    _same_state(thin.state, whole.state)
    par = run(small, progress=False, threads=2)
    # different summation order only: a few ulps per step, over 3000 steps of a dense pack
    np.testing.assert_allclose(par.state.positions, whole.state.positions, rtol=0,
                               atol=1e-9 * small.radii.mean())
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="frame_every"):
            run(small, progress=False, frame_every=bad)
        with pytest.raises(ValueError, match="threads"):
            run(small, progress=False, threads=bad)


def test_checkpoint_size_is_the_state_plus_the_scene_text(small, tmp_path):
    """The checkpoint's meta (which holds the scene) is UTF-8, not NumPy's 4-byte str."""
    res = run(small, out=tmp_path, progress=False)
    state = sum(v.nbytes for v in res.state.as_dict().values() if isinstance(v, np.ndarray))
    scene_text = (tmp_path / "scene.json").stat().st_size
    size = (tmp_path / "checkpoint.npz").stat().st_size
    assert size < state + 1.2 * scene_text + 20_000, (size, state, scene_text)


def test_interrupted_run_loses_at_most_one_checkpoint(small, tmp_path, monkeypatch):
    whole = run(small, progress=False)
    out = tmp_path / "r"
    real, calls = runner_module.advance, {"n": 0}

    def flaky(*args, **kw):
        calls["n"] += 1
        if calls["n"] == 5:  # interrupted at t = 0.04 s (after warm-up and 3 outputs)
            raise KeyboardInterrupt
        return real(*args, **kw)

    monkeypatch.setattr(runner_module, "advance", flaky)
    with pytest.raises(KeyboardInterrupt):
        run(small, out=out, progress=False)
    monkeypatch.setattr(runner_module, "advance", real)
    with np.load(out / "checkpoint.npz") as f:
        t_ckpt = float(f["time"])
    assert t_ckpt > 0.03 - small.checkpoint_interval  # lost less than one interval
    again = run(small, out=out, progress=False)
    _same_state(again.state, whole.state)
    np.testing.assert_array_equal(load_frames(out).times, whole.frames.times)


def test_resume_refuses_another_scene(small, tmp_path):
    run(small, 0.01, out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="different scene"):
        run(small.replace(mu=0.2), out=tmp_path, progress=False)


def test_too_large_step_refused_and_overlap_stops_the_run(tmp_path):
    s = chute_scene(n_particles=20, length=1.0, seed=1, output_interval=0.002,
                    checkpoint_interval=0.004)
    s = s.replace(velocities=np.tile([0.0, -30.0], (s.n, 1)))
    tau = collision_time(s)
    with pytest.raises(ValueError, match=r"dt = .* must be <= tau_c/20 = .*tau_c = "):
        run(s, 0.1, dt=tau / 4, progress=False)
    with pytest.raises(SimulationError, match=r"(overlap|tunnelling) at t = .*max_overlap"):
        run(s, 0.1, out=tmp_path, dt=tau, force=True, progress=False)
    failure = json.loads((tmp_path / "failure.json").read_text())
    with np.load(tmp_path / "checkpoint.npz") as f:
        assert float(f["time"]) < failure["time"]  # the last good checkpoint is kept
    assert (tmp_path / "failed_state.npz").exists()
    with pytest.raises(SimulationError, match="(not finite|tunnelling) at t = "):
        run(s.replace(gravity=1e308), 0.1, dt=tau / 50, progress=False)


def test_density_profile_of_one_disc_and_its_total_area():
    """Against the exact chord: phi(z) -> 2 sqrt(R^2 - (z - y)^2) / L in thin bins, and
    the profile integrates to the total disc area / L."""
    R, y, L = 0.05, 0.2, 2.0
    z, phi = density_profile([[0.3, y]], [R], L, bin_width=1e-4, height=0.4)
    chord = 2 * np.sqrt(np.clip(R**2 - (z - y) ** 2, 0, None)) / L
    inner = np.abs(z - y) < 0.9 * R
    np.testing.assert_allclose(phi[inner], chord[inner], rtol=1e-4)
    rng = np.random.default_rng(0)
    pos = np.column_stack([rng.uniform(0, L, 50), rng.uniform(0.1, 1.0, 50)])
    r = rng.uniform(0.04, 0.06, 50)
    z, phi = density_profile(pos, r, L, base_level=0.05, bin_width=0.01, height=1.2)
    assert phi.sum() * 0.01 * L == pytest.approx(np.pi * np.sum(r**2), rel=1e-12)
    assert disc_area_below(10.0, 0.0, 1.0) == pytest.approx(np.pi)


def test_density_profile_equals_the_sum_over_all_edges_and_refuses_nan():
    """The profile evaluates each disc only at the edges it spans; against the direct sum
    of every disc's area below every edge (the formula the docstring states), for discs
    below the base, across it, above the top, on edges, and wider than many bins.
    Tolerance: the direct sum cancels in below(e_k+1) - below(e_k), so its error is up to
    n eps times a disc's area per bin; 1e-12 of pi sum(R^2) / (L w) covers that."""
    rng = np.random.default_rng(7)
    for trial in range(200):
        n = int(rng.integers(1, 300))
        L, H = rng.uniform(0.5, 20.0), rng.uniform(0.05, 3.0)
        r = rng.uniform(0.5, 1.5, n) * rng.uniform(1e-3, 0.2)
        y = rng.uniform(-0.3 * H, 1.3 * H, n)
        w = float(rng.choice([1e-4, 1e-3, 1e-2, 5e-2, 0.3]) * rng.uniform(0.5, 2.0))
        if trial % 5 == 0:
            y = np.round(y / w) * w + (r if trial % 10 == 0 else 0.0)  # centres or bottoms on edges
        base = rng.uniform(-0.1, 0.1)
        z, phi = density_profile(np.column_stack([rng.uniform(0, L, n), y]), r, L, base,
                                 bin_width=w, height=H)
        edges = np.arange(int(np.ceil(H / w)) + 1) * w
        below = disc_area_below(edges[:, None], (y - base)[None, :], r[None, :]).sum(axis=1)
        np.testing.assert_array_equal(z, 0.5 * (edges[1:] + edges[:-1]))
        np.testing.assert_allclose(phi, np.diff(below) / (L * np.diff(edges)), rtol=0,
                                   atol=1e-12 * np.pi * np.sum(r**2) / (L * w))
    with pytest.raises(ValueError, match=r"positions = nan is invalid: must be finite"):
        density_profile([[0.1, np.nan]], [0.01], 1.0, bin_width=0.1, height=1.0)


def test_profiles_temperature_and_steady_state(small):
    res = run(small, progress=False)
    prof = time_averaged_profiles(res.frames, bin_width=0.01, height=1.0, t_min=0.02)
    assert prof.n_frames == 4 and prof.solid_fraction.max() > 0.3
    # a uniform translation adds no temperature
    p, v, m = res.frames.positions[-1], res.frames.velocities[-1], res.frames.masses
    t0 = granular_temperature(p, v, m, bin_width=0.01)
    assert granular_temperature(p, v + [3.0, 1.0], m, bin_width=0.01) == pytest.approx(t0)
    rng = np.random.default_rng(3)
    t = np.linspace(0, 10, 200)
    noise = rng.normal(0, 1.0, t.size)
    assert steady_state(t, 50 + noise, 5.0).steady
    assert res.steady is not None
    assert not steady_state(t, 50 + 2.0 * t + noise, 5.0).steady


def test_cli_chute_json_and_resume(tmp_path, capsys):
    from collide.cli import main

    args = ["chute", "--particles", "30", "--duration", "0.02", "--out", str(tmp_path),
            "--output-interval", "0.005", "--no-progress", "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["time"] == pytest.approx(0.02, rel=1e-3) and first["resumed_from"] is None
    assert main(args[:4] + ["0.04"] + args[5:]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["resumed_from"] == pytest.approx(first["time"])
    assert main(["chute", "--particles", "0", "--out", str(tmp_path / "x")]) == 2
    assert "n_particles = 0 is invalid" in capsys.readouterr().err


def test_scene_validation_names_the_parameter():
    with pytest.raises(ValueError, match="polydispersity = 1.5 is invalid"):
        chute_scene(polydispersity=1.5)
    with pytest.raises(ValueError, match="slope_deg = 90.0 is invalid"):
        chute_scene(n_particles=10, slope_deg=90.0)
    s = chute_scene(n_particles=10)
    with pytest.raises(ValueError, match="radii has 3 rows"):
        s.replace(radii=[0.05, 0.05, 0.05])
    with pytest.raises(ValueError, match="gamma_t = -1.0 is invalid"):
        s.replace(gamma_t=-1.0)


def test_scene_json_round_trip_and_package_exports():
    import collide
    from collide.dem import scene_from_dict, scene_to_dict

    s = collide.scale(chute_scene(n_particles=10, seed=3), 1 / 16)
    back = scene_from_dict(json.loads(json.dumps(scene_to_dict(s))))
    np.testing.assert_array_equal(back.positions, s.positions)
    assert back.material == s.material and back.gamma_t == s.gamma_t
    assert back.fingerprint() == s.fingerprint()
    assert s.replace(duration=99.0).fingerprint() == s.fingerprint()  # run length only
    assert s.replace(mu=0.3).fingerprint() != s.fingerprint()
    assert collide.chute_scene is chute_scene and collide.Scene is type(s)
    assert collide.suggest_timestep(s) > 0
