"""The command line's contract at every flag (issue 9): a bad value, a conflicting flag or a bad
path exits 2 (bad input), 4 (external tool) with ONE stderr line that names the flag or the
file, no traceback, and nothing non-finite printed. Cases run in-process (``main(argv)``)."""

import json
import math

import pytest

from collide.export import find_lmp

from _contract import assert_finite_output, assert_one_line, cli, names_of

#: non-numeric, empty and non-finite values: refused for every numeric flag
ALWAYS_BAD = ["nan", "inf", "-inf", "x", "", "1e400"]
#: for flags that must be > 0
POSITIVE_BAD = ALWAYS_BAD + ["-1", "0", "-1e-320"]
#: for integer flags
INT_BAD = ["x", "", "1.5", "1e3", "nan"]

CHUTE = ["chute", "--particles", "10", "--duration", "0.01", "--output-interval", "0.005",
         "--no-progress"]
EXPORT = ["export", "lammps", "--particles", "10", "--duration", "0.01", "--output-interval",
          "0.005"]


def _cases():
    cases = []

    def add(argv, names, expect=2):
        shown = list(argv)
        for base in (CHUTE, EXPORT):
            if shown[:len(base)] == base and len(shown) > len(base):
                shown = [base[0], "...", *shown[len(base):]]
        cases.append(pytest.param(argv, names, expect,
                                  id=" ".join(repr(a) if a == "" else a for a in shown)))

    # --- top level --------------------------------------------------------------------
    add([], ["command"])
    add(["frob"], ["frob", "command"])
    add(["--frob"], ["--frob", "command"])
    add(["materials", "extra"], ["extra"])
    add(["materials", "--json", "--frob"], ["--frob"])
    # --- scale -------------------------------------------------------------------------
    for v in POSITIVE_BAD + ["1e308", "1e-320", "1e200", "1e-200"]:
        add(["scale", "--material", "chute", "--alpha", v], names_of("--alpha"))
    for v in ["steell", "", "unobtainium", "chute2"]:
        add(["scale", "--material", v, "--alpha", "2"], names_of("--material"))
    for v in ALWAYS_BAD + ["-1"]:
        add(["scale", "--material", "chute", "--alpha", "2", "--time", v], names_of("--time"))
    add(["scale", "--material", "chute", "--alpha", "1e80", "--time", "1e300"], ["time"])
    for v in INT_BAD + ["-1", "0"]:
        add(["scale", "--material", "chute", "--alpha", "2", "--top", v], names_of("--top"))
    add(["scale", "--alpha", "2"], ["--material"])
    add(["scale", "--material", "chute"], ["--alpha"])
    # --- chute ----------------------------------------------------------------------------
    for v in POSITIVE_BAD + ["1e308", "1e-320"]:
        add([*CHUTE, "--alpha", v], names_of("--alpha"))
    for v in INT_BAD + ["-1", "0", "100000000"]:
        add([*CHUTE, "--particles", v], names_of("--particles") + ("n_particles",))
    for v in POSITIVE_BAD + ["1e300"]:
        add([*CHUTE, "--duration", v], names_of("--duration"))
    add([*CHUTE, "--duration", "1e-320"], ["duration"])
    for v in POSITIVE_BAD + ["1e300", "1e-320"]:
        add([*CHUTE, "--output-interval", v], names_of("--output-interval"))
    for v in ALWAYS_BAD + ["-1"]:
        add([*CHUTE, "--checkpoint-interval", v], names_of("--checkpoint-interval"))
    for v in INT_BAD + ["-1"]:
        add([*CHUTE, "--seed", v], names_of("--seed"))
    for v in POSITIVE_BAD + ["1e-320"]:
        add([*CHUTE, "--dt", v, "--force"], names_of("--dt"))
    for flag in ("--frame-every", "--threads"):
        for v in INT_BAD + ["-1", "0"]:
            add([*CHUTE, flag, v], names_of(flag))
    add([*CHUTE, "--dt", "1"], ["dt"])  # above tau_c/20 without --force
    add([*CHUTE, "--force"], ["force", "--dt"])  # --force without --dt
    add([*CHUTE, "--naive"], ["naive", "--alpha"])  # --naive without --alpha
    add([*CHUTE, "--frob"], ["--frob"])
    add([*CHUTE, "--out", ""], ["out"])
    add([*CHUTE, "--out", "/proc/collide-nowhere/run"], ["out", "/proc/collide-nowhere"])
    # --- export lammps ---------------------------------------------------------------
    for v in POSITIVE_BAD + ["1e308", "1e-320"]:
        add([*EXPORT, "--alpha", v], names_of("--alpha"))
    for v in ["silo", "", "CHUTE"]:
        add([*EXPORT, "--scene", v], names_of("--scene"))
    for v in INT_BAD + ["-1", "0", "100000000"]:
        add([*EXPORT, "--particles", v], names_of("--particles") + ("n_particles",))
    for v in POSITIVE_BAD + ["1e300"]:
        add([*EXPORT, "--duration", v], names_of("--duration"))
    for v in POSITIVE_BAD + ["1e300", "1e-320"]:
        add([*EXPORT, "--output-interval", v], names_of("--output-interval"))
    for v in INT_BAD + ["-1"]:
        add([*EXPORT, "--seed", v], names_of("--seed"))
    for v in ALWAYS_BAD + ["-1", "0", "1", "2"]:
        add([*EXPORT, "--tolerance", v], names_of("--tolerance"))
    add([*EXPORT, "--naive"], ["naive", "--alpha"])
    add([*EXPORT, "NO_OUT"], ["--out"])  # --out is required
    add([*EXPORT, "--out", ""], ["folder", "out"])
    add([*EXPORT, "--out", "/proc/collide-nowhere/run"], ["folder", "/proc/collide-nowhere"])
    add(["export"], ["engine"])
    add(["export", "gromacs"], ["gromacs", "engine"])
    # --- lammps-run ----------------------------------------------------------------------
    add(["lammps-run"], ["folder"])
    add(["lammps-run", "/no/such/folder"], ["folder", "in.lammps"])
    for v in INT_BAD + ["-1", "0", "100000"]:
        add(["lammps-run", "DECK", "--np", v], names_of("--np"))
    add(["lammps-run", "DECK", "--no-run"], ["no_run", "--profile"])
    add(["lammps-run", "DECK", "--no-run", "--profile"], ["traj.lammpstrj", "folder"])
    add(["lammps-run", "DECK", "--lmp", "no-such-lammps-binary"], ["lammps"], expect=4)
    add(["lammps-run", "DECK", "--lmp", ""], ["lmp"])
    # --- reproduce -----------------------------------------------------------------------
    for v in ["fig9", "", ",", "table1_materials,nope"]:
        add(["reproduce", "--only", v], ["script", "only"])
    add(["reproduce", "--quick", "--full"], ["--full", "--quick"])
    add(["reproduce", "--frob"], ["--frob"])
    return cases


CASES = _cases()


@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    """An exported deck (not run)."""
    folder = tmp_path_factory.mktemp("deck")
    assert cli_plain(["export", "lammps", "--particles", "10", "--duration", "0.01",
                      "--output-interval", "0.005", "--out", str(folder)]) == 0
    return folder


def cli_plain(argv):
    from collide.cli import main

    return main(argv)


@pytest.mark.parametrize("argv, names, expect", CASES)
def test_refused_with_one_line(argv, names, expect, deck, tmp_path, capsys):
    argv = [str(deck) if a == "DECK" else a for a in argv]
    if argv[:1] == ["chute"] or argv[:2] == ["export", "lammps"]:
        if "NO_OUT" in argv:
            argv.remove("NO_OUT")
        elif "--out" not in argv:
            argv = [*argv, "--out", str(tmp_path / "out")]
    code, out, err = cli(argv, capsys)
    assert_one_line(code, out, err, expect=expect, names=names)
    if expect == 2 and argv[:1] == ["chute"]:  # refused before any result was written
        assert not (tmp_path / "out" / "checkpoint.npz").exists()


# --- bad paths ----------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["chute", "export"])
@pytest.mark.parametrize("kind", ["file", "under_file"])
def test_out_that_cannot_be_a_folder(command, kind, tmp_file, capsys):
    out = tmp_file if kind == "file" else tmp_file / "sub"
    argv = (CHUTE if command == "chute" else EXPORT) + ["--out", str(out)]
    code, stdout, err = cli(argv, capsys)
    assert_one_line(code, stdout, err, expect=2, names=[str(tmp_file)])


def test_lammps_run_on_a_file(tmp_file, capsys):
    code, out, err = cli(["lammps-run", str(tmp_file)], capsys)
    assert_one_line(code, out, err, expect=2, names=["folder"])


@pytest.mark.skipif(find_lmp() is None, reason="lmp is not installed")
def test_a_deck_lammps_rejects_is_an_external_tool_error(tmp_path, capsys):
    (tmp_path / "in.lammps").write_text("units si\nthis_is_not_a_command 1 2 3\n")
    code, out, err = cli(["lammps-run", str(tmp_path)], capsys)
    assert_one_line(code, out, err, expect=4, names=["LAMMPS", "log.lammps"])


# --- the unexpected: one line, --debug shows the traceback ---------------------------------
def test_unexpected_error_is_one_line_and_debug_shows_traceback(monkeypatch, capsys):
    import collide.cli.materials as mod

    def boom(args):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(mod, "run", boom)
    code, out, err = cli(["materials"], capsys)
    assert_one_line(code, out, err, expect=1, names=["--debug", "COLLIDE_DEBUG"])
    code, out, err = cli(["materials", "--debug"], capsys)
    assert code == 1 and "Traceback" in err and "planted" in err
    monkeypatch.setenv("COLLIDE_DEBUG", "1")
    code, out, err = cli(["materials"], capsys)
    assert code == 1 and "Traceback" in err


@pytest.mark.parametrize("exc_kind", ["plain", "numba"])
def test_ctrl_c_is_one_line_exit_130(exc_kind, monkeypatch, capsys):
    import collide.cli.materials as mod

    def interrupted(args):
        if exc_kind == "plain":
            raise KeyboardInterrupt
        try:  # Ctrl-C inside compiled code: a SystemError with the interrupt as its context
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("<numba function> returned a result with an exception set")

    monkeypatch.setattr(mod, "run", interrupted)
    code, out, err = cli(["materials"], capsys)
    assert_one_line(code, out, err, expect=130, names=["interrupted"])


# --- the accepted edges print only finite numbers -------------------------------------------
@pytest.mark.parametrize("argv", [
    ["materials", "--json"],
    ["materials"],
    ["scale", "--material", "chute", "--alpha", "1e-80", "--json"],
    ["scale", "--material", "chute", "--alpha", "1e80", "--time", "1e200", "--json"],
    ["scale", "--material", "glass", "--alpha", "0.0625", "--top", "1000"],
    ["reproduce", "--list", "--json"],
])
def test_accepted_edges_print_finite_numbers(argv, capsys):
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    assert_finite_output(out)
    if "--json" in argv:
        json.loads(out)


def test_duration_is_reached_not_cut_short(tmp_path, capsys):
    """``--duration 1 --output-interval 0.002`` ends at >= 1 s (it stopped at 0.99811 s)."""
    code, out, err = cli(["chute", "--particles", "10", "--duration", "0.2",
                          "--output-interval", "0.002", "--checkpoint-interval", "1",
                          "--out", tmp_path, "--no-progress", "--json"], capsys)
    assert code == 0, err
    info = json.loads(out)
    assert info["time"] >= 0.2 * (1 - 1e-12) and info["time"] < 0.2 + 0.002
    assert math.isfinite(info["final_temperature"])
