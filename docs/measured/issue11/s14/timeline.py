"""Where the split cold compile's time goes, in fresh processes with empty numba caches.

Run from the repository root: ``python docs/measured/issue11/s14/timeline.py ROUNDS``.
Each round times, in ``initial_state`` of the default scene: the compile of each callee
in this process, the wait for the second process after them, and the rest (the closure
of ``make_advance``, which finds every callee compiled or cached, and the call).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

SNIPPET = r"""
import json, time
from collide.dem import chute_scene, initial_state, compiling, kernel as K
s = chute_scene()
marks = {}
for name in ("_entries", "_drift", "_touching", "_pairs", "_finish_rows", "_copy_velocities"):
    d = getattr(K, name)
    def timed(sig, f=d.compile, name=name):
        t = time.perf_counter(); r = f(sig)
        marks.setdefault(name, time.perf_counter() - t)  # (the closure's typing calls again)
        return r
    d.compile = timed
start = compiling._start
def started(sigs):
    child = start(sigs)
    wait = child.wait
    def timed_wait(timeout):
        t = time.perf_counter(); r = wait(timeout); marks["wait"] = time.perf_counter() - t
        return r
    child.wait = timed_wait
    return child
compiling._start = started
t = time.perf_counter()
initial_state(s)
total = time.perf_counter() - t
marks["closure + call"] = total - sum(marks.values())
marks["total"] = total
print(json.dumps(marks))
"""


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    got = []
    for r in range(rounds):
        with tempfile.TemporaryDirectory() as cache:
            out = subprocess.run([sys.executable, "-c", SNIPPET], check=True, text=True,
                                 capture_output=True,
                                 env=dict(os.environ, NUMBA_CACHE_DIR=cache,
                                          PYTHONPATH=os.getcwd())).stdout
        got.append(json.loads(out.splitlines()[-1]))
        print(f"round {r}: " + ", ".join(f"{k} {v:.2f}" for k, v in got[-1].items()), flush=True)
    print("medians: " + ", ".join(f"{k} {statistics.median(g[k] for g in got):.2f} s"
                                  for k in got[0]))
    print(f"{rounds} rounds; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
