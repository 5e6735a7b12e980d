import sys, time
sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
base, dt = settled_base(0.5)
s = tiled(base, 1000)
st = advance(s, initial_state(s), 1, dt)
for n in (0, 1, 100, 300):
    ts = []
    for r in range(2):
        t0 = time.process_time(); out = advance(s, st, n, dt); ts.append(time.process_time() - t0)
    print(f"steps={n}: CPU {min(ts):.2f} s -> {s.n * n / min(ts) if n else 0:.3g} sphere-steps/s", flush=True)
