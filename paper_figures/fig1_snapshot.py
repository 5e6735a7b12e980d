"""Fig. 1 of the paper: a snapshot of the steady flow down the inclined plane.

The last frame of the original run of Fig. 2 (``_chute.py``; run here if Fig. 2 has not
run it yet, resumed or just read back otherwise): the spheres' central cross-sections
drawn to scale, coloured by speed, the fixed base spheres in grey; x along the plane
(periodic), y perpendicular to it. Writes ``fig1_snapshot.{png,pdf,json}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _chute  # noqa: E402
import _common  # noqa: E402


def main(out_dir=None, quick=False, full=False, progress=True) -> dict:
    """Draw the snapshot; returns the frame's time, positions, radii and speeds."""
    from matplotlib.collections import EllipseCollection

    from collide.dem import load_frames

    out = _common.out_dir(out_dir)
    size = _chute.size_of(quick, full)
    case = _chute.cases(size)[0]
    r = _chute.run_case(case, size, out, progress=progress)
    scene, folder = r["scene"], r["folder"]
    frames = load_frames(folder)
    k = frames.times.size - 1
    t = float(frames.times[k])
    pos, vel = frames.positions[k], frames.velocities[k]
    speed = np.hypot(vel[:, 0], vel[:, 1])
    radii = scene.radii

    plt = _common.pyplot()
    L = scene.length
    top = float(np.max(pos[:, 1] + radii)) + 0.05 * L / 10
    bottom = float(np.min(scene.base_positions[:, 1] - scene.base_radii))
    width = 13.0
    height = min(7.0, max(1.6, width * (top - bottom) / L + 0.9))
    fig, ax = plt.subplots(figsize=(width, height))
    ax.grid(False)
    # periodic images at the ends so that discs cut by the boundary are drawn whole
    xs, ys, rs, cs = [], [], [], []
    for shift in (-L, 0.0, L):
        xs.append(pos[:, 0] + shift), ys.append(pos[:, 1]), rs.append(radii), cs.append(speed)
    xs, ys, rs, cs = map(np.concatenate, (xs, ys, rs, cs))
    coll = EllipseCollection(2 * rs, 2 * rs, np.zeros_like(rs), units="xy",
                             offsets=np.column_stack([xs, ys]), offset_transform=ax.transData,
                             cmap="viridis", edgecolors="k", linewidths=0.15)
    coll.set_array(cs)
    ax.add_collection(coll)
    bx, by, br = scene.base_positions[:, 0], scene.base_positions[:, 1], scene.base_radii
    base = EllipseCollection(2 * br, 2 * br, np.zeros_like(br), units="xy",
                             offsets=np.column_stack([bx, by]), offset_transform=ax.transData,
                             facecolors="0.6", edgecolors="k", linewidths=0.15)
    ax.add_collection(base)
    ax.set_xlim(0, L)
    ax.set_ylim(bottom, top)
    ax.set_aspect("equal")
    ax.set_xlabel("x along the plane [m] (periodic)")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Fig. 1: snapshot of the steady flow, t = {t:.1f} s, {scene.n} spheres, "
                 f"slope {scene.slope_deg:g}°, period {L:g} m ({size} size)", fontsize=9)
    cb = fig.colorbar(coll, ax=ax, fraction=0.02, pad=0.01)
    cb.set_label("speed [m/s]")
    _common.save_figure(fig, out, "fig1_snapshot" + ("" if size == "default" else f"_{size}"))
    data = {"time": t, "positions": pos, "velocities": vel, "radii": radii,
            "base_positions": scene.base_positions, "base_radii": scene.base_radii,
            "speed_mean": float(speed.mean()), "speed_max": float(speed.max())}
    _common.save_json(out, "fig1_snapshot" + ("" if size == "default" else f"_{size}"), data,
                      {"size": size, "run": str(folder), "case": case.key,
                       "n_particles": scene.n, "length": L, "slope_deg": scene.slope_deg})
    print(f"Fig. 1 ({size}): frame t = {t:.2f} s, mean speed {speed.mean():.3f} m/s")
    return data


def _extra(p):
    p.add_argument("--full", action="store_true", help="the paper's size (long runs)")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
