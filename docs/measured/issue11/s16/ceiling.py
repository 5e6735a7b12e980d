"""The two vCPUs' own ceiling for a 2-way split of the serial step (issue 11, session 16).

From the repository root::

    python docs/measured/issue11/s16/ceiling.py COPIES SECONDS REPEATS

Runs the serial kernel on the tiled settled chute (N = 1000 COPIES) alone, then in two
processes at once, each for SECONDS after its compile, with a start barrier (a file
both wait for), and prints each process's median rate per round. Two perfect halves of one
run on two threads can at best reach (the sum of the two concurrent rates) / (the rate
alone): that is the machine's ceiling for the 2-thread speed-up, whatever the kernel.
"""
import os
import subprocess
import sys
import time
from pathlib import Path

here = Path(__file__).resolve()
root = here.parents[4]


def worker(copies, seconds, gate):
    sys.path.insert(0, str(root / "benchmarks"))
    import numpy as np
    from dem_throughput import settled_base, tiled

    from collide.dem import advance, initial_state
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    base, dt = settled_base(0.5)
    s = tiled(base, copies)
    st = advance(s, initial_state(s), 10, dt)
    steps = max(1, int(2e7 / s.n))
    prm, f = S.params(s, dt), K.make_advance(*S._flags(s), 1)
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    f(k, prm, nbr, built, 2)
    Path(gate + f".{os.getpid()}").touch()
    while not Path(gate).exists():
        time.sleep(0.01)
    rates, t_end = [], time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        t0 = time.perf_counter()
        f(k, prm, nbr, built, steps)
        rates.append(s.n * steps / (time.perf_counter() - t0))
    print(f"{np.median(rates):.4g}", flush=True)


def run(copies, seconds, n):
    gate = f"/tmp/ceiling_gate_{os.getpid()}_{n}"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    ps = [subprocess.Popen([sys.executable, str(here), "worker", str(copies), str(seconds),
                            gate], stdout=subprocess.PIPE, text=True, env=env)
          for _ in range(n)]
    while sum(1 for p in Path("/tmp").glob(Path(gate).name + ".*")) < n:
        time.sleep(0.05)
    Path(gate).touch()
    out = [float(p.communicate()[0]) for p in ps]
    for p in Path("/tmp").glob(Path(gate).name + "*"):
        p.unlink()
    return out


if __name__ == "__main__":
    if sys.argv[1] == "worker":
        worker(int(sys.argv[2]), float(sys.argv[3]), sys.argv[4])
        sys.exit()
    copies, seconds = int(sys.argv[1]), float(sys.argv[2])
    for rep in range(int(sys.argv[3])):
        alone = run(copies, seconds, 1)[0]
        pair = run(copies, seconds, 2)
        print(f"N={1000 * copies}: alone {alone:.3g}; two at once {pair[0]:.3g} + {pair[1]:.3g} "
              f"sphere-steps per wall second; ceiling (sum / alone) {sum(pair) / alone:.3f}",
              flush=True)
