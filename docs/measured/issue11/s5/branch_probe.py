"""Branch-predictor probe (issue 11, session 5): is the kernel's speed at N = 1000 the
branch predictor having learnt the step's pattern of branch outcomes?

Usage, from the repository root: ``OMP_NUM_THREADS=1 python
docs/measured/issue11/s5/branch_probe.py M CALLS`` (M steps per call, CALLS calls).

The settled 1000-sphere chute of benchmarks/dem_throughput.py gives two states, A and
B (A advanced 20 000 steps). The kernel steps, in calls of M steps: A alone; B alone;
A and an identical copy A' in turns (the same branch outcomes, twice the memory); A and
B in turns (different outcomes, the same memory as A A'); B and B'. Printed: the median
rate of 5 rounds and its median ratio to A alone. If only memory mattered, A B would run
at the mean of A and B like A A' does; a predictor that learnt one state's outcomes
loses them at every switch.
"""
import sys, time
sys.path.insert(0, "benchmarks")
import numpy as np
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
base, dt = settled_base(0.5)
s = base
stA = advance(s, initial_state(s), 10, dt)
stB = advance(s, stA, 20000, dt)
prm = S.params(s, dt)
fn = K.make_advance(*S._flags(s), 1)
M = int(sys.argv[1]) if len(sys.argv) > 1 else 50
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 200
def system(st):
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    return [k, nbr, built]
def run(systems):
    for sy in systems:
        out = fn(sy[0], prm, sy[1], sy[2], 1); sy[1] = out[3]; sy[2] = True
    t0 = time.perf_counter()
    for c in range(calls):
        sy = systems[c % len(systems)]
        out = fn(sy[0], prm, sy[1], sy[2], M)
        sy[1] = out[3]; sy[2] = True
    return s.n * M * calls / (time.perf_counter() - t0)
res = {"A": [], "B": [], "AA'": [], "AB": [], "BB'": []}
for r in range(5):
    res["A"].append(run([system(stA)]))
    res["B"].append(run([system(stB)]))
    res["AA'"].append(run([system(stA), system(stA)]))
    res["AB"].append(run([system(stA), system(stB)]))
    res["BB'"].append(run([system(stB), system(stB)]))
ref = np.array(res["A"])
for key, v in res.items():
    v = np.array(v)
    print(f"{key:4s} median {np.median(v):.3g}  paired/A {np.median(v/ref):.3f}")
