"""Cold compile of the default scene's first step, two checkouts side by side.

Run from the repository root::

    python docs/measured/issue11/s9/cold_ab.py OTHER_CHECKOUT ROUNDS

Each round runs, in a fresh process with an empty numba cache, for this checkout and
for OTHER_CHECKOUT in turn (the order alternates): import collide.dem, build the default
chute scene, then time ``initial_state`` and one ``advance`` step (what
benchmarks/dem_throughput.py calls "list + forces + first step"). Prints each side's
median and the median of the rounds' ratios (this / other).
"""
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

SNIPPET = """
import time
import collide
from collide.dem import advance, chute_scene, initial_state, suggest_timestep
s = chute_scene()
t = time.perf_counter()
st = initial_state(s)
advance(s, st, 1, suggest_timestep(s))
print(time.perf_counter() - t, collide.__file__)
"""


def fresh_process(checkout, snippet):
    """``snippet``'s printed words, run in a fresh process with an empty numba cache and
    ``checkout`` first on the path (its last word must be a path in ``checkout``)."""
    with tempfile.TemporaryDirectory() as cache:
        script = Path(cache) / "first_step.py"
        script.write_text(snippet)
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(checkout))
        out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                             text=True, check=True).stdout.split()
        assert Path(out[-1]).resolve().is_relative_to(Path(checkout).resolve()), out
        return out


def cold(checkout):
    return float(fresh_process(checkout, SNIPPET)[0])


def main():
    this, other = Path.cwd(), Path(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    a, b = [], []
    for r in range(rounds):
        if r % 2:
            b.append(cold(other))
            a.append(cold(this))
        else:
            a.append(cold(this))
            b.append(cold(other))
        print(f"round {r}: this {a[-1]:.2f} s, other {b[-1]:.2f} s", flush=True)
    ratios = [x / y for x, y in zip(a, b)]
    q = statistics.quantiles(ratios, n=4) if rounds > 1 else [ratios[0]] * 3
    print(f"median this {statistics.median(a):.2f} s, other {statistics.median(b):.2f} s; "
          f"this/other {statistics.median(ratios):.3f} (q25 {q[0]:.3f}, q75 {q[2]:.3f}; "
          f"{rounds} rounds); load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
