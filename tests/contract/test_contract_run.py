"""Run faults (issue 9): a forced or user-given dt is watched, a failed run writes
failure.json and keeps its last good checkpoint, an interrupted one says where it stopped,
and a run never ends short of its duration."""

import json
import math

import numpy as np
import pytest

from collide.dem import Scene, chute_scene, collision_time, run
from collide.dem import runner as runner_module
from collide.errors import SimulationError
from collide.materials import material

from _contract import NONFINITE, assert_one_line, cli

SMALL = dict(n_particles=10, duration=.01, output_interval=.005, checkpoint_interval=.005)


def test_the_issues_forced_huge_dt_stops_with_a_clear_error():
    """run(chute_scene(10, ...), 1.0, dt=1.0, force=True) ran 200 s and fell through the base."""
    with pytest.raises(SimulationError, match=r"dt = 1 s is probably too large") as info:
        run(chute_scene(**SMALL), 1.0, dt=1.0, force=True, progress=False)
    assert info.value.failure["time"] <= 1.0  # it did not run past the duration
    assert info.value.state is not None and info.value.state.time < 1.0


def test_a_failed_run_writes_failure_json_and_keeps_its_last_good_checkpoint(tmp_path):
    with pytest.raises(SimulationError, match="failure.json") as info:
        run(chute_scene(**SMALL), 1.0, out=tmp_path, dt=1.0, force=True, progress=False)
    failure = json.loads((tmp_path / "failure.json").read_text())
    assert set(failure) >= {"error", "message", "time", "step", "wall_clock",
                            "last_checkpoint_time"}
    assert failure["error"] == "SimulationError" and failure["message"] in str(info.value)
    with np.load(tmp_path / "checkpoint.npz") as f:
        assert float(f["time"]) == failure["last_checkpoint_time"] < failure["time"]
        assert all(np.isfinite(f[k]).all() for k in f.files if f[k].dtype.kind == "f")
    assert not (tmp_path / "collide.lock").exists()


def test_cli_run_stopped_by_a_failure_check_exits_3_naming_failure_json(tmp_path, capsys):
    code, out, err = cli(["chute", "--particles", "10", "--duration", "1", "--output-interval",
                          "0.5", "--dt", "0.5", "--force", "--out", tmp_path, "--no-progress"],
                         capsys)
    assert_one_line(code, out, err, expect=3, names=["failure.json"])
    assert (tmp_path / "failure.json").is_file()


def test_overlap_stop_keeps_the_checkpoint(tmp_path):
    s = chute_scene(n_particles=10, length=1.0, seed=1, output_interval=0.002,
                    checkpoint_interval=0.004)
    s = s.replace(velocities=np.tile([0.0, -30.0], (s.n, 1)))
    with pytest.raises(SimulationError, match="overlap"):
        run(s, 0.05, out=tmp_path, dt=collision_time(s), force=True, progress=False)
    failure = json.loads((tmp_path / "failure.json").read_text())
    assert failure["failure"]["check"] and failure["step"] > 0


def test_non_finite_observable_stops_the_run(monkeypatch, tmp_path):
    """Fault injection: the granular temperature turns NaN at the second output (the
    state itself stays finite, so only the observable check can catch it). The run stops
    with the check named, and failure.json records it."""
    from collide.dem import observe

    real, calls = observe.granular_temperature, []

    def faulty(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs) if len(calls) < 2 else float("nan")

    monkeypatch.setattr(observe, "granular_temperature", faulty)
    s = chute_scene(**SMALL)
    with pytest.raises(SimulationError, match="non-finite temperature"):
        run(s, 0.01, out=tmp_path, progress=False)
    failure = json.loads((tmp_path / "failure.json").read_text())
    assert failure["failure"]["check"] == "non-finite observable"
    assert failure["failure"]["observable"] == "temperature"


@pytest.mark.parametrize("interval, dt", [(0.002, None), (0.002, 3e-5), (0.003, 7e-5),
                                          (0.002, 0.003)])
def test_a_run_never_ends_short_of_its_duration(interval, dt):
    """No contacts (one sphere, no base, no gravity): the end time is pure bookkeeping."""
    s = Scene(positions=[[0.5, 0.5]], radii=[0.05], base_positions=np.zeros((0, 2)),
              base_radii=[], length=1.0, material=material("chute"), gravity=0.0,
              output_interval=interval, checkpoint_interval=1.0, impact_speed=0.01)
    duration = 0.05
    res = run(s, duration, dt=dt, force=True, progress=False)
    period = res.dt * max(1, round(interval / res.dt))
    assert duration * (1 - 1e-12) <= res.state.time < duration + period + 1e-15
    assert res.series["t"][-1] == res.state.time


@pytest.mark.parametrize("how", ["KeyboardInterrupt", "numba SystemError"])
def test_ctrl_c_checkpoints_says_where_and_resumes_identically(how, tmp_path, capsys,
                                                              monkeypatch):
    base = ["chute", "--particles", "10", "--duration", "0.04", "--output-interval", "0.005",
            "--checkpoint-interval", "0.02", "--no-progress", "--json"]
    argv = [*base, "--out", tmp_path / "r"]
    code, out, err = cli([*base, "--out", tmp_path / "whole"], capsys)
    assert code == 0, err
    whole = json.loads(out)
    real, calls = runner_module.advance, {"n": 0}

    def interrupted(*a, **kw):
        calls["n"] += 1
        if calls["n"] == 6:  # after the warm-up and 4 outputs: between two checkpoints
            if how == "KeyboardInterrupt":
                raise KeyboardInterrupt
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt:
                raise SystemError("returned a result with an exception set")
        return real(*a, **kw)

    monkeypatch.setattr(runner_module, "advance", interrupted)
    code, out, err = cli(argv, capsys)
    assert_one_line(code, out, err, expect=130, names=["resume"])
    assert "t = 0.02" in err  # where it stopped: the last completed output was checkpointed
    monkeypatch.setattr(runner_module, "advance", real)
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    again = json.loads(out)
    assert again["resumed_from"] == pytest.approx(0.02)
    for k in ("time", "steps", "final_kinetic_energy", "final_temperature", "final_mean_vx"):
        assert again[k] == whole[k], k
    assert not NONFINITE.search(out)


def test_resume_with_another_dt_is_refused_naming_dt(tmp_path):
    s = chute_scene(**SMALL)
    run(s, out=tmp_path, progress=False)
    with pytest.raises(ValueError, match=r"dt = .*must match"):
        run(s, 0.02, out=tmp_path, dt=1e-5, progress=False)
    assert math.isfinite(json.loads((tmp_path / "summary.json").read_text())["time"])


# --- COLLIDE_COMPILE_PROCESSES (collide.dem.compiling): 1 or 2, anything else refused ---
@pytest.mark.parametrize("value", ["0", "3", "-1", "1.5", "yes", "two"])
def test_a_bad_compile_processes_value_is_refused_naming_it(value, monkeypatch):
    from collide.dem import advance, initial_state, suggest_timestep
    from collide.errors import InputError

    s = chute_scene(n_particles=10, length=1.0, seed=1)
    st = initial_state(s)
    monkeypatch.setenv("COLLIDE_COMPILE_PROCESSES", value)
    # (refused whether or not this process has compiled the kernel already)
    with pytest.raises(InputError, match=rf"^COLLIDE_COMPILE_PROCESSES = '{value}' is invalid: "
                                         r"must be 1 .* or 2"):
        advance(s, st, 2, suggest_timestep(s))
    with pytest.raises(InputError, match="COLLIDE_COMPILE_PROCESSES"):
        initial_state(s)


@pytest.mark.parametrize("value", ["1", "2", " 2 ", ""])
def test_the_compile_processes_values_accepted_give_the_same_run(value, monkeypatch):
    from collide.dem import advance, initial_state, suggest_timestep

    s = chute_scene(n_particles=10, length=1.0, seed=1)
    want = advance(s, initial_state(s), 5, suggest_timestep(s))
    monkeypatch.setenv("COLLIDE_COMPILE_PROCESSES", value)
    got = advance(s, initial_state(s), 5, suggest_timestep(s))
    np.testing.assert_array_equal(got.positions, want.positions)
    np.testing.assert_array_equal(got.velocities, want.velocities)


def test_cli_chute_with_a_bad_compile_processes_value_exits_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("COLLIDE_COMPILE_PROCESSES", "0")
    code, out, err = cli(["chute", "--particles", "10", "--duration", "0.01",
                          "--output-interval", "0.005", "--out", tmp_path, "--no-progress"],
                         capsys)
    assert_one_line(code, out, err, expect=2, names=["COLLIDE_COMPILE_PROCESSES"])
