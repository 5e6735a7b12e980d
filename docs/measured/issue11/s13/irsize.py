import time, collections
from numba.core import codegen as cg
S = []
orig = cg.CPUCodeLibrary.add_ir_module
def f(self, m):
    s = str(m); S.append((self.name[:50], len(s), s.count("\n")))
    return orig(self, m)
cg.CPUCodeLibrary.add_ir_module = f
from collide.dem import chute_scene, initial_state
st = initial_state(chute_scene())
for n, c, l in sorted(S, key=lambda x: -x[1]): print(f"{c:9d} chars {l:6d} lines  {n}")
