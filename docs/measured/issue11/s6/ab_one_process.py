"""Two checkouts' kernels in ONE process, rounds interleaved (issue 11, session 6).

From the repository root::

    git worktree add /tmp/base <commit>
    OMP_NUM_THREADS=1 python docs/measured/issue11/s6/ab_one_process.py /tmp/base COPIES THREADS ROUNDS [SPHERE_STEPS]

Both ``collide`` packages are copied to a scratch folder as ``cbase`` and ``cmain`` (the
package uses relative imports only) and step the same state of the tiled settled chute
(N = 1000 COPIES), alternating every round, so that this VM's drifts (2x within minutes
on 2026-12-21) hit both alike. Prints the medians and the median of the rounds'
ratios main/base with its quartiles, then whether the two kernels' last rounds left the
same bits in every array of the kernel's record (session 8: the arrays that differ, with
the largest difference, else "the same bits").
"""
import importlib
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

root = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(root / "benchmarks"))
from dem_throughput import settled_base, tiled  # noqa: E402

from collide.dem import advance, initial_state  # noqa: E402

other, copies, T, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
ss = float(sys.argv[5]) if len(sys.argv) > 5 else 1e7
scratch = Path(tempfile.mkdtemp())
for name, src in (("cbase", Path(other) / "collide"), ("cmain", root / "collide")):
    shutil.copytree(src, scratch / name, ignore=shutil.ignore_patterns("__pycache__"))
sys.path.insert(0, str(scratch))
base, dt = settled_base(0.5)
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
steps = max(1, int(ss / s.n))
fns = {}
for name in ("cbase", "cmain"):
    S = importlib.import_module(f"{name}.dem.simulate")
    K = importlib.import_module(f"{name}.dem.kernel")
    fns[name] = (S, K.make_advance(*S._flags(s), T), S.params(s, dt))
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    fns[name][1](k, fns[name][2], nbr, built, 2)  # compile
rates = {n: [] for n in fns}
last = {}
for r in range(rounds):
    for name in (("cbase", "cmain") if r % 2 == 0 else ("cmain", "cbase")):
        S, f, prm = fns[name]
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        t0 = time.perf_counter()
        out = f(k, prm, nbr, built, steps)
        rates[name].append(s.n * steps / (time.perf_counter() - t0))
        last[name] = (out[:3], k)
b, m = np.array(rates["cbase"]), np.array(rates["cmain"])
print(f"N={s.n} T={T} steps={steps}: base {np.median(b):.3g} main {np.median(m):.3g}  "
      f"median ratio main/base {np.median(m / b):.3f} (q25 {np.quantile(m / b, .25):.3f} "
      f"q75 {np.quantile(m / b, .75):.3f})")
(ob, kb), (om, km) = last["cbase"], last["cmain"]
diff = [f"{f} (max {np.abs(getattr(kb, f) - getattr(km, f)).max():.3g})" for f in kb._fields
        if not np.array_equal(getattr(kb, f), getattr(km, f))]
print(f"outcome (status, steps, builds) base {ob} main {om}; arrays: "
      + (", ".join(diff) + " differ" if diff else f"the same bits in all {len(kb._fields)}"))
