"""Do the correctly scaled chute runs repeat the original's arithmetic bit for bit?

Run from the repository root::

    NUMBA_CACHE_DIR=$(mktemp -d) python docs/measured/issue11/s9/alpha_exact_probe.py [ALPHA]

For alpha = 16 (or 1/16) every number of the scaled scene of paper_figures/_chute.py is
the original's times a power of two, so exact IEEE arithmetic gives the original's
trajectory scaled exactly. This steps the default-size original and the correctly scaled
scene side by side (calls of 500 steps, then of 1) and prints the first step at which a
position, velocity, acceleration or spin stops being the exact scaled copy, the spheres
that differ there, and their contacts (partner, compression / R, first step in contact?).
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[4] / "paper_figures"))
import _chute  # noqa: E402

from collide import dem  # noqa: E402
from collide.dem.space import periodic_dx_array  # noqa: E402

alpha = float(eval(sys.argv[1])) if len(sys.argv) > 1 else 16.0
cases = {c.key: c for c in _chute.cases("default")}
so = _chute.scene_for(cases["original_seed0"], "default")
key = "correct_alpha16" if alpha == 16.0 else "correct_alpha1_16"
sa = _chute.scene_for(cases[key], "default")
q = alpha ** 0.5


def same(A, B):
    return (np.array_equal(A.positions, B.positions / alpha)
            and np.array_equal(A.velocities, B.velocities / q)
            and np.array_equal(A.accelerations, B.accelerations)
            and np.array_equal(A.spins, B.spins * q))


A, B, n = dem.initial_state(so), dem.initial_state(sa), 0
for chunk in (500, 1):
    while n < 200_000:
        A2, B2 = dem.advance(so, A, chunk, so.dt), dem.advance(sa, B, chunk, sa.dt)
        if not same(A2, B2):
            break
        A, B, n = A2, B2, n + chunk
if n >= 200_000:
    print(f"alpha = {alpha}: the exact scaled copy for {n} steps")
    sys.exit()
bad = np.nonzero(np.any(A2.accelerations != B2.accelerations, axis=1))[0]
print(f"alpha = {alpha}: first step that differs: {n + 1} (t = {(n + 1) * so.dt:.4f} s); "
      f"spheres whose acceleration differs: {bad.tolist()}")
h = 0.5 * so.dt
x1 = A.positions + so.dt * (A.velocities + h * A.accelerations)
vp = A.velocities + so.dt * (1.5 * A.accelerations - 0.5 * A.previous_accelerations)
allp = np.vstack([x1, so.base_positions])
allr = np.concatenate([so.radii, so.base_radii])
for i in bad:
    dx = periodic_dx_array(allp[:, 0] - x1[i, 0], so.length)
    dy = allp[:, 1] - x1[i, 1]
    r = np.hypot(dx, dy)
    comp = so.radii[i] + allr - r
    for j in np.nonzero(comp > 0)[0]:
        if j == i:
            continue
        vj = vp[j] if j < so.n else np.zeros(2)
        xd = ((vp[i] - vj) @ [dx[j], dy[j]]) / r[j]
        onset = bool(xd > 0 and comp[j] < (1 + 1e-6) * xd * so.dt)
        print(f"  sphere {i}: partner {j}, compression {comp[j] / so.radii[i]:.3g} R, "
              f"first step in contact: {onset}")
