import math

import numpy as np
import pytest

import collide
from collide import System, find_analogue, material, naive_scale, scale
from collide.scaling import PAPER_TABLE1, scale_factor, table1

def test_table1_reproduced_exactly():
    ours = table1()
    assert ours.keys() == PAPER_TABLE1.keys()
    for col, rows in PAPER_TABLE1.items():
        for row, value in rows.items():
            assert ours[col][row] == pytest.approx(value, rel=1e-12), (col, row)


def test_plexiglass_example():
    steel = System(material=material("steel"), radius=0.1, length=10.0, time=100.0)
    lab = scale(steel, 0.1)
    assert steel.material.elastic_constant == pytest.approx(2.92e7, rel=5e-3)
    assert lab.material.elastic_constant == pytest.approx(0.292e7, rel=5e-3)
    assert lab.time == pytest.approx(31.6, abs=0.05)
    assert lab.length == pytest.approx(1.0) and lab.radius == pytest.approx(0.01)
    ranking = find_analogue(steel.material, 0.1)
    names = [a.name for a in ranking]
    plexi = ranking[names.index("plexiglass")]
    assert plexi.elastic_constant == pytest.approx(0.30e7, rel=2e-2)
    assert abs(plexi.relative_mismatch) < 0.05
    assert names.index("plexiglass") <= 2  # among the best real analogues
    # ranking is by |log mismatch|, best first
    mism = [abs(math.log1p(a.relative_mismatch)) for a in ranking]
    assert mism == sorted(mism)
    # b changes as E^(2/5)
    assert plexi.b_relative_change == pytest.approx((1 + plexi.relative_mismatch) ** 0.4 - 1)
    assert plexi.required_A is None  # steel's A is unknown
    assert "chute" not in names


def test_analogue_reports_required_A():
    chute = material("chute")
    best = find_analogue(chute, 1 / 16)[0]
    assert best.required_A == pytest.approx(5e-6)


def test_scale_returns_new_objects_and_time_unit():
    s = System(material=material("chute"), radius=0.05, length=10.0, time=4.0, impact_speed=1.0)
    t = scale(s, 4.0)
    assert t is not s and t.material is not s.material
    assert s.radius == 0.05  # original untouched
    assert t.time == pytest.approx(8.0) and scale_factor((0, 1, 0), 4.0) == pytest.approx(2.0)
    assert t.impact_speed == pytest.approx(2.0)
    assert t.material.Y == pytest.approx(4 * s.material.Y)
    assert t.material.rho == s.material.rho and t.mu == s.mu


def test_naive_scale_keeps_material():
    s = System(material=material("chute"), radius=0.05, length=10.0, time=4.0, mu=0.1)
    n = naive_scale(s, 16.0)
    assert n.material == s.material and n.mu == s.mu
    assert n.radius == pytest.approx(0.8) and n.length == pytest.approx(160.0)
    assert n.time == pytest.approx(16.0)


def test_arrays_are_scaled_and_read_only():
    from dataclasses import dataclass

    from collide._dims import quantity

    @dataclass(frozen=True)
    class Box:
        positions: np.ndarray = quantity(L=1)
        gamma_t: float = quantity(M=1, T=-1, material=True)

    b = scale(Box(np.array([1.0, 2.0]), 3.0), 4.0)
    np.testing.assert_allclose(b.positions, [4.0, 8.0])
    assert b.gamma_t == pytest.approx(3.0 * 4.0**2.5)
    assert not b.positions.flags.writeable
    assert naive_scale(Box(np.array([1.0]), 3.0), 4.0).gamma_t == 3.0


@pytest.mark.parametrize("alpha", [0.0, -1.0, math.inf, math.nan])
def test_bad_alpha(alpha):
    s = System(material=material("steel"), radius=0.1)
    for fn in (scale, naive_scale):
        with pytest.raises(ValueError, match="^alpha = .* must be"):
            fn(s, alpha)
    with pytest.raises(ValueError, match="^alpha = "):
        find_analogue(s.material, alpha)


@pytest.mark.parametrize("kw", [dict(radius=0.0), dict(radius=-1.0), dict(length=0.0),
                                dict(impact_speed=0.0), dict(mu=-0.1)])
def test_bad_system(kw):
    base = dict(material=material("steel"), radius=0.1)
    base.update(kw)
    with pytest.raises(ValueError, match=f"^{next(iter(kw))} = "):
        System(**base)


def test_public_names():
    assert collide.scale is scale and collide.naive_scale is naive_scale
    assert collide.find_analogue is find_analogue
