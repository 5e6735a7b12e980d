"""The density profile against the direct sum over all edges (issue 11, session 10).

From the repository root::

    python docs/measured/issue11/s10/density_profile_probe.py

Prints (1) the largest difference of ``collide.dem.density_profile`` from the direct sum
(every disc's area below every edge, the formula before afe3243) over 300 random packs,
relative to the profile's largest value; (2) the largest absolute error of both against a
long-double evaluation of the direct sum, 60 packs of 300 discs; (3) the time of one frame
of 1000 spheres, bins of 0.01 m up to 15 m (the Fig. 2 analysis), both ways.
"""
import time

import numpy as np

from collide.dem.observe import bin_edges, density_profile, disc_area_below


def direct(pos, r, L, base=0.0, *, bin_width, height):
    """The sum of every disc's area below every edge (density_profile before afe3243)."""
    pos, r = np.asarray(pos, float), np.asarray(r, float)
    edges = bin_edges(bin_width, height)
    below = disc_area_below(edges[:, None], (pos[:, 1] - base)[None, :], r[None, :]).sum(1)
    return np.diff(below) / (L * np.diff(edges))


def long_double(pos, r, L, *, bin_width, height):
    """The same sum in long double: the independent reference (disc_area_below's formula
    evaluated at 64-bit mantissa, pi / 2 as arcsin(1) in long double)."""
    ld = np.longdouble
    pos, r = np.asarray(pos, ld), np.asarray(r, ld)
    edges = bin_edges(bin_width, height).astype(ld)
    u = np.clip((edges[:, None] - pos[:, 1][None, :]) / r[None, :], -1, 1)
    below = (r[None, :] ** 2 * (u * np.sqrt(1 - u * u) + np.arcsin(u) + np.arcsin(ld(1)))).sum(1)
    return np.diff(below) / (ld(L) * np.diff(edges))


rng = np.random.default_rng(1)
worst = 0.0
for trial in range(300):
    n, L, R, H = int(rng.integers(1, 400)), rng.uniform(0.5, 20), rng.uniform(1e-3, 0.2), \
        rng.uniform(0.05, 3)
    r = rng.uniform(0.5 * R, 1.5 * R, n)
    pos = np.column_stack([rng.uniform(0, L, n), rng.uniform(-0.3 * H, 1.3 * H, n)])
    bw = rng.choice([1e-4, 1e-3, 0.01, 0.05, 0.3]) * rng.uniform(0.5, 2)
    base = rng.uniform(-0.1, 0.1)
    p1 = density_profile(pos, r, L, base, bin_width=bw, height=H)[1]
    p2 = direct(pos, r, L, base, bin_width=bw, height=H)
    worst = max(worst, float(np.max(np.abs(p1 - p2)) / max(np.max(p2), 1e-300)))
print(f"(1) largest |new - direct| / max(direct), 300 packs: {worst:.2e}")
ws = wd = 0.0
for t in range(60):
    r = rng.uniform(0.04, 0.06, 300)
    pos = np.column_stack([rng.uniform(0, 10, 300), rng.uniform(0, 1.5, 300)])
    ref = long_double(pos, r, 10, bin_width=0.01, height=3.0)
    ws = max(ws, float(np.max(np.abs(density_profile(pos, r, 10, bin_width=0.01, height=3.0)[1]
                                     - ref))))
    wd = max(wd, float(np.max(np.abs(direct(pos, r, 10, bin_width=0.01, height=3.0) - ref))))
print(f"(2) largest error against long double: new {ws:.2e}, direct {wd:.2e}")
pos = np.column_stack([rng.uniform(0, 10, 1000), rng.uniform(0, 1.2, 1000)])
r = rng.uniform(0.04, 0.06, 1000)
for name, f in (("new", lambda: density_profile(pos, r, 10.0, bin_width=0.01, height=15.0)),
                ("direct", lambda: direct(pos, r, 10.0, bin_width=0.01, height=15.0))):
    t = time.perf_counter()
    for _ in range(20):
        f()
    print(f"(3) one frame, {name}: {(time.perf_counter() - t) / 20 * 1e3:.2f} ms")
