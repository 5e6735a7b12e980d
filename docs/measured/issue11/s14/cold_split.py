"""Cold start of the default scene: the split compile, one process, and the filed kernel.

Run from the repository root::

    python docs/measured/issue11/s14/cold_split.py FILED_CHECKOUT ROUNDS

FILED_CHECKOUT is a checkout of 01f1219 (the kernel issue 11 was filed against; its
"6.1 s" was that checkout's first ``advance`` step after ``initial_state``). Each round
runs, in fresh processes with empty numba caches and in a rotating order: this checkout
as it is (the compile split over two processes, collide.dem.compiling), this checkout with
``COLLIDE_COMPILE_PROCESSES=1`` (one process, as before), and FILED_CHECKOUT. Each times
the import of collide.dem with the default scene built, ``initial_state`` and one
``advance`` step. Prints medians, the medians of the rounds' ratios, and this machine's
figures on the issue's scale: 6.1 s x (ours: state + step) / (filed: first step).
"""
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s10"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s9"))
import cold_ab  # noqa: E402
from cold_ab_parts import PARTS, SNIPPET  # noqa: E402


def cold(checkout, env):
    old = dict(os.environ)
    os.environ.update(env)
    try:
        a, b, c = map(float, cold_ab.fresh_process(checkout, SNIPPET)[:3])
    finally:
        os.environ.clear()
        os.environ.update(old)
    return a, b, c, b + c


def rotate(sides, rounds):
    """{name: [cold(*sides[name]) per round]}, the order rotating round by round; prints
    each round and the medians of the parts."""
    names = list(sides)
    got = {n: [] for n in names}
    for r in range(rounds):
        for n in names[r % len(names):] + names[:r % len(names)]:
            got[n].append(cold(*sides[n]))
        print(f"round {r}: " + "; ".join(
            f"{n} " + " / ".join(f"{x:.2f}" for x in got[n][-1]) for n in names), flush=True)
    for k, part in enumerate(PARTS):
        print(f"{part:>15}: " + ", ".join(
            f"{n} {statistics.median(x[k] for x in got[n]):.2f} s" for n in names))
    return got


def main():
    this, filed = Path.cwd(), Path(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 6
    sides = {"split": (this, {"COLLIDE_COMPILE_PROCESSES": ""}),
             "one process": (this, {"COLLIDE_COMPILE_PROCESSES": "1"}),
             "filed": (filed, {})}
    got = rotate(sides, rounds)
    for k, part in ((1, "initial_state"), (3, "state + step")):
        ratios = [a[k] / b[k] for a, b in zip(got["split"], got["one process"])]
        q = statistics.quantiles(ratios, n=4) if rounds > 1 else [ratios[0]] * 3
        print(f"split / one process, {part}: median {statistics.median(ratios):.3f} "
              f"(q25 {q[0]:.3f}, q75 {q[2]:.3f})")
    for n in ("split", "one process"):
        scaled = [6.1 * a[3] / b[2] for a, b in zip(got[n], got["filed"])]
        print(f"{n}, state + step on the issue's scale (6.1 s = filed's first step): "
              f"median {statistics.median(scaled):.2f} s (min {min(scaled):.2f}, "
              f"max {max(scaled):.2f})")
    print(f"{rounds} rounds; load {os.getloadavg()[0]:.2f}; cores {os.cpu_count()}")


if __name__ == "__main__":
    main()
