"""Results folders under faults (issue 9): each damaged file either falls back (and the run
resumes bit-identical to an uninterrupted one) or is refused with a ResultsFolderError naming
the file; kills mid-write, a second writer and stale locks."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from collide.dem import chute_scene, load_frames, load_series, run
from collide.dem.folder import ResultsFolder, save_npz
from collide.errors import ResultsFolderError

from _contract import assert_one_line, cli

#: 10 spheres; checkpoints at t = 0, 0.01, 0.02 (partial run), outputs every 0.005 s
SCENE = chute_scene(n_particles=10, length=1.0, seed=3, duration=0.03, output_interval=0.005,
                    checkpoint_interval=0.01)
PARTIAL = 0.02


@pytest.fixture(scope="module")
def whole():
    return run(SCENE, progress=False)


@pytest.fixture(scope="module")
def partial(tmp_path_factory):
    out = tmp_path_factory.mktemp("partial") / "run"
    run(SCENE, PARTIAL, out=out, progress=False)
    return out


@pytest.fixture
def folder(partial, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(partial, out)
    return out


def assert_resumes_identically(out, whole):
    res = run(SCENE, out=out, progress=False)
    for k, v in res.state.as_dict().items():
        np.testing.assert_array_equal(v, getattr(whole.state, k), err_msg=k)
    fr = load_frames(out)
    np.testing.assert_array_equal(fr.times, whole.frames.times)
    np.testing.assert_array_equal(fr.positions, whole.frames.positions)
    np.testing.assert_array_equal(fr.spins, whole.frames.spins)
    series = load_series(out)
    for k, v in whole.series.items():
        np.testing.assert_array_equal(series[k], v, err_msg=k)
    return res


# --- faults -------------------------------------------------------------------------------
def truncate(p):
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])


def empty(p):
    p.write_bytes(b"")


def bitflip(p):
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x10
    p.write_bytes(bytes(data))


def delete(p):
    p.unlink()


def garbage(p):
    p.write_bytes(os.urandom(300))


def inject_nan(p):
    """A well-formed file (valid checksum) whose state holds a NaN."""
    with np.load(p) as f:
        data = {k: f[k] for k in f.files if k != "_sha256"}
    v = data["state_velocities"].copy()
    v[0, 0] = np.nan
    data["state_velocities"] = v
    save_npz(p, **data)


def empty_json(p):
    p.write_text("{}")


FAULTS = {"truncate": truncate, "empty": empty, "bitflip": bitflip, "delete": delete,
          "garbage": garbage}

# (file, fault, the note's file or None): the folder resumes bit-identical
RESUMES = (
    [("checkpoint.npz", f, "checkpoint.npz") for f in [*FAULTS, "inject_nan"]]
    + [("checkpoint.prev.npz", f, None) for f in FAULTS]
    + [("series.npz", f, None) for f in FAULTS]
    + [("frames/frames_00002.npz", f, "frames_00002.npz") for f in FAULTS]
    + [("scene.json", f, "scene.json") for f in [*FAULTS, "empty_json"]]
    + [("version.json", "delete", None), ("summary.json", "delete", None)]
    + [(("checkpoint.npz", "checkpoint.prev.npz"), "delete", "t = 0")]  # starts again
)
# (files, fault, the file the refusal names)
REFUSED = (
    [(("checkpoint.npz", "checkpoint.prev.npz"), f, "checkpoint.npz")
     for f in ("truncate", "empty", "bitflip", "garbage")]
    + [(("checkpoint.npz", "checkpoint.prev.npz", "scene.json"), "delete", "checkpoint.npz")]
    + [(("frames/frames_00000.npz",), f, "frames_00000.npz") for f in FAULTS]
    + [(("frames/frames_00001.npz",), f, "frames_00001.npz") for f in ("truncate", "delete")]
)

_ALL = {**FAULTS, "inject_nan": inject_nan, "empty_json": empty_json}


@pytest.mark.parametrize("name, fault, note", RESUMES,
                         ids=[f"{'+'.join(a) if isinstance(a, tuple) else a}-{b}"
                              for a, b, _ in RESUMES])
def test_damaged_file_falls_back_and_resumes_identically(name, fault, note, folder, whole,
                                                         capsys):
    for n in (name,) if isinstance(name, str) else name:
        _ALL[fault](folder / n)
    capsys.readouterr()
    assert_resumes_identically(folder, whole)
    err = capsys.readouterr().err
    if note is not None:  # the fallback is said, naming the damaged file
        assert note in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize("names, fault, named", REFUSED,
                         ids=[f"{'+'.join(a)}-{b}" for a, b, _ in REFUSED])
def test_damage_beyond_the_previous_checkpoint_is_refused_naming_the_file(names, fault, named,
                                                                          folder):
    for name in names:
        _ALL[fault](folder / name)
    with pytest.raises(ResultsFolderError, match=named):
        run(SCENE, out=folder, progress=False)


@pytest.mark.parametrize("name, fault", [("checkpoint.npz", "truncate"),
                                         ("frames/frames_00000.npz", "bitflip"),
                                         ("scene.json", "delete")])
def test_cli_on_a_damaged_folder_is_one_line(name, fault, folder, capsys):
    """Through ``collide chute`` too: the refusal (or the note) is one stderr line."""
    _ALL[fault](folder / name)
    if name == "checkpoint.npz":
        truncate(folder / "checkpoint.prev.npz")
    code, out, err = cli(["chute", "--particles", "10", "--duration", "0.03", "--output-interval",
                          "0.005", "--out", folder,
                          "--no-progress"], capsys)
    # the CLI's chute is another scene (length 10 m): refused, or the damaged file named
    assert_one_line(code, out, err, expect=2, names=[name.split("/")[-1], "different scene"])


@pytest.mark.parametrize("leftover", [".frames_00003.npz.tmp", "frames_00003.npz.tmp.npz",
                                      "frames_x.npz", ".checkpoint.npz.tmp"])
def test_leftover_temporaries_are_ignored(leftover, folder, whole):
    where = folder if "checkpoint" in leftover else folder / "frames"
    (where / leftover).write_bytes(b"half a file")
    assert_resumes_identically(folder, whole)


def test_readers_name_the_damaged_file(folder):
    truncate(folder / "frames" / "frames_00001.npz")
    with pytest.raises(ResultsFolderError, match="frames_00001.npz"):
        load_frames(folder)
    garbage(folder / "series.npz")
    with pytest.raises(ResultsFolderError, match="series.npz"):
        load_series(folder)
    delete(folder / "scene.json")
    with pytest.raises(ResultsFolderError, match="scene.json"):
        load_frames(folder)


def test_a_deleted_series_does_not_resume_with_a_short_history(folder, whole):
    delete(folder / "series.npz")
    res = assert_resumes_identically(folder, whole)
    assert res.series["t"].size == whole.series["t"].size == 7


#: the state fields a 0.1.0 checkpoint holds (no neighbour list: it was rebuilt per call)
_STATE_0_1_0 = ("step", "time", "positions", "velocities", "spins", "accelerations",
                "angular_accelerations", "previous_accelerations",
                "previous_angular_accelerations")


def _to_0_1_0(folder):
    with np.load(folder / "checkpoint.npz") as f:
        data = {k: f[k] for k in f.files}
    new = json.loads(bytes(data["meta"]).decode())  # (UTF-8 bytes since 0.3)
    meta = {"dt": new["dt"], "chunk": new["chunk"], "n_series": len(data["series"]),
            "fingerprint": new["fingerprint"], "version": new["version"]}  # 0.1.0's keys
    old = {k.removeprefix("state_"): v for k, v in data.items()
           if k.startswith("state_") and k.removeprefix("state_") in _STATE_0_1_0}
    np.savez(folder / "checkpoint.npz", meta=json.dumps(meta), scene=new["scene"], **old)
    (folder / "checkpoint.prev.npz").unlink()
    np.savez(folder / "series.npz", **load_series(folder))  # no checksum either


def test_a_checkpoint_of_collide_0_1_0_resumes(folder, whole):
    """The format before issue 9: state fields under their own names, no neighbour list, no
    series, no checksum. The resumed run builds a fresh list (as 0.1.0 did at every call), so
    its neighbours are summed in another order: equal to the uninterrupted run to rounding."""
    _to_0_1_0(folder)
    res = run(SCENE, out=folder, progress=False)
    assert res.state.step == whole.state.step
    for k in ("positions", "velocities", "spins"):
        np.testing.assert_allclose(getattr(res.state, k), getattr(whole.state, k),
                                   rtol=1e-9, atol=1e-12, err_msg=k)


def test_a_0_1_0_folder_made_at_the_old_default_step_resumes(tmp_path):
    """0.1.0 ran at suggest_timestep itself; a resume without dt accepts that step."""
    from collide.dem import suggest_timestep

    dt = suggest_timestep(SCENE)
    out = tmp_path / "old"
    run(SCENE, PARTIAL, out=out, dt=dt, progress=False)
    _to_0_1_0(out)
    res = run(SCENE, out=out, progress=False)
    ref = run(SCENE, dt=dt, progress=False)
    assert res.dt == dt and res.resumed_from == pytest.approx(PARTIAL, rel=1e-3)
    np.testing.assert_array_equal(res.state.positions, ref.state.positions)


def test_resume_keeps_two_checkpoints(folder):
    with np.load(folder / "checkpoint.npz") as a, np.load(folder / "checkpoint.prev.npz") as b:
        assert float(a["time"]) == pytest.approx(PARTIAL) and float(b["time"]) < float(a["time"])


# --- locks --------------------------------------------------------------------------------
def test_a_second_writer_is_refused_in_process(folder):
    with ResultsFolder(folder).lock():
        with pytest.raises(ResultsFolderError, match=f"in use: process {os.getpid()}"):
            run(SCENE, out=folder, progress=False)
    assert not (folder / "collide.lock").exists()


def test_a_stale_lock_of_a_dead_process_is_taken_over(folder, whole, capsys):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (folder / "collide.lock").write_text(f"{dead}\n")
    capsys.readouterr()
    assert_resumes_identically(folder, whole)
    assert "stale lock" in capsys.readouterr().err


def fork(fn, stderr=None):
    """Run ``fn()`` in a forked child (collide and its compiled kernel already loaded, so it
    starts at once); its stderr goes to the file ``stderr``. Returns the child's pid."""
    pid = os.fork()
    if pid == 0:  # the child
        code = 99
        # Ctrl-C as in a terminal, even when pytest itself was started in the background
        # (`cmd &` in a non-interactive shell ignores SIGINT, and Python keeps it ignored)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            if stderr is not None:  # pytest's capture replaced sys.stderr: replace it again
                sys.stderr = open(stderr, "w", buffering=1)
            code = fn()
        finally:
            os._exit(code if isinstance(code, int) else 0)
    return pid


def wait(pid, timeout=60):
    deadline = time.time() + timeout
    while time.time() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.02)
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
    raise AssertionError("the child did not end")


def test_a_concurrent_writer_is_refused_with_one_line_and_its_lock_dies_with_it(
        folder, whole, capsys, tmp_path):
    r, w = os.pipe()

    def hold():
        ResultsFolder(folder).lock()
        os.write(w, b"x")
        time.sleep(60)

    pid = fork(hold)
    os.close(w)  # so that the read ends if the child dies without the lock
    try:
        assert os.read(r, 1) == b"x"
        code, out, err = cli(["chute", "--particles", "10", "--out", folder, "--no-progress"],
                             capsys)
        assert_one_line(code, out, err, expect=2, names=[f"process {pid}"])
        with pytest.raises(ResultsFolderError, match="in use"):
            run(SCENE, out=folder, progress=False)
    finally:
        os.close(r)
        os.kill(pid, signal.SIGKILL)
        wait(pid)
    assert_resumes_identically(folder, whole)  # SIGKILL released the lock


# --- kills mid-write (SIGKILL of a child process) ---------------------------------------------
@pytest.mark.parametrize("target, nth, half", [
    ("frames_00002.npz", 1, True),        # mid-write of a frames file
    ("series.npz", 3, False),             # after the frames, before the series
    ("checkpoint.npz", 3, True),          # between moving the old one to prev and the new one
    ("checkpoint.prev.npz", 2, False),    # before the old checkpoint moves
])
def test_sigkill_mid_write_resumes_identically(target, nth, half, tmp_path, whole):
    out = tmp_path / "run"

    def killed_while_writing():
        real, seen = os.replace, {"n": 0}

        def replace(src, dst):
            if os.path.basename(str(dst)) == target:
                seen["n"] += 1
                if seen["n"] == nth:
                    if half:  # the temporary is half written
                        data = open(src, "rb").read()
                        open(src, "wb").write(data[: len(data) // 2])
                    os.kill(os.getpid(), signal.SIGKILL)
            return real(src, dst)

        os.replace = replace
        run(SCENE, out=out, progress=False)

    assert wait(fork(killed_while_writing)) == -signal.SIGKILL
    assert (out / "collide.lock").exists()  # left behind by the killed process
    assert_resumes_identically(out, whole)


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4])
def test_sigkill_at_any_moment_loses_nothing(delay, tmp_path, whole):
    out = tmp_path / "run"
    pid = fork(lambda: run(SCENE, out=out, progress=False) and 0)
    time.sleep(delay)
    os.kill(pid, signal.SIGKILL)
    wait(pid)
    assert_resumes_identically(out, whole)


def test_sigint_of_a_cli_run_is_one_line_and_the_folder_resumes(tmp_path):
    from collide.cli import main

    out, err_file = tmp_path / "run", tmp_path / "stderr"
    argv = ["chute", "--particles", "10", "--duration", "100", "--output-interval", "0.01",
            "--checkpoint-interval", "0.05", "--out", str(out), "--no-progress"]
    pid = fork(lambda: main(argv), stderr=err_file)
    deadline = time.time() + 60
    while not (out / "checkpoint.prev.npz").exists() and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(0.2)
    os.kill(pid, signal.SIGINT)
    assert wait(pid) == 130
    err = err_file.read_text()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "interrupted" in lines[0] and "resume" in lines[0] and str(out) in lines[0]
    assert not (out / "collide.lock").exists()
    with np.load(out / "checkpoint.npz") as f:
        assert float(f["time"]) > 0
