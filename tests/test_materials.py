import math

import pytest

import collide
from collide import MATERIALS, Material, material, pair

REQUIRED = ["steel", "plexiglass", "glass", "quartz", "granite", "aluminium", "brass", "lead",
            "ice", "nylon", "ptfe", "polypropylene", "rubber"]


def test_table_has_the_required_materials_with_sources():
    assert len(MATERIALS) >= 12
    for name in REQUIRED:
        m = material(name)
        assert m.source and len(m.source) > 10
        assert 0 < m.Y and -1 < m.nu < 0.5 and m.rho > 0


def test_paper_values():
    steel, plexi = material("steel"), material("plexiglass")
    assert (steel.Y, steel.nu, steel.rho) == (20.6e10, 0.29, 7700)
    assert (plexi.Y, plexi.nu, plexi.rho) == (0.32e10, 0.35, 1200)
    # the paper's printed elastic constant, 2.92e7 m^2/s^2 (3 digits)
    assert steel.elastic_constant == pytest.approx(2.92e7, rel=5e-3)
    assert plexi.elastic_constant == pytest.approx(0.30e7, rel=2e-2)
    chute = material("chute")
    assert chute.reduced_modulus == pytest.approx(8e9) and chute.rho == 2000 and chute.A == 2e-5


def test_unknown_A_is_none_not_invented():
    known = {m.name for m in MATERIALS.values() if m.A is not None}
    assert known == {"chute"}


def test_material_is_immutable():
    with pytest.raises(Exception):
        material("steel").Y = 1.0


@pytest.mark.parametrize("kw, param", [
    (dict(Y=-1.0), "Y"), (dict(Y=0.0), "Y"), (dict(Y=math.nan), "Y"), (dict(nu=0.5), "nu"),
    (dict(nu=-1.0), "nu"), (dict(rho=0.0), "rho"), (dict(A=-1e-6), "A"), (dict(rho=math.inf), "rho"),
])
def test_bad_material_input(kw, param):
    base = dict(name="x", Y=1e9, nu=0.3, rho=1000.0)
    base.update(kw)
    with pytest.raises(ValueError, match=rf"^{param} = .* must be"):
        Material(**base)


def test_unknown_name_suggests_closest():
    with pytest.raises(ValueError, match="closest: steel"):
        material("stel")
    assert material("PMMA") is material("plexiglass")


def test_pair_quantities_against_eq2():
    m, R1, R2 = material("glass"), 0.01, 0.03
    p = pair(m, R1, m, R2)
    r_eff = R1 * R2 / (R1 + R2)
    m1, m2 = (4 / 3 * math.pi * m.rho * r**3 for r in (R1, R2))
    assert p.r_eff == pytest.approx(r_eff, rel=1e-15)
    assert p.m_eff == pytest.approx(m1 * m2 / (m1 + m2), rel=1e-15)
    assert p.kappa == pytest.approx(2 * m.Y / (3 * (1 - m.nu**2)) * math.sqrt(r_eff), rel=1e-14)


def test_pair_wall_limit_and_mixed_materials():
    m = material("chute")
    wall = pair(m, 0.05, m, math.inf)
    big = pair(m, 0.05, m, 1e9)
    assert wall.r_eff == pytest.approx(big.r_eff, rel=1e-9)
    assert wall.m_eff == pytest.approx(big.m_eff, rel=1e-9)
    with pytest.raises(ValueError, match="^A = "):
        pair(m, 0.05, material("steel"), 0.05)
    assert pair(m, 0.05, material("steel"), 0.05, A=1e-5).A == 1e-5
    with pytest.raises(ValueError, match="^radius_1 = "):
        pair(m, -0.05)


def test_public_names():
    assert collide.material is material and collide.MATERIALS is MATERIALS


def test_A_with_uncertainty_and_source():
    m = material("glass").replace(A=1e-6, A_stderr=2e-8, A_source="a fit")
    assert m.A_stderr == 2e-8 and m.A_source == "a fit"
    with pytest.raises(ValueError, match="^A_stderr = "):
        material("glass").replace(A_stderr=1e-8)  # no A
    with pytest.raises(ValueError, match="^A_stderr = "):
        material("glass").replace(A=1e-6, A_stderr=-1.0)


def test_load_materials_errors(tmp_path):
    from collide.materials import load_materials

    bad = tmp_path / "bad.toml"
    bad.write_text('[x]\nY = 1e9\nnu = 0.3\n')
    with pytest.raises(ValueError, match="missing keys \\['rho'\\]"):
        load_materials(bad)
    bad.write_text('[x]\nY = 1e9\nnu = 0.3\nrho = 1000.0\ncolour = "red"\n')
    with pytest.raises(ValueError, match="unknown keys \\['colour'\\]"):
        load_materials(bad)
    bad.write_text('[x]\nY = -1e9\nnu = 0.3\nrho = 1000.0\n')
    with pytest.raises(ValueError, match="^Y = "):
        load_materials(bad)
    bad.write_text('[x\nY = ')
    with pytest.raises(ValueError, match="bad.toml"):
        load_materials(bad)
    with pytest.raises(ValueError, match="cannot be read"):
        load_materials(tmp_path / "missing.toml")


def test_lookup_in_an_extra_table():
    mine = {"My Glass": material("glass").replace(name="My Glass", A=1e-6)}
    assert material("my glass", mine).A == 1e-6
    assert material("steel", mine) is material("steel")
    with pytest.raises(ValueError, match="My Glass"):
        material("nope", mine)


def test_fitted_material_drives_the_dem_contact():
    """A Material with A is all the DEM needs: its b equals the restitution library's."""
    from collide.collision import damping_parameter

    m = material("glass").replace(name="fitted", A=1e-6, A_stderr=1e-8)
    p = pair(m, 0.01)
    assert p.A == 1e-6
    assert damping_parameter(1.0, m, 0.01) == pytest.approx(
        damping_parameter(1.0, material("glass"), 0.01, A=1e-6), rel=1e-15)


def test_scene_keeps_a_fitted_material_and_old_fingerprints():
    from collide.dem import chute_scene
    from collide.dem.scene import scene_from_dict, scene_to_dict

    plain = scene_to_dict(chute_scene(n_particles=20, length=1.0))
    # a material without A's uncertainty serialises as before issue 10 (fingerprints hold)
    assert set(plain["material"]) == {"name", "Y", "nu", "rho", "A", "source"}
    m = material("glass").replace(name="fitted", A=1e-6, A_stderr=1e-8, A_source="a fit")
    s = chute_scene(n_particles=20, length=1.0, material=m)
    assert scene_from_dict(scene_to_dict(s)).material == m
