"""``collide export lammps`` and ``collide lammps-run``."""

import json

import pytest

from collide.cli import main
from collide.export import LAMMPS_PACKAGE, find_lmp

SMALL = ["--particles", "40", "--duration", "0.01", "--output-interval", "0.005"]


def test_export_writes_a_deck(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["export", "lammps", "--scene", "chute", "--alpha", "0.0625", "--out", str(out),
                 "--json", *SMALL]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (out / "in.lammps").is_file() and (out / "data.lammps").is_file()
    assert info["n_free"] == 40 and info["a_error"] <= 0.01
    scene = json.loads((out / "scene.json").read_text())["scene"]
    assert scene["length"] == pytest.approx(10.0 / 16)  # the scaled plane (Table I, scaled I)
    assert scene["duration"] == pytest.approx(0.01 * 0.25)  # times scale as sqrt(alpha)


def test_naive_needs_alpha(tmp_path, capsys):
    assert main(["export", "lammps", "--naive", "--out", str(tmp_path), *SMALL]) == 2
    assert "alpha" in capsys.readouterr().err


def test_unknown_scene(tmp_path, capsys):
    assert main(["export", "lammps", "--scene", "silo", "--out", str(tmp_path)]) == 2
    assert "scene" in capsys.readouterr().err


def test_run_without_lmp_names_the_package(tmp_path, capsys, monkeypatch):
    main(["export", "lammps", "--out", str(tmp_path), *SMALL])
    capsys.readouterr()
    monkeypatch.setenv("COLLIDE_LMP", "no-such-lmp-binary")
    assert main(["lammps-run", str(tmp_path)]) == 4  # ExternalToolError (issue 9)
    assert "lammps" in capsys.readouterr().err.lower()
    assert "apt-get install lammps" in LAMMPS_PACKAGE


def test_run_on_a_folder_without_deck(tmp_path, capsys):
    assert main(["lammps-run", str(tmp_path)]) == 2
    assert "in.lammps" in capsys.readouterr().err


@pytest.mark.lammps
@pytest.mark.skipif(find_lmp() is None, reason=f"lmp is not installed: install {LAMMPS_PACKAGE}")
def test_run_reports_loop_time(tmp_path, capsys):
    main(["export", "lammps", "--out", str(tmp_path), *SMALL])
    capsys.readouterr()
    assert main(["lammps-run", str(tmp_path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["loop_time"] > 0 and info["steps"] > 0
    assert (tmp_path / "traj.lammpstrj").is_file()


@pytest.mark.lammps
@pytest.mark.skipif(find_lmp() is None, reason=f"lmp is not installed: install {LAMMPS_PACKAGE}")
def test_three_commands_give_a_profile(tmp_path, capsys):
    """export (chute_scene + scale) -> lammps-run -> profile (collide.dem.observe)."""
    out = str(tmp_path / "a16")
    assert main(["export", "lammps", "--scene", "chute", "--alpha", "16", "--out", out,
                 *SMALL]) == 0
    assert main(["lammps-run", out]) == 0
    capsys.readouterr()
    assert main(["lammps-run", out, "--no-run", "--profile", "--json"]) == 0
    prof = json.loads(capsys.readouterr().out)["profile"]
    phi = prof["solid_fraction"]
    assert prof["n_frames"] >= 1 and 0.3 < max(phi) < 0.91  # dense, below disc close packing
    # in the scaled system's units: the layer is at least one scaled diameter (1.6 m) high
    assert max(prof["height"]) > 16 * 0.1


def test_no_run_needs_a_finished_run(tmp_path, capsys):
    main(["export", "lammps", "--out", str(tmp_path), *SMALL])
    capsys.readouterr()
    assert main(["lammps-run", str(tmp_path), "--no-run", "--profile"]) == 2
    assert "finished run" in capsys.readouterr().err
