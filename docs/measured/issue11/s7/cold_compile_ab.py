"""Alternate cold compiles (empty numba cache) of checkouts: python cold_ab.py ROUNDS DIR..."""
import subprocess, sys, tempfile, os, json, statistics
SNIP = r'''
import time, collections
from llvmlite.binding import newpassmanagers as npm, executionengine as ee
T = [0.0]
for cls in (npm.ModulePassManager, npm.FunctionPassManager):
    orig = cls.run
    def run(self, obj, pb, _o=orig):
        t0 = time.perf_counter(); r = _o(self, obj, pb); T[0] += time.perf_counter() - t0; return r
    cls.run = run
of = ee.ExecutionEngine.finalize_object
def fin(self):
    t0 = time.perf_counter(); r = of(self); T[0] += time.perf_counter() - t0; return r
ee.ExecutionEngine.finalize_object = fin
import numba
from collide.dem import chute_scene, initial_state, advance, suggest_timestep
s = chute_scene()
t0 = time.perf_counter()
st = initial_state(s); advance(s, st, 1, suggest_timestep(s))
print(time.perf_counter() - t0, T[0])
'''
rounds = int(sys.argv[1]); dirs = sys.argv[2:]
res = {d: [] for d in dirs}
for r in range(rounds):
    for d in (dirs if r % 2 == 0 else dirs[::-1]):
        with tempfile.TemporaryDirectory() as c:
            f = os.path.join(c, "snip.py"); open(f, "w").write(SNIP)
            env = dict(os.environ, NUMBA_CACHE_DIR=c, PYTHONPATH=d, OMP_NUM_THREADS="1")
            out = subprocess.run([sys.executable, f], env=env, capture_output=True, text=True, cwd=c)
            t, l = map(float, out.stdout.split()[-2:])
            res[d].append((t, l)); print(d, f"{t:.2f} llvm {l:.2f}", flush=True)
for d, v in res.items():
    print(d, "median first step", statistics.median(x[0] for x in v), "llvm", statistics.median(x[1] for x in v))
b = dirs[0]
for d in dirs[1:]:
    print("paired ratio", d, "/", b, statistics.median(v[0] / w[0] for v, w in zip(res[d], res[b])))
