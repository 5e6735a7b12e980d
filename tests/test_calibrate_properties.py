"""Noise-free round trip over the class of problems (hypothesis): any material of the
table, sphere-sphere or sphere-wall, radii 1 mm - 10 cm, b(median speed) in [1e-3, 10],
speeds spanning 1-2 decades, both ends: A comes back to <= 1e-8 relative, inside its
interval."""

import math
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from collide import MATERIALS
from collide.calibrate import ValidityWarning, fit_restitution, model_restitution
from collide.collision import damping_parameter

NAMES = sorted(n for n in MATERIALS if n != "chute")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(NAMES), wall=st.booleans(),
       log_r=st.floats(math.log(1e-3), math.log(0.1)),
       log_ratio=st.floats(-1.0, 1.0),
       log_b=st.floats(math.log(1e-3), math.log(10.0)),
       g_lo=st.floats(0.05, 1.0), decades=st.floats(1.0, 2.0),
       end=st.sampled_from(["force", "geometric"]))
def test_noise_free_round_trip(name, wall, log_r, log_ratio, log_b, g_lo, decades, end):
    m, r1 = MATERIALS[name], math.exp(log_r)
    r2 = None if wall else r1 * math.exp(log_ratio)
    g = np.geomspace(g_lo, g_lo * 10**decades, 6)
    partner = math.inf if wall else r2
    A = math.exp(log_b) / damping_parameter(float(np.median(g)), m, r1, m, partner, A=1.0)
    kw = dict(material_1=m, radius_1=r1, radius_2=r2, wall=wall, end=end)
    e = model_restitution(g, A, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        res = fit_restitution(g, e, **kw)
    assert abs(res.A / A - 1) <= 1e-8, (res.A / A - 1, res.b_range)
    lo, hi = res.A_interval
    assert lo <= A <= hi
