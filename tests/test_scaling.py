import json
import math

import numpy as np
import pytest

import collide
from collide import System, find_analogue, material, naive_scale, scale
from collide import contact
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


# --- analogues on both constants (issue 10) ------------------------------------------
def _fitted_candidates(alpha):
    chute = material("chute")
    perfect = scale(chute, alpha).replace(name="perfect")
    return chute, {
        "perfect": perfect,
        "soft-A": perfect.replace(name="soft-A", A=perfect.A * 1.3),  # A off, E exact
        "stiff": perfect.replace(name="stiff", Y=perfect.Y * 2.0),  # E off, A exact
        "both": perfect.replace(name="both", Y=perfect.Y * 2.0, A=perfect.A / 2 ** 0.4),
        "no-A": material("nylon"),
    }


def test_find_analogue_ranks_by_b_with_both_constants():
    alpha = 0.25
    chute, cands = _fitted_candidates(alpha)
    g, R = np.array([0.5, 1.0, 2.0]), 0.05
    ranking = find_analogue(chute, alpha, cands, speeds=g, radius=R)
    names = [a.name for a in ranking]
    # "both" compensates a stiffer material with a smaller A: the same b as "perfect"
    assert set(names[:2]) == {"perfect", "both"}
    assert names[-1] == "nylon" and ranking[-1].b_mismatch is None
    by = {a.name: a for a in ranking}
    assert by["perfect"].b_mismatch == pytest.approx(0.0, abs=1e-14)
    assert by["both"].b_mismatch == pytest.approx(0.0, abs=1e-12)
    assert by["both"].relative_mismatch == pytest.approx(1.0)  # E off by 2 ...
    assert by["both"].A_relative_mismatch == pytest.approx(2 ** -0.4 - 1)  # ... A compensates
    assert by["soft-A"].b_mismatch == pytest.approx(0.3)
    assert by["stiff"].b_mismatch == pytest.approx(2 ** 0.4 - 1)
    # b mismatch and e error against an independent computation at the lab geometry
    lab_g, lab_R = g * math.sqrt(alpha), R * alpha
    for name in ("soft-A", "stiff"):
        c = cands[name]
        b_c = collide.damping_parameter(lab_g, c, lab_R)
        b_orig = collide.damping_parameter(g, chute, R)
        np.testing.assert_allclose(b_c / b_orig - 1, by[name].b_mismatch, rtol=1e-12)
        de = collide.restitution(b_c) - collide.restitution(b_orig)
        np.testing.assert_allclose(by[name].e_error, de, atol=1e-14)
        assert by[name].max_e_error == pytest.approx(np.max(np.abs(de)))
    assert by["perfect"].max_e_error < 1e-14
    assert by["soft-A"].ranked_by == "b" and by["nylon"].ranked_by == "elastic constant"


def test_find_analogue_with_given_A_and_without_speeds():
    steel = material("steel")
    cand = scale(steel.replace(A=1e-6), 0.1).replace(name="lab", A=2 * math.sqrt(0.1) * 1e-6)
    r = find_analogue(steel, 0.1, [cand, material("nylon")], A=1e-6)
    assert r[0].name == "lab" and r[0].b_mismatch == pytest.approx(1.0)
    assert r[0].e_error is None and r[0].required_A == pytest.approx(math.sqrt(0.1) * 1e-6)


def test_collide_design_cli(tmp_path, capsys):
    from collide.cli import main
    from collide.materials import save_materials

    alpha = 0.25
    chute, cands = _fitted_candidates(alpha)
    f = save_materials(tmp_path / "m.toml", [cands["soft-A"], cands["stiff"]])
    rc = main(["design", "--material", "chute", "--alpha", str(alpha), "--speeds", "0.5", "2",
               "--radius", "0.05", "--materials", str(f), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert d["required_A"] == pytest.approx(1e-5)
    assert d["required_elastic_constant"] == pytest.approx(alpha * chute.elastic_constant)
    first = d["candidates"][0]
    # |ln 1.3| < |ln 2^(2/5)|: the candidate with A 30 % off beats the one with E 100 % off
    assert first["name"] == "soft-A" and first["b_mismatch"] == pytest.approx(0.3)
    assert d["candidates"][1]["name"] == "stiff"
    assert d["candidates"][1]["b_mismatch"] == pytest.approx(2 ** 0.4 - 1)
    assert len(first["e_error"]) == 5  # the range 0.5-2 m/s sampled at 5 speeds
    rc = main(["design", "--material", "steel", "--alpha", "0.1", "--speeds", "0.1", "1"])
    out = capsys.readouterr().out
    assert rc == 0 and "A = unknown" in out and "nylon" in out
    rc = main(["design", "--material", "steel", "--alpha", "-1"])
    assert rc == 2 and "alpha = -1.0" in capsys.readouterr().err


@pytest.mark.parametrize("alpha", [1 / 16, 1 / 4, 4.0, 16.0])
def test_generated_laws_scale_exactly_by_powers_of_four(alpha):
    """Scaled by alpha = 4^k, every input of the correct scaling is the original's times a
    power of two, and so is each law's value: masses and moments of inertia, the effective
    radius and mass, kappa. Evaluated in floating point they must be the scaled values bit
    for bit, or the scaled DEM run leaves the original's trajectory (R**3 by pow missed
    4096 m in the last place for 2 of the chute's 1000 radii, and the alpha = 16 run parted
    at that sphere's first contact)."""
    rng = np.random.default_rng(7)
    r1, r2 = rng.uniform(0.04, 0.06, 20000), rng.uniform(0.001, 1.0, 20000)
    rho, Y, nu = 2000.0, 8e9, rng.uniform(0.0, 0.5, 20000)
    q = alpha ** 0.5
    m1, m2 = contact.sphere_mass(rho, r1), contact.sphere_mass(rho, r2)
    assert np.array_equal(contact.sphere_mass(rho, alpha * r1), alpha**3 * m1)
    assert np.array_equal(contact.sphere_mass(rho, alpha * r2), alpha**3 * m2)
    assert np.array_equal(contact.sphere_inertia(alpha**3 * m1, alpha * r1),
                          alpha**5 * contact.sphere_inertia(m1, r1))
    assert np.array_equal(contact.effective_radius(alpha * r1, alpha * r2),
                          alpha * contact.effective_radius(r1, r2))
    assert np.array_equal(contact.effective_mass(alpha**3 * m1, alpha**3 * m2),
                          alpha**3 * contact.effective_mass(m1, m2))
    reff = contact.effective_radius(r1, r2)
    assert np.array_equal(contact.hertz_kappa(alpha * Y, nu, alpha * Y, nu, alpha * reff),
                          alpha * q * contact.hertz_kappa(Y, nu, Y, nu, reff))
