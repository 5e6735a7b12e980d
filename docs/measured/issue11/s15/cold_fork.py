"""Cold start of the default scene: the fork-split compile against the spawned one.

Run from the repository root::

    python docs/measured/issue11/s15/cold_fork.py PREVIOUS_CHECKOUT FILED_CHECKOUT ROUNDS

PREVIOUS_CHECKOUT is a checkout of b3d2241 (session 14: the second process a fresh
interpreter), FILED_CHECKOUT one of 01f1219 (the kernel issue 11 was filed against; its
"6.1 s" was that checkout's first ``advance`` step). Each round runs, in fresh processes
with empty numba caches and in a rotating order: this checkout as it is, this checkout
with ``COLLIDE_COMPILE_PROCESSES=1`` (one process), PREVIOUS_CHECKOUT and FILED_CHECKOUT.
Each times the import of collide.dem with the default scene built, ``initial_state`` and
one ``advance`` step. Prints medians, the medians of the rounds' ratios, and the figures
on the issue's scale: 6.1 s x (state + step) / (filed: first step), round by round.
"""
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s14"))
from cold_split import rotate  # noqa: E402


def main():
    this, previous, filed = Path.cwd(), Path(sys.argv[1]), Path(sys.argv[2])
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 6
    sides = {"fork": (this, {"COLLIDE_COMPILE_PROCESSES": ""}),
             "one process": (this, {"COLLIDE_COMPILE_PROCESSES": "1"}),
             "spawn (b3d2241)": (previous, {"COLLIDE_COMPILE_PROCESSES": ""}),
             "filed": (filed, {})}
    names, got = list(sides), rotate(sides, rounds)
    for other in ("spawn (b3d2241)", "one process"):
        ratios = [a[3] / b[3] for a, b in zip(got["fork"], got[other])]
        q = statistics.quantiles(ratios, n=4) if rounds > 1 else [ratios[0]] * 3
        print(f"fork / {other}, state + step: median {statistics.median(ratios):.3f} "
              f"(q25 {q[0]:.3f}, q75 {q[2]:.3f})")
    for n in names[:3]:
        scaled = [6.1 * a[3] / b[2] for a, b in zip(got[n], got["filed"])]
        print(f"{n}, state + step on the issue's scale (6.1 s = filed's first step): "
              f"median {statistics.median(scaled):.2f} s (min {min(scaled):.2f}, "
              f"max {max(scaled):.2f})")
    print(f"{rounds} rounds; load {os.getloadavg()[0]:.2f}; cores {os.cpu_count()}")


if __name__ == "__main__":
    main()
