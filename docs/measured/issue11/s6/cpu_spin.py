"""A pure-Python loop timed 8 times: a compute-only reference for this VM's drift (issue 11, session 6)."""
import time
def f():
    s=0
    for i in range(3_000_000): s+=i
    return s
for r in range(8):
    t=time.perf_counter(); f(); print(f"{time.perf_counter()-t:.3f}", end=" ", flush=True)
print()
