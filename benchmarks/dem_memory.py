"""Memory of a large DEM run: a million-sphere chute with checkpoints and frames.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_memory.py [--copies 1000] [--outputs 4]
        [--frame-every 2] [--out DIR] [--json out.json]

The settled 1000-sphere chute of ``dem_throughput.py`` tiled ``--copies`` times along
the flow (N = 1000 copies) runs ``--outputs`` outputs of 25 steps into a results
folder (``collide.dem.run``: a checkpoint at every second output, a frame at every
``--frame-every``-th). Printed: the peak resident memory of the process (``ru_maxrss``)
at each stage, the folder's size, and bytes per sphere of the state, a checkpoint and a
frame. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from dem_throughput import settled_base, tiled  # noqa: E402


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--copies", type=int, default=1000)
    p.add_argument("--outputs", type=int, default=4)
    p.add_argument("--frame-every", type=int, default=2)
    p.add_argument("--out", default=None, help="results folder (default: a temporary one)")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    from collide.dem import run

    res = {"peak_mb": {}}
    base, dt = settled_base(0.5)
    scene = tiled(base, args.copies)
    steps = 25
    scene = scene.replace(dt=dt, output_interval=steps * dt, checkpoint_interval=2 * steps * dt)
    res["n"], res["dt"] = scene.n, dt
    res["peak_mb"]["scene"] = peak_mb()
    work = Path(args.out) if args.out else Path(tempfile.mkdtemp())
    folder = work / "large"
    t0 = time.perf_counter()
    r = run(scene, args.outputs * steps * dt, out=folder, progress=False,
            frame_every=args.frame_every)
    res["run_wall_s"] = time.perf_counter() - t0
    res["peak_mb"]["run"] = peak_mb()
    files = {f.name: f.stat().st_size for f in folder.rglob("*") if f.is_file()}
    res["folder_mb"] = sum(files.values()) / 1e6
    res["bytes_per_sphere"] = {
        "state": sum(v.nbytes for v in r.state.as_dict().values() if hasattr(v, "nbytes"))
        / scene.n,
        "checkpoint_file": max(v for k, v in files.items() if k.startswith("checkpoint"))
        / scene.n,
        "frames_files": sum(v for k, v in files.items() if k.startswith("frames")) / scene.n}
    res["frames_kept"] = int(r.frames.times.size)
    print(json.dumps(res, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    if not args.out:
        shutil.rmtree(work, ignore_errors=True)
    return res


if __name__ == "__main__":
    main()
