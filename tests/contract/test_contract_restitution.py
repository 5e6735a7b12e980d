"""The contract in the restitution area (issue 9; the fixes are issue 10's: collide/fast.py,
ode.py, collision.py, cli/restitution.py): bad input is an InputError / exit 2 naming the
parameter, a solver failure is one line (never a traceback), conflicting flags are refused, and
every printed number is finite."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import collide
from collide.errors import InputError

from _contract import assert_finite_output, assert_one_line, cli, names_of

R = ["restitution"]
SI = [*R, "--material", "chute", "--radius", "0.05", "--speed", "1"]

_BAD = ["nan", "inf", "-inf", "x", "", "-1", "1e400"]


def _cli_cases():
    cases = []

    def add(argv, names, expect=2):
        cases.append(pytest.param(argv, names, expect, id=" ".join(a or "''" for a in argv[1:])))

    for v in _BAD:
        add([*R, "--b", v], names_of("--b"))
    add([*R, "--b", "0.1", "nan"], ["b"])
    add([*R], ["--b", "--material"])
    add([*R, "--b", "0.1", "--material", "chute"], ["--material", "--b"])
    add([*R, "--b", "0.1", "--speed", "1", "--radius", "0.05"], ["speed", "radius"])
    add([*R, "--b", "0.1", "--end", "sideways"], ["--end"])
    add([*R, "--b", "0.1", "--method", "magic"], ["--method"])
    for v in _BAD + ["0", "1e300", "1e-300"]:
        add([*SI[:3], "--radius", v, "--speed", "1"], names_of("--radius") + ("radius_1",))
    for v in _BAD + ["0"]:
        add([*SI[:5], "--speed", v], names_of("--speed") + ("impact_speed",))
    for v in ["nan", "-1", "0", "x"]:
        add([*SI, "--radius2", v], names_of("--radius2") + ("radius_2",))
    for v in ["nan", "-1", "inf", "x"]:
        add([*SI, "--A", v], names_of("--A"))
    add([*R, "--material", "unobtainium", "--radius", "0.05", "--speed", "1"], ["material"])
    add([*SI, "--material2", "unobtainium"], ["material"])
    add([*R, "--material", "chute", "--speed", "1"], ["radius"])
    add([*R, "--material", "chute", "--radius", "0.05"], ["speed"])
    return cases


@pytest.mark.parametrize("argv, names, expect", _cli_cases())
def test_restitution_flag_refused_with_one_line(argv, names, expect, capsys):
    code, out, err = cli(argv, capsys)
    assert_one_line(code, out, err, expect=expect, names=names)


@pytest.mark.parametrize("argv", [
    [*R, "--b", "1e6", "--method", "ode", "--json"],
    [*R, "--b", "1e4", "--json"],
    [*R, "--b", "1e8", "--json"],
    [*R, "--b", "0", "30", "1000", "--json"],
    [*R, "--b", "1e4", "--method", "ode", "--json"],
    [*SI, "--json"],
    [*SI, "--radius2", "inf", "--json"],
])
def test_restitution_edges_give_finite_numbers_or_one_line(argv, capsys):
    """Either a finite answer, or one clean line (a solver that did not reach its end: 3)."""
    code, out, err = cli(argv, capsys)
    assert "Traceback" not in err
    if code == 0:
        assert_finite_output(out)
        for row in json.loads(out):
            assert all(math.isfinite(v) for v in row.values() if isinstance(v, float))
    else:
        assert_one_line(code, out, err, expect=code, names=["b"])
        assert code in (2, 3)


BAD_B = [-1.0, math.nan, math.inf, "x", [1.0, math.nan], 1j, None, [[1.0], [2.0, 3.0]]]


@pytest.mark.parametrize("fn", ["restitution", "duration"])
@pytest.mark.parametrize("b", BAD_B, ids=repr)
def test_bad_b_is_an_input_error_naming_b(fn, b):
    from collide import collision

    with pytest.raises(InputError, match="b"):
        getattr(collision, fn)(b)


@pytest.mark.parametrize("kwargs, name", [
    (dict(impact_speed=-1.0), "impact_speed"), (dict(impact_speed=math.nan), "impact_speed"),
    (dict(impact_speed="x"), "impact_speed"), (dict(radius_1=0.0), "radius"),
    (dict(radius_1=math.nan), "radius"), (dict(radius_1=1e300), "radius"),
    (dict(radius_1=1e-300), "radius"), (dict(material_1=None), "material"),
    (dict(material_1="unobtainium"), "material"), (dict(A=-1.0), "A"),
    (dict(radius_2=-1.0), "radius_2"),
])
@pytest.mark.parametrize("fn", ["damping_parameter", "restitution_for", "collision_for"])
def test_si_impact_bad_argument_is_an_input_error(fn, kwargs, name):
    args = dict(impact_speed=1.0, material_1="chute", radius_1=0.05)
    args.update(kwargs)
    from collide import collision

    with pytest.raises(InputError, match=name):
        getattr(collision, fn)(**args)


@given(b=st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
def test_restitution_fuzz(b):
    try:
        e = float(collide.restitution(b))
    except InputError as exc:
        assert "b" in str(exc)
        return
    assert 0.0 <= e <= 1.0


@given(speed=st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
       radius=st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
def test_collision_for_fuzz(speed, radius):
    from collide.collision import collision_for

    try:
        out = collision_for(speed, "chute", radius)
    except InputError:
        return
    for k, v in out.items():
        assert np.all(np.isfinite(v)), (k, v)
