"""The contract of the API added in 0.2 (calibration, JAX restitution, the tolerance band,
parallel jobs, threads): bad input is an InputError naming the parameter; the CLI flags
added with it are one line, exit 2."""

import math

import numpy as np
import pytest

import collide
from collide import calibrate, tolerance
from collide.collision import damping_si, restitution_si
from collide.errors import InputError
from collide.materials import load_materials, save_materials

from _contract import assert_one_line, cli

NYLON = collide.material("nylon")
SI = dict(Y=8e9, nu=0.2, rho=2000.0, A=2e-5, radius_1=0.05)
BAD = [math.nan, math.inf, -1.0, 0.0, "x", None, True, 1j]


@pytest.mark.parametrize("name", ["Y", "rho", "A", "radius_1"])
@pytest.mark.parametrize("value", BAD)
def test_restitution_si_bad_argument(name, value):
    if name == "A" and value == 0.0:
        assert np.isfinite(restitution_si(1.0, **dict(SI, A=0.0)))  # A = 0 is elastic
        return
    with pytest.raises(InputError, match=name):
        restitution_si(1.0, **dict(SI, **{name: value}))


@pytest.mark.parametrize("value", [math.nan, -1.0, 0.5, 2.0, "x"])
def test_damping_si_bad_nu(value):
    with pytest.raises(InputError, match="nu"):
        damping_si(1.0, **dict(SI, nu=value))


@pytest.mark.parametrize("value", [math.nan, -1.0, 0.0, math.inf])
def test_restitution_si_bad_speed(value):
    with pytest.raises(InputError, match="impact_speed"):
        restitution_si(value, **SI)


@pytest.mark.parametrize("fe, fa, name", [(0.0, 1.0, "elastic_ratio"), (math.nan, 1.0,
                         "elastic_ratio"), (-2.0, None, "elastic_ratio"),
                         (1.0, 0.0, "A_ratio"), (1.0, math.inf, "A_ratio"),
                         (1.0, "x", "A_ratio")])
def test_tolerance_bad_ratio(fe, fa, name):
    with pytest.raises(InputError, match=name):
        tolerance.within_band(fe, fa)
    with pytest.raises(InputError, match=name):
        tolerance.b_ratio(fe, 1.0 if fa is None else fa)


@pytest.mark.parametrize("speeds, e, name", [
    ([1.0, 2.0, 3.0], [0.9, 1.2, 0.8], "e"),
    ([1.0, -2.0, 3.0], [0.9, 0.85, 0.8], "speeds"),
    ([1.0, math.nan, 3.0], [0.9, 0.85, 0.8], "speeds"),
    ([1.0, 2.0, 3.0], [0.9, math.nan, 0.8], "e"),
    ([1.0, 2.0], [0.9, 0.85, 0.8], "e"),
    ([1.0], [0.9], "points"),
])
def test_fit_restitution_bad_data(speeds, e, name):
    with pytest.raises(InputError, match=name):
        calibrate.fit_restitution(speeds, e, material_1=NYLON, radius_1=0.005)


@pytest.mark.parametrize("kwargs, name", [
    (dict(radius_1=-1.0), "radius_1"), (dict(radius_1=math.nan), "radius_1"),
    (dict(material_1=None), "material_1"), (dict(fit=("B",)), "fit"),
    (dict(end="sideways"), "end"), (dict(sigma=[0.01, -0.01, 0.01]), "sigma"),
])
def test_fit_restitution_bad_argument(kwargs, name):
    kw = {**dict(material_1=NYLON, radius_1=0.005), **kwargs}
    with pytest.raises(InputError, match=name):
        calibrate.fit_restitution([0.5, 1.0, 2.0], [0.95, 0.93, 0.9],
                                  **{k: v for k, v in kw.items() if k != "sigma"},
                                  sigma=kw.get("sigma"))


@pytest.mark.parametrize("text", ["not = [toml", "[x]\nY = 1e9\n", "[x]\nY = 1e9\nnu = 0.3\n"
                                  "rho = 1000\ncolour = 'red'\n", "[x]\nY = -1\nnu = 0.3\n"
                                  "rho = 1000\n"])
def test_load_materials_bad_file(tmp_path, text):
    p = tmp_path / "m.toml"
    p.write_text(text)
    with pytest.raises(InputError):
        load_materials(p)


def test_save_then_load_round_trip(tmp_path):
    m = NYLON.replace(name="lab", A=1e-5, A_stderr=1e-7)
    p = save_materials(tmp_path / "m.toml", {"lab": m})
    back = load_materials(p)["lab"]
    assert (back.Y, back.nu, back.rho, back.A, back.A_stderr) == (m.Y, m.nu, m.rho, m.A,
                                                                    m.A_stderr)


@pytest.mark.parametrize("value", ["0", "-1", "x", "1.5"])
def test_reproduce_bad_jobs(value, capsys):
    code, out, err = cli(["reproduce", "--quick", "--only", "table1_materials", "--jobs",
                          value], capsys)
    assert_one_line(code, out, err, expect=2, names=["jobs"])


@pytest.mark.parametrize("value", [0, -1, 1.5, True])
def test_map_jobs_bad_jobs(value):
    import sys

    sys.path.insert(0, str(__import__("_contract").ROOT / "paper_figures"))
    from _jobs import map_jobs

    with pytest.raises(InputError, match="jobs"):
        map_jobs(abs, [(1,), (2,)], jobs=value)


@pytest.mark.parametrize("value", [0, -1, 1.5, "x", True])
def test_advance_bad_threads(value):
    from collide.dem import advance, chute_scene, initial_state, suggest_timestep

    s = chute_scene(n_particles=10, length=1.0)
    with pytest.raises(InputError, match="threads"):
        advance(s, initial_state(s), 1, suggest_timestep(s), threads=value)


@pytest.mark.parametrize("field", ["accelerations", "angular_accelerations",
                                   "previous_accelerations", "previous_angular_accelerations"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("threads", [1, 2])
def test_advance_non_finite_state_accelerations(field, value, threads):
    """A state whose accelerations are not finite: an InputError naming the field and
    the sphere (before: a NaN previous acceleration became a zero force), on both
    kernels; a finite state beside it still steps."""
    import dataclasses

    from collide.dem import advance, chute_scene, initial_state, suggest_timestep

    s = chute_scene(n_particles=10, length=1.0)
    dt = suggest_timestep(s)
    st = initial_state(s)
    a = getattr(st, field).copy()
    a[3] = value
    with pytest.raises(InputError, match=f"state.{field} is not finite for sphere 3"):
        advance(s, dataclasses.replace(st, **{field: a}), 1, dt, threads=threads)
    assert np.isfinite(advance(s, st, 1, dt, threads=threads).positions).all()


# --- issue 11: run(frame_every=, threads=), the 32-bit list bound, Batch, reproduce -------
@pytest.mark.parametrize("name", ["frame_every", "threads"])
@pytest.mark.parametrize("value", [0, -1, 1.5, "x", True, None, math.nan])
def test_run_bad_frame_every_and_threads(name, value):
    from collide.dem import chute_scene, run

    s = chute_scene(n_particles=10, length=1.0, duration=0.01, output_interval=0.005,
                    checkpoint_interval=0.005)
    with pytest.raises(InputError, match=f"{name} = "):
        run(s, progress=False, **{name: value})


def test_too_many_spheres_for_the_32_bit_list(monkeypatch):
    """The kernel's int32 list has a bound: beyond it an InputError naming n, never an
    overflowed index (the bound lowered here to fit a test)."""
    from collide.dem import chute_scene, initial_state
    from collide.dem import simulate

    s = chute_scene(n_particles=10, length=1.0)
    monkeypatch.setattr(simulate, "_MAX_SPHERES", s.n + s.n_base - 1)
    with pytest.raises(InputError, match="n = .* spheres is invalid"):
        initial_state(s)


@pytest.mark.parametrize("value", [0, -1, 1.5, True])
def test_batch_bad_jobs(value):
    import sys

    sys.path.insert(0, str(__import__("_contract").ROOT / "paper_figures"))
    from _jobs import Batch

    with pytest.raises(InputError, match="jobs"):
        Batch(abs, [(1,), (2,)], jobs=value)


def test_reproduce_error_beside_started_runs_is_one_line(tmp_path, capsys, monkeypatch):
    """A script failing while the Fig. 2 runs go in their processes: one line, exit 2, and
    the runs' processes are stopped (not left running after the command returns)."""
    import multiprocessing
    import time

    from collide.cli import reproduce as rep

    real_load = rep.load

    def load(name, directory=None):
        module = real_load(name, directory)
        if name == "table1_materials":
            def broken(**kwargs):
                raise InputError("material = 'unobtainium' is invalid: must be in the table")
            monkeypatch.setattr(module, "main", broken)
        return module

    monkeypatch.setattr(rep, "load", load)
    before = set(multiprocessing.active_children())  # (other tests' pools may linger)
    for order in ("table1_materials,fig2_density_profile",  # fails while the runs go
                  "fig2_density_profile,table1_materials"):  # fails after they are done
        code, out, err = cli(["reproduce", "--quick", "--only", order, "--jobs", "2",
                              "--out", tmp_path / order[:5], "--json"], capsys)  # no bars
        assert_one_line(code, out, err, expect=2, names=["material"])
        for _ in range(50):  # stopped within 5 s (the runs themselves take 20 s)
            if set(multiprocessing.active_children()) <= before:
                break
            time.sleep(0.1)
        assert set(multiprocessing.active_children()) <= before
