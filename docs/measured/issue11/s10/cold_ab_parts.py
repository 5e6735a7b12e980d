"""Cold start of the default scene in parts, two checkouts side by side.

Run from the repository root::

    python docs/measured/issue11/s10/cold_ab_parts.py OTHER_CHECKOUT ROUNDS

Each round runs, in a fresh process with an empty numba cache, for this checkout and for
OTHER_CHECKOUT in turn (the order alternates), and times: the import of collide.dem with
the default chute scene built; ``initial_state`` (the list and the forces of the given
state); one ``advance`` step. The issue's "6.1 s" (at 01f1219) was its
benchmark's first ``advance`` step after ``initial_state``; session 9's figure is
``initial_state`` plus that step. Prints each part's median for both sides and the
medians of the rounds' ratios (this / other), of each part and of the sum of the last two.
"""
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s9"))
from cold_ab import fresh_process  # noqa: E402

SNIPPET = """
import time
t0 = time.perf_counter()
import collide
from collide.dem import advance, chute_scene, initial_state, suggest_timestep
s = chute_scene()
t1 = time.perf_counter()
st = initial_state(s)
t2 = time.perf_counter()
advance(s, st, 1, suggest_timestep(s))
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, collide.__file__)
"""
PARTS = ("import + scene", "initial_state", "first step", "state + step")


def cold(checkout):
    a, b, c = map(float, fresh_process(checkout, SNIPPET)[:3])
    return a, b, c, b + c


def main():
    this, other = Path.cwd(), Path(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    a, b = [], []
    for r in range(rounds):
        pair = [(a, this), (b, other)] if r % 2 == 0 else [(b, other), (a, this)]
        for store, where in pair:
            store.append(cold(where))
        print(f"round {r}: this " + " / ".join(f"{x:.2f}" for x in a[-1]) + " s; other "
              + " / ".join(f"{x:.2f}" for x in b[-1]) + " s", flush=True)
    for k, name in enumerate(PARTS):
        ratios = [x[k] / y[k] for x, y in zip(a, b)]
        q = statistics.quantiles(ratios, n=4) if rounds > 1 else [ratios[0]] * 3
        print(f"{name:>15}: median this {statistics.median(x[k] for x in a):.2f} s, other "
              f"{statistics.median(y[k] for y in b):.2f} s; this/other "
              f"{statistics.median(ratios):.3f} (q25 {q[0]:.3f}, q75 {q[2]:.3f})")
    print(f"{rounds} rounds; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
