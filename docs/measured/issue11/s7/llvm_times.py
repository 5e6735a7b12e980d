import time, collections
from llvmlite.binding import newpassmanagers as npm, executionengine as ee
T = collections.defaultdict(float)
for cls in (npm.ModulePassManager, npm.FunctionPassManager):
    orig = cls.run
    def run(self, obj, pb, _o=orig, _c=cls.__name__):
        t0 = time.perf_counter(); r = _o(self, obj, pb)
        nm = getattr(obj, 'name', '?')
        T[(_c, nm[:60])] += time.perf_counter() - t0; return r
    cls.run = run
orig_f = ee.ExecutionEngine.finalize_object
def fin(self):
    t0 = time.perf_counter(); r = orig_f(self); T[('finalize', '')] += time.perf_counter() - t0; return r
ee.ExecutionEngine.finalize_object = fin
from collide.dem import chute_scene, initial_state, advance, suggest_timestep
s = chute_scene()
t0 = time.perf_counter()
st = initial_state(s); advance(s, st, 1, suggest_timestep(s))
print("first step", time.perf_counter() - t0, "llvm total", sum(T.values()))
for k, v in sorted(T.items(), key=lambda kv: -kv[1])[:25]: print(f"{v:6.3f} {k}")
