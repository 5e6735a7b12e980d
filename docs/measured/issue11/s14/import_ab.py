"""The import of collide, this checkout against another, in fresh processes (alternating).

Run from the repository root: ``python docs/measured/issue11/s14/import_ab.py OTHER ROUNDS``.
Times three things a user does first, each in its own fresh process: ``import collide.dem``
with the default chute scene built; ``import collide`` and ``collide.restitution(0.1)``;
``import collide`` then ``import jax``. Prints the medians and the medians of the ratios.
"""
import os
import statistics
import subprocess
import sys
from pathlib import Path

CASES = {
    "collide.dem + scene": "import collide.dem; collide.dem.chute_scene()",
    "collide + restitution": "import collide; collide.restitution(0.1)",
    "collide + jax": "import collide, jax",
}
TIMED = ("import time; t = time.perf_counter(); {}; "
         "print(time.perf_counter() - t, collide.__file__)")


def once(checkout, code):
    out = subprocess.run([sys.executable, "-P", "-c", TIMED.format(code)], check=True, text=True,
                         capture_output=True,
                         env=dict(os.environ, PYTHONPATH=str(checkout))).stdout.split()
    assert Path(out[-1]).resolve().is_relative_to(Path(checkout).resolve()), out
    return float(out[0])


def main():
    this, other = Path.cwd(), Path(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 6
    for name, code in CASES.items():
        a, b = [], []
        for r in range(rounds):
            for store, where in ([(a, this), (b, other)] if r % 2 == 0
                                 else [(b, other), (a, this)]):
                store.append(once(where, code))
        ratios = [x / y for x, y in zip(a, b)]
        print(f"{name:>22}: this {statistics.median(a):.2f} s, other "
              f"{statistics.median(b):.2f} s, this/other {statistics.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f})", flush=True)
    print(f"{rounds} rounds each; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
