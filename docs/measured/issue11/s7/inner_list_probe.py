"""Listed entries and near-contacts per sphere in the settled 1000-sphere chute (issue 11, session 7):
would a second, tighter list make phase 1 cheaper? From the repository root:
``OMP_NUM_THREADS=1 python docs/measured/issue11/s7/inner_list_probe.py``."""
import sys, numpy as np
sys.path.insert(0, "benchmarks")
from dem_throughput import settled_base, tiled
from collide.dem import advance, initial_state
from collide.dem import kernel as K, simulate as S
from collide.dem.space import periodic_dx_array
base, dt = settled_base(0.5)
s = base
st = advance(s, initial_state(s), 10, dt)
prm = S.params(s, dt)
fn = K.make_advance(*S._flags(s), 1)
k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
out = fn(k, prm, nbr, built, 1); nbr = out[3]
steps = 20000
out = fn(k, prm, nbr, True, steps); nbr=out[3]
print("skin", prm.skin, "Rmean", k.radii[:prm.n].mean(), "builds", out[2], "steps/build", steps/out[2])
n = prm.n
print("vmax*dt/skin", np.sqrt((k.vel**2).sum(1)).max()*dt/prm.skin)
rows = np.repeat(np.arange(n), np.diff(k.start[:n+1])); js = nbr[:k.start[n]]
dx = periodic_dx_array(k.pos[js,0]-k.pos[rows,0], prm.length)
dy = k.pos[js,1]-k.pos[rows,1]
gap = np.hypot(dx,dy) - (k.radii[rows]+k.radii[js])
print("entries/sphere", len(js)/n, "touching/sphere", (gap<0).sum()/n)
for f in (0.02, 0.05, 0.1, 0.2, 0.3):
    print(f"gap < {f} skin: {(gap < f*prm.skin).sum()/n:.3f} per sphere")
