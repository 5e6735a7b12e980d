"""Size classes for LAMMPS's mass-scaled damping (collide.export.classes), without LAMMPS.

The reference is brute force: for every pair of actual particles, the effective A
that LAMMPS applies is A m_eff(m_i, m_j) / m_eff(M_k, M_l); its worst deviation must
be the reported one and stay under the tolerance.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from collide.export import damping_table, size_classes


def brute_force_errors(m, cls):
    M = cls.masses[cls.index]
    pair = (m[:, None] * m[None, :] / (m[:, None] + m[None, :])) \
        / (M[:, None] * M[None, :] / (M[:, None] + M[None, :]))
    base = m / M  # frozen partner: m_eff = m of the free sphere
    return np.abs(pair - 1).max(), np.abs(base - 1).max()


@given(seed=st.integers(0, 10_000), poly=st.floats(0.0, 0.6),
       tol=st.sampled_from([0.003, 0.01, 0.05]))
def test_every_contact_within_tolerance(seed, poly, tol):
    rng = np.random.default_rng(seed)
    r = 0.05 * (1 + poly * rng.uniform(-1, 1, 300))
    m = 4 / 3 * math.pi * 2000 * r**3
    cls = size_classes(m, tolerance=tol)
    pair_err, base_err = brute_force_errors(m, cls)
    assert pair_err <= tol * (1 + 1e-12)
    assert base_err <= tol * (1 + 1e-12)
    # the reported worst cases are the actual ones (extremes are members of the classes)
    assert cls.pair_error == pytest.approx(pair_err, rel=1e-9, abs=1e-15)
    assert cls.single_error == pytest.approx(base_err, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("tol", [0.002, 0.01, 0.03])
def test_number_of_classes_is_minimal_on_a_grid(tol):
    """On a geometric grid (points a log-step s apart) an interval of mass ratio
    r = (1+tol)/(1-tol) holds at most floor(log r / s) + 1 points, so no cover has fewer
    than ceil(N / (floor(log r / s) + 1)) classes: the greedy cover must reach it."""
    n = 5000
    m = np.geomspace(1.0, 3.375, n)  # polydispersity 0.2 in radius
    cls = size_classes(m, tolerance=tol)
    per_class = math.floor(math.log((1 + tol) / (1 - tol)) / math.log(m[1] / m[0])) + 1
    assert cls.n_classes == math.ceil(n / per_class)
    assert cls.max_error <= tol * (1 + 1e-12)


def test_monodisperse_is_one_exact_class():
    cls = size_classes(np.full(10, 1.047))
    assert cls.n_classes == 1 and cls.max_error == 0.0
    np.testing.assert_array_equal(cls.index, 0)


def test_n_classes_gives_the_smallest_tolerance():
    rng = np.random.default_rng(1)
    m = rng.uniform(1.0, 3.0, 400)
    cls = size_classes(m, n_classes=8)
    assert cls.n_classes <= 8
    assert size_classes(m, tolerance=cls.tolerance * (1 - 1e-6)).n_classes > 8
    assert cls.max_error <= cls.tolerance * (1 + 1e-9)


def test_damping_table_reproduces_A_for_representatives():
    M = np.array([0.5, 1.0, 2.0])
    A, Yr = 2e-5, 8e9
    eta = damping_table(M, A, Yr, base=True)
    meff = M[:, None] * M[None, :] / (M[:, None] + M[None, :])
    np.testing.assert_allclose(eta[:3, :3] * meff, A * Yr, rtol=1e-15)
    np.testing.assert_allclose(eta[:3, 3] * M, A * Yr, rtol=1e-15)  # frozen: m_eff = m
    np.testing.assert_array_equal(eta, eta.T)


@pytest.mark.parametrize("kw, name", [({"tolerance": 0.0}, "tolerance"),
                                      ({"tolerance": 1.5}, "tolerance"),
                                      ({"n_classes": 0}, "n_classes")])
def test_bad_input_names_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        size_classes([1.0, 2.0], **kw)


def test_bad_masses():
    with pytest.raises(ValueError, match="masses"):
        size_classes([1.0, -2.0])
