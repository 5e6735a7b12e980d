"""Issue 12: the ensemble tests, the chute's base options, the analogue band, and the
small-size mode of the three scripts (scaling validation, analogue tolerance, naive
steadiness)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from collide import collision, materials
from collide.dem import chute_scene
from collide.errors import InputError
from collide.scaling import scale
from collide.tolerance import b_ratio, load_band, within_band

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "paper_figures"))
import _ensemble as E  # noqa: E402


# --- the tests' calibration: p-values uniform under the null ------------------------------
@pytest.mark.parametrize("n_null,n", [(4, 1), (4, 2), (8, 3)])
def test_paired_test_is_calibrated_under_the_null(n_null, n):
    """Monte Carlo: paired differences and null differences from one normal law give
    p < 0.05 in 5 % of the draws (binomial 3-sigma band over 4000 draws: +-1.0 %)."""
    rng = np.random.default_rng(1)
    sigma = 0.37
    ps = [E.paired_test(rng.normal(0, sigma, n), rng.normal(0, sigma, n_null))["p"]
          for _ in range(4000)]
    frac = np.mean(np.array(ps) < 0.05)
    assert abs(frac - 0.05) < 3 * math.sqrt(0.05 * 0.95 / 4000)


def test_paired_test_detects_a_shift():
    rng = np.random.default_rng(2)
    ps = [E.paired_test(rng.normal(3.0, 1.0, 2), rng.normal(0, 1.0, 8))["p"]
          for _ in range(500)]
    assert np.mean(np.array(ps) < 0.05) > 0.8


def test_ensemble_test_is_calibrated_under_the_null():
    """One new value against an ensemble of 8 from the same law: a prediction
    interval, so p < 0.05 in 5 % of the draws."""
    rng = np.random.default_rng(3)
    ps = [E.ensemble_test(rng.normal(1.0, 2.0, 1), rng.normal(1.0, 2.0, 8))["p"]
          for _ in range(4000)]
    assert abs(np.mean(np.array(ps) < 0.05) - 0.05) < 3 * math.sqrt(0.05 * 0.95 / 4000)


def test_distance_rank():
    r = E.distance_rank([0.5], [0.1, 0.2, 0.3, 0.4])
    assert r["beyond"] and r["p"] == pytest.approx(1 / 5)
    r = E.distance_rank([0.25], [0.1, 0.2, 0.3, 0.4])
    assert not r["beyond"] and r["p"] == pytest.approx(3 / 5)


# --- the chute's base options ------------------------------------------------------------
def _old_touching_base(n, length, seed, d=0.1, poly=0.2):
    """The base row of chute_scene before the options (independent copy)."""
    rng = np.random.default_rng(seed)
    base_d = []
    while sum(base_d) < length:
        base_d.append(float(d * (1.0 + poly * rng.uniform(-1.0, 1.0, 1))[0]))
    if len(base_d) > 1 and sum(base_d) - length > 0.5 * base_d[-1]:
        base_d.pop()
    base_d = np.array(base_d) * (length / sum(base_d))
    return np.cumsum(base_d) - 0.5 * base_d, base_d


@pytest.mark.parametrize("n,length,seed", [(1000, 10.0, 0), (300, 3.0, 7), (50, 0.7, 3)])
def test_default_base_is_the_touching_row_unchanged(n, length, seed):
    sc = chute_scene(n, length=length, seed=seed)
    x, d = _old_touching_base(n, length, seed)
    assert np.array_equal(sc.base_positions[:, 0], x)
    assert np.array_equal(sc.base_radii, d / 2)
    assert sc.fingerprint() == chute_scene(n, length=length, seed=seed,
                                           base="touching").fingerprint()


@pytest.mark.parametrize("gap", [0.1, 0.3, 0.5])
def test_spaced_base_has_the_gaps_and_tiles_the_period(gap):
    sc = chute_scene(300, length=3.0, seed=1, base="spaced", base_gap=gap)
    x, r = sc.base_positions[:, 0], sc.base_radii
    gaps = np.append(np.diff(x) - r[1:] - r[:-1], x[0] - r[0] + 3.0 - x[-1] - r[-1])
    d = 0.1
    assert np.ptp(gaps) < 1e-12  # equal gaps, the periodic one included
    assert gaps[0] == pytest.approx(gap * d, rel=0.1)  # stretched by < one sphere per period
    assert np.all(sc.base_positions[:, 1] == 0)
    assert np.all(sc.positions[:, 1] - sc.radii > (sc.base_positions[:, 1] + sc.base_radii).max())


def test_bumpy_base_lifts_within_the_bump_and_mobiles_start_above():
    sc = chute_scene(300, length=3.0, seed=2, base="bumpy", base_bump=0.5)
    y = sc.base_positions[:, 1]
    assert y.min() >= 0 and y.max() <= 0.05 and np.ptp(y) > 0.03
    assert np.all(sc.positions[:, 1] - sc.radii > (y + sc.base_radii).max())


def test_base_options_scale_with_the_scene():
    sc = chute_scene(200, length=2.0, seed=0, base="spaced", base_gap=0.3)
    s3 = scale(sc, 3.0)
    assert np.allclose(s3.base_positions, 3.0 * sc.base_positions, rtol=1e-15, atol=0)
    assert np.allclose(s3.base_radii, 3.0 * sc.base_radii, rtol=1e-15, atol=0)


@pytest.mark.parametrize("kw", [dict(base="rough"), dict(base="spaced", base_gap=-0.1),
                                dict(base="bumpy", base_bump=1.5)])
def test_bad_base_options_are_refused(kw):
    with pytest.raises(InputError):
        chute_scene(100, length=1.0, **kw)


# --- the analogue band --------------------------------------------------------------------
@pytest.mark.parametrize("fe,fa", [(0.5, 1.0), (2.0, 0.7), (1.04, 1.0), (1.3, 1.6)])
def test_b_ratio_matches_the_damping_parameter(fe, fa):
    """f_A f_E^(2/5) against b computed from the two materials (eq. 6)."""
    m = scale(materials.material("chute"), 0.1)
    import dataclasses
    mm = dataclasses.replace(m, Y=m.Y * fe, A=m.A * fa)
    ratio = collision.damping_parameter(0.3, mm, 0.005) / collision.damping_parameter(0.3, m, 0.005)
    assert b_ratio(fe, fa) == pytest.approx(float(ratio), rel=1e-12)


def test_within_band():
    band = {"elastic_factor": {"tested_inside": [0.8, 1.25]},
            "b_ratio": {"tested_inside": [0.9, 1.1]}}
    assert within_band(1.0, 1.0, band).inside
    assert within_band(1.2, None, band).inside  # f_b = 1.2^0.4 = 1.076
    v = within_band(1.2, 1.1, band)  # f_b = 1.18
    assert not v.inside and "f_b" in v.reason
    v = within_band(0.5, 0.5 ** -0.4, band)  # b exact, E far off
    assert not v.inside and "f_E" in v.reason and v.b_ratio == pytest.approx(1.0)
    with pytest.raises(InputError):
        within_band(-1.0)
    with pytest.raises(InputError):
        within_band(1.0, 0.0)


def test_shipped_band_is_well_formed():
    data = load_band()["data"]
    lo, hi = data["b_ratio"]["tested_inside"]
    assert 0 < lo <= 1 <= hi
    for p in data["points"]:
        if not p["distinguishable"]:
            continue
        assert not (lo < p["b_ratio"] < hi and data["elastic_factor"]["tested_inside"][0]
                    < p["elastic_factor"] < data["elastic_factor"]["tested_inside"][1])


# --- the scripts at small size ------------------------------------------------------------
@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("i12")


def test_scaling_validation_quick(out):
    import scaling_validation as sv

    s = sv.main(out_dir=out, quick=True, jobs=1)
    g = s["groups"]
    assert set(g) >= {"correct_0.1", "correct_1/3", "correct_3", "correct_10", "naive_16"}
    n16 = g["naive_16"]["observables"]
    # naive alpha = 16 is more dilute and thicker: far outside the replica noise
    assert n16["bulk_solid_fraction"]["paired"]["z"] < -3
    assert n16["h95"]["paired"]["z"] > 10
    worst = max(abs(g[k]["observables"][q]["paired"]["z"]) for k in g if k.startswith("correct")
                for q in ("h95", "bulk_solid_fraction"))
    assert worst < 0.2 * n16["h95"]["paired"]["z"]
    # four correct alphas in the paired and in the unpaired table
    assert (out / "scaling_validation_quick.md").read_text().count("| correct α") == 8
    # a rerun reads every run back
    recs = E.run_all(sv.specs("quick"), "quick", out, 1, log=lambda *_: None)
    assert all(r["read_back"] for r in recs.values())


def test_analogue_tolerance_quick(out):
    import analogue_tolerance as at

    s = at.main(out_dir=out, quick=True, jobs=1, tol_bases=(0,))
    pts = {(p["elastic_factor"], p["A_factor"]): p for p in s["points"]}
    assert set(pts) == set(at.points("quick")) and len(pts) == 7
    for (fe, fa), p in pts.items():
        assert p["b_ratio"] == pytest.approx(b_ratio(fe, fa), rel=1e-9)
    assert pts[(1.0, 2.0)]["e"] < pts[(1.0, 1.0)]["e"] < pts[(1.0, 0.5)]["e"]
    assert (out / "analogue_band_quick.json").is_file()


def test_naive_steady_quick(out):
    import naive_steady as ns

    s = ns.main(out_dir=out, quick=True, jobs=1)
    by = {n["label"]: n for n in s["naive"]}
    assert len(by) == len(ns.NAIVE_CHOICES)
    default = by[ns._label({})]
    # the naive flow keeps gamma_t [N s/m]; gamma_c = 200 gives it the original's law
    assert by[ns._label({"gamma_c": 200.0})]["gamma_t"] == pytest.approx(
        default["gamma_t"] * ns.ALPHA ** 2.5, rel=1e-9)
    assert len(s["collapse"]) == len(ns.COLLAPSE_CHOICES)
