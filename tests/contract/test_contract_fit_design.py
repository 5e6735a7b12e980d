"""The contract of ``collide fit`` and ``collide design`` (added after the first contract
run): every refused flag value is one line, exit 2, naming the flag; accepted edges print
finite numbers."""

import json

import pytest

from _contract import ROOT, assert_finite_output, assert_one_line, cli

DATA = ROOT / "collide" / "data" / "gugan_croquet_wood.csv"
FIT = ["fit", DATA, "--radius", "0.046", "--wall", "--Y", "2e9", "--nu", "0.35", "--rho", "1110"]
DESIGN = ["design", "--material", "steel", "--alpha", "0.1"]


def _csv(tmp_path, text):
    p = tmp_path / "data.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize("argv, names", [
    (DESIGN[:-1] + ["0"], ["alpha"]),
    (DESIGN[:-1] + ["-1"], ["alpha"]),
    (DESIGN[:-1] + ["nan"], ["alpha"]),
    (DESIGN[:-1] + ["1e308"], ["alpha"]),
    (DESIGN + ["--top", "0"], ["top"]),
    (DESIGN + ["--top", "-3"], ["top"]),
    (DESIGN + ["--speeds", "nan"], ["speeds"]),
    (DESIGN + ["--speeds", "-1"], ["speeds"]),
    (DESIGN + ["--speeds", "0.1", "1", "--radius", "-2"], ["radius"]),
    (DESIGN + ["--A", "-1e-5"], ["A"]),
    (["design", "--material", "nope", "--alpha", "0.1"], ["material"]),
    (DESIGN + ["--materials", "/nonexistent.toml"], ["materials"]),
    (FIT[:3] + ["-1"] + FIT[4:], ["radius"]),
    (FIT[:3] + ["inf"] + FIT[4:], ["radius"]),
    (FIT[:6] + ["-2e9"] + FIT[7:], ["Y"]),
    (FIT[:8] + ["0.7"] + FIT[9:], ["nu"]),
    (FIT[:10] + ["0"], ["rho"]),
    (FIT + ["--fit", "B"], ["fit"]),
    (FIT + ["--end", "sideways"], ["end"]),
    (["fit", "/nonexistent.csv", "--radius", "0.05", "--material", "nylon"], ["nonexistent"]),
])
def test_refused_with_one_line(argv, names, capsys):
    code, out, err = cli(argv, capsys)
    assert_one_line(code, out, err, expect=2, names=names)


@pytest.mark.parametrize("text, names", [
    ("impact_speed,restitution\n1,1.2\n2,0.8\n", ["restitution"]),
    ("impact_speed,restitution\n-1,0.9\n2,0.8\n", ["impact_speed"]),
    ("impact_speed,restitution\n1,x\n2,0.8\n", ["restitution"]),
    ("speed,restitution\n1,0.9\n2,0.8\n", ["impact_speed"]),
    ("impact_speed,restitution\n", ["points"]),
    ("impact_speed,restitution\n1,nan\n2,0.8\n", ["restitution"]),
])
def test_bad_csv_is_one_line(tmp_path, text, names, capsys):
    argv = ["fit", _csv(tmp_path, text), "--radius", "0.05", "--material", "nylon"]
    code, out, err = cli(argv, capsys)
    assert_one_line(code, out, err, expect=2, names=names + ["data.csv", "line"])


@pytest.mark.parametrize("argv", [DESIGN + ["--json"], FIT + ["--json"]])
def test_accepted_edges_print_finite_numbers(argv, capsys):
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    assert_finite_output(out)
    json.loads(out)
