import json
import subprocess
import sys

import pytest

from collide.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_scale_json(capsys):
    code, out, _ = run(capsys, "scale", "--material", "steel", "--alpha", "0.1", "--time", "100",
                       "--json")
    assert code == 0
    d = json.loads(out)
    assert d["elastic_constant"] == pytest.approx(2.92e7, rel=5e-3)
    assert d["required_elastic_constant"] == pytest.approx(2.92e6, rel=5e-3)
    assert d["required_A"] is None
    assert d["time_factor"] == pytest.approx(0.1**0.5)
    assert d["scaled_time"] == pytest.approx(31.6, abs=0.05)
    names = [a["name"] for a in d["analogues"]]
    assert "plexiglass" in names[:3]
    assert {"name", "elastic_constant", "relative_mismatch"} <= set(d["analogues"][0])


def test_scale_text_prints_the_example(capsys):
    code, out, _ = run(capsys, "scale", "--material", "steel", "--alpha", "0.1", "--time", "100")
    assert code == 0 and "plexiglass" in out and "31.62" in out


def test_materials(capsys):
    code, out, _ = run(capsys, "materials", "--json")
    rows = json.loads(out)
    assert code == 0 and len(rows) >= 12 and all(r["source"] for r in rows)
    code, out, _ = run(capsys, "materials")
    assert "steel" in out and "unknown" in out


@pytest.mark.parametrize("argv, needle", [
    (["scale", "--material", "stel", "--alpha", "0.1"], "material = 'stel'"),
    (["scale", "--material", "steel", "--alpha", "0"], "alpha = 0.0"),
    (["scale", "--material", "steel", "--alpha", "nan"], "alpha = nan"),
])
def test_bad_input_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and err.startswith("collide: error:")


def test_python_dash_m():
    r = subprocess.run([sys.executable, "-m", "collide", "scale", "--material", "steel",
                        "--alpha", "0.1", "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and json.loads(r.stdout)["alpha"] == 0.1
