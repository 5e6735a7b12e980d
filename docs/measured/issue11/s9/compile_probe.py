"""Where the cold compile of the default scene's first step goes: every numba
compilation (dispatcher, signature) with its own wall time, from numba's event API.

Run: NUMBA_CACHE_DIR=$(mktemp -d) python docs/measured/issue11/s9/compile_probe.py
"""
import time
from collections import defaultdict

from numba.core import event

from collide.dem import advance, chute_scene, initial_state, suggest_timestep

starts, spans = {}, []


class Listener(event.Listener):
    def on_start(self, ev):
        starts[id(ev.data["dispatcher"]), str(ev.data["args"])] = time.perf_counter()

    def on_end(self, ev):
        key = id(ev.data["dispatcher"]), str(ev.data["args"])
        spans.append((ev.data["dispatcher"].py_func.__qualname__, str(ev.data["args"])[:60],
                      starts.pop(key), time.perf_counter()))


llvm = event.install_recorder("numba:llvm_lock")
t0 = time.perf_counter()
with event.install_listener("numba:compile", Listener()), llvm as rec:
    s = chute_scene()
    st = initial_state(s)
    t1 = time.perf_counter()
    advance(s, st, 1, suggest_timestep(s))
t2 = time.perf_counter()
lock = sum(b[0] - a[0] for a, b in zip(rec.buffer[::2], rec.buffer[1::2]))
print(f"initial_state {t1 - t0:.2f} s, advance {t2 - t1:.2f} s; LLVM lock held {lock:.2f} s")
# own time: a span less the spans nested in it
own = defaultdict(float)
count = defaultdict(int)
for name, args, a, b in spans:
    inner = sum(d - c for n2, a2, c, d in spans if c > a and d < b and not any(
        c > c3 and d < d3 and c3 > a and d3 < b for _, _, c3, d3 in spans))
    own[name] += (b - a) - inner
    count[name] += 1
for name in sorted(own, key=own.get, reverse=True):
    print(f"{own[name]:6.2f} s  {count[name]:2d}x  {name}")
print(f"{sum(own.values()):6.2f} s  in all")
