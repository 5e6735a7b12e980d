"""Where the fork-split cold compile's time goes, in fresh processes with empty caches.

Run from the repository root: ``python docs/measured/issue11/s15/timeline.py ROUNDS``.
Each round times, in ``initial_state`` of the default scene (seconds from its call):
numba's set-up before the fork, which callees each process compiled and when it was done,
the wait for the second process, and the rest (the closure of ``make_advance``, which
finds every callee compiled or cached, and the call).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

SNIPPET = r"""
import json, os, sys, time
from collide.dem import chute_scene, initial_state, compiling, kernel as K
s = chute_scene()
log, parent = sys.argv[1], os.getpid()
one = compiling._compile_one
def logged(name, sig):  # (in both processes: who compiled what, when)
    t = time.perf_counter(); one(name, sig)
    with open(log, "a") as f:
        f.write(json.dumps([os.getpid() == parent, name, t - t0, time.perf_counter() - t0]) + "\n")
compiling._compile_one = logged
marks = {}
fork = compiling._fork
def forked(*args):
    t = time.perf_counter(); child = fork(*args); marks["set-up + fork"] = time.perf_counter() - t
    wait = child.wait
    def timed_wait(timeout):
        t = time.perf_counter(); r = wait(timeout); marks["wait"] = time.perf_counter() - t
        return r
    child.wait = timed_wait
    return child
compiling._fork = forked
t0 = time.perf_counter()
initial_state(s)
marks["total"] = time.perf_counter() - t0
rows = [json.loads(x) for x in open(log)]
here = [r for r in rows if r[0]]
there = [r for r in rows if not r[0]]
marks["compiles here"] = sum(r[3] - r[2] for r in here)
marks["here done at"] = max(r[3] for r in here)
marks["second done at"] = max(r[3] for r in there)
marks["closure + call"] = marks["total"] - marks["here done at"] - marks.get("wait", 0.0)
marks["here"] = " ".join(r[1] for r in here)
marks["second"] = " ".join(r[1] for r in there)
print(json.dumps(marks))
"""


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    got = []
    for r in range(rounds):
        with tempfile.TemporaryDirectory() as cache:
            out = subprocess.run([sys.executable, "-c", SNIPPET, os.path.join(cache, "log")],
                                 check=True, text=True, capture_output=True,
                                 env=dict(os.environ, NUMBA_CACHE_DIR=cache,
                                          PYTHONPATH=os.getcwd())).stdout
        got.append(json.loads(out.splitlines()[-1]))
        print(f"round {r}: " + ", ".join(f"{k} {v:.2f}" if isinstance(v, float) else f"{k}: {v}"
                                          for k, v in got[-1].items()), flush=True)
    print("medians: " + ", ".join(f"{k} {statistics.median(g[k] for g in got):.2f} s"
                                  for k in got[0] if isinstance(got[0][k], float)))
    print(f"{rounds} rounds; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
