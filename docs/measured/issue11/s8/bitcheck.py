"""Two checkouts' kernels step the same state; their arrays compared bit for bit.

From the repository root::

    git worktree add /tmp/base <commit>
    OMP_NUM_THREADS=2 python docs/measured/issue11/s8/bitcheck.py /tmp/base COPIES THREADS STEPS

(the tiled settled chute of ``benchmarks/dem_throughput.py``, N = 1000 COPIES, as in
``../s6/ab_one_process.py``). Prints each kernel's outcome and, per array of the
:class:`~collide.dem.kernel.Kernel` record, "identical" or the largest difference.
"""
import importlib
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

root = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(root / "benchmarks"))
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
other, copies, T, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
scratch = Path(tempfile.mkdtemp())
for name, src in (("cbase", Path(other) / "collide"), ("cmain", root / "collide")):
    shutil.copytree(src, scratch / name, ignore=shutil.ignore_patterns("__pycache__"))
sys.path.insert(0, str(scratch))
base, dt = settled_base(0.5)
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
res = {}
for name in ("cbase", "cmain"):
    S = importlib.import_module(f"{name}.dem.simulate")
    K = importlib.import_module(f"{name}.dem.kernel")
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    out = K.make_advance(*S._flags(s), T)(k, S.params(s, dt), nbr, built, steps)
    res[name] = (out, k)
(o1, k1), (o2, k2) = res["cbase"], res["cmain"]
print("outcomes", o1[:3], o2[:3], o1[4:], o2[4:])
for f in k1._fields:
    a, b = getattr(k1, f), getattr(k2, f)
    print(f, "identical" if np.array_equal(a, b) else f"DIFFER max {np.abs(a - b).max():.3g}")
