# Probe (session 4): the kernel's arrays on 2 MB transparent huge pages (each copied to a
# 2 MB-aligned slice of a 6 MB NumPy buffer, which NumPy madvises) against plain arrays.
# OMP_NUM_THREADS=1 python docs/measured/issue11/s4/hugepage_probe.py COPIES
import sys
import time

import numpy as np
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[4] / 'benchmarks'))
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
base, dt = settled_base(0.5)
copies = int(sys.argv[1])
s = tiled(base, copies)
st = advance(s, initial_state(s), 10, dt)
prm = S.params(s, dt)
steps = int(2e7 / s.n)
fn = K.make_advance(*S._flags(s))
def huge(a):
    buf = np.empty((6 << 20) // 8 + a.size + 512, dtype=np.float64 if a.dtype.kind == 'f' else a.dtype)
    off = (-buf.ctypes.data % (2 << 20)) // buf.itemsize
    v = buf[off:off + a.size].reshape(a.shape); v[...] = a
    return v
def make(hp):
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    if hp:
        k = K.Kernel(*[huge(a) for a in k]); nbr = huge(nbr)
    return k, nbr, built
k, nbr, built = make(True); fn(k, prm, nbr, built, 2)
rates = {False: [], True: []}
for _ in range(4):
    for hp in (False, True):
        k, nbr, built = make(hp)
        t0 = time.perf_counter(); fn(k, prm, nbr, built, steps); rates[hp].append(s.n * steps / (time.perf_counter() - t0))
print(copies, {hp: f"{np.median(r):.3g}" for hp, r in rates.items()}, "AnonHuge:", [l for l in open('/proc/meminfo') if 'AnonHuge' in l][0].split()[1], "kB")
