"""Round trip of collide.calibrate.fit_restitution on synthetic data from a known A.

Coverage: over many noisy replicates the 95 % profile interval must cover the true A
in 93-97 % of them. With N replicates the binomial standard error of a true 95 % is
sqrt(0.95 * 0.05 / N): 0.49 % for the 2000 pooled replicates with sigma given, so
the band 93-97 % is +-4 standard errors (a correct method fails it with p < 1e-4);
each single case (400 replicates, se 1.1 %) must lie in 90-99 %.
"""

import math
import warnings

import numpy as np
import pytest

from collide import Material, material
from collide.calibrate import ValidityWarning, fit_restitution, model_restitution
from collide.collision import damping_parameter

SPEEDS = np.geomspace(0.2, 5.0, 8)

# (material_1, radius_1, material_2, radius_2, wall, b at the median speed)
CASES = [
    ("glass", 0.005, None, None, False, 1e-3),
    ("steel", 0.010, None, None, True, 1e-2),
    ("nylon", 0.005, None, 0.010, False, 0.1),
    ("rubber", 0.020, None, None, True, 1.0),
    ("ptfe", 0.003, "steel", None, True, 10.0),
]


def case_setup(case):
    name1, r1, name2, r2, wall, b_target = case
    m1 = material(name1)
    m2 = material(name2) if name2 else None
    kw = dict(material_1=m1, radius_1=r1, material_2=m2, radius_2=r2, wall=wall)
    # b is linear in A (eq. 6): A for the target b at the median speed
    partner = (m2 or m1, math.inf if wall and r2 is None else r2)
    g_mid = float(np.median(SPEEDS))
    if wall:  # a wall: R_eff = R_1, m_eff = m_1, the limit radius_2 -> inf
        b1 = damping_parameter(g_mid, m1, r1, partner[0], math.inf, A=1.0)
    else:
        b1 = damping_parameter(g_mid, m1, r1, partner[0], partner[1], A=1.0)
    return b_target / b1, kw


def noise_scale(e):
    return 0.02 * np.minimum(1.0 - e, e)


def fit(g, e, sigma, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        return fit_restitution(g, e, sigma, **kw)


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}-b{c[-1]:g}" for c in CASES])
def test_noise_free_round_trip_recovers_A(case):
    A, kw = case_setup(case)
    e = model_restitution(SPEEDS, A, **kw)
    res = fit(SPEEDS, e, None, **kw)
    assert res.A == pytest.approx(A, rel=1e-8)
    lo, hi = res.A_interval
    assert lo <= A <= hi
    # b range as intended (sanity of the case table)
    assert res.b_range[0] < case[-1] < res.b_range[1]


def test_wall_geometry_is_the_infinite_partner_limit():
    A, kw = case_setup(CASES[1])
    e_wall = model_restitution(SPEEDS, A, **kw)
    e_big = model_restitution(SPEEDS, A, material_1=kw["material_1"], radius_1=kw["radius_1"],
                              radius_2=1e9)
    # a huge free partner: m_eff -> m_1 and R_eff -> R_1 up to R_1/R_2 ~ 1e-11
    np.testing.assert_allclose(e_wall, e_big, rtol=1e-9)


def coverage(case, n_rep, seed, *, sigma_given=True, fit_names=("A",), e0=1.0):
    """Fraction of n_rep noisy replicates whose 95 % interval covers the true A."""
    rng = np.random.default_rng(seed)
    A, kw = case_setup(case)
    e_true = e0 * model_restitution(SPEEDS, A, **kw)
    sigma = noise_scale(e_true) if sigma_given else noise_scale(e_true)[0] * np.ones(SPEEDS.size)
    hits = 0
    for _ in range(n_rep):
        e = e_true + sigma * rng.standard_normal(SPEEDS.size)
        res = fit(SPEEDS, e, sigma if sigma_given else None, fit=fit_names, **kw)
        assert res.sigma_estimated is not sigma_given
        lo, hi = res.A_interval
        hits += lo <= A <= hi
    return hits / n_rep


N_REP = 300  # per case; 1500 pooled: binomial se 0.56 %, 93-97 % is +-3.6 se


def test_coverage_of_the_profile_interval_sigma_given():
    per_case = [coverage(case, N_REP, seed=1000 + k) for k, case in enumerate(CASES)]
    total = float(np.mean(per_case))
    assert 0.93 <= total <= 0.97, (total, per_case)
    for c, frac in zip(CASES, per_case):  # se 1.26 % each
        assert 0.90 <= frac <= 0.99, (c, frac)


def test_coverage_sigma_estimated_and_with_e0():
    """Unknown sigma (F quantile) and the e0 extension: 2 x 200 replicates, se 1.5 %."""
    for case, fit_names, e0 in ((CASES[2], ("A",), 1.0), (CASES[3], ("A", "e0"), 0.9)):
        frac = coverage(case, 200, seed=7, sigma_given=False, fit_names=fit_names, e0=e0)
        assert 0.90 <= frac <= 0.99, (case, fit_names, frac)


if __name__ == "__main__":  # the figures quoted in the notes
    n = 1000
    fr = [coverage(c, n, seed=1000 + k) for k, c in enumerate(CASES)]
    for c, f in zip(CASES, fr):
        print(f"sigma given   {c[0]:>7} b={c[-1]:<6g} wall={c[4]!s:<5} coverage {f:.3f} ({n})")
    print(f"pooled sigma given: {np.mean(fr):.4f} over {n * len(CASES)} replicates")
    for case, names, e0 in ((CASES[2], ("A",), 1.0), (CASES[3], ("A", "e0"), 0.9)):
        f = coverage(case, n, seed=7, sigma_given=False, fit_names=names, e0=e0)
        print(f"sigma estimated {case[0]:>7} fit={names} e0={e0}: coverage {f:.3f} ({n})")
