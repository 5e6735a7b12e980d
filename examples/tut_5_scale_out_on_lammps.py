"""
Scale out on LAMMPS
===================

collide's DEM is compact and fast on one core; for millions of spheres, MPI, or walls and
fixes it does not have, the same scene runs in LAMMPS. :func:`collide.export.lammps` writes a
deck with the same force law (``pair_style granular``: ``hertz/material``,
``damping viscoelastic``, ``limit_damping``, ``tangential linear_nohistory``),
:func:`collide.export.run_lammps` runs it, and :func:`collide.export.lammps_frames` reads the
dump back into the frames collide's observables take. Here a small chute runs in both and
their density profiles are compared. The command-line equivalent::

    collide export lammps --scene chute --alpha 0.0625 --out runs/lammps_a1_16
    collide lammps-run runs/lammps_a1_16
    collide lammps-run runs/lammps_a1_16 --no-run --profile
"""

# %%
# Export the scene
# ----------------
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import collide
from collide.dem import run, suggest_timestep
from collide.export import (
    density_profile_of,
    find_lmp,
    lammps,
    lammps_frames,
    profile_noise,
    run_lammps,
)

T, T_AVG = 3.0, 1.0
scene = collide.chute_scene(n_particles=100, length=1.0, duration=T, output_interval=0.05)
scene = scene.replace(dt=suggest_timestep(scene, 24))
work = Path(tempfile.mkdtemp(prefix="collide-lammps-"))
export = lammps(scene, work / "lammps")
print(f"wrote {export.deck.name} with {export.n_classes} size classes (atom types)")
print("\n".join(ln for ln in export.deck.read_text().splitlines()
                if ln.startswith(("pair_style", "fix", "timestep", "run"))))

# %%
# Run it, and the same scene in collide
# -------------------------------------
# Debian's ``lammps`` package provides ``lmp``; without it this tutorial says so and skips
# the LAMMPS part.
have_lmp = find_lmp() is not None
if not have_lmp:
    print("LAMMPS (lmp) is not installed (apt-get install lammps): skipping the LAMMPS run")
else:
    lrun = run_lammps(work / "lammps", timeout=600)
    print(f"LAMMPS: {lrun.steps} steps in {lrun.loop_time:.2f} s of loop time")
ours = run(scene, T, work / "collide", progress=False)
print(f"collide: {ours.state.step} steps in {ours.wall_time:.2f} s")

# %%
# Read back and compare
# ---------------------
# Both runs start from the same positions but the flow is chaotic: they agree as
# statistics, not trajectories. The noise band is the spread between time windows of the
# LAMMPS run (:func:`collide.export.profile_noise`).
height, bw = 2.0, 0.01  # [m]: above the highest sphere
p_c = density_profile_of(ours.frames, t_min=T_AVG, bin_width=bw, height=height)
fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
if have_lmp:
    frames_l = lammps_frames(work / "lammps")
    p_l = density_profile_of(frames_l, t_min=T_AVG, bin_width=bw, height=height)
    z, mean, noise = profile_noise(frames_l, t_min=T_AVG, windows=4, bin_width=bw,
                                   height=height)
    rms = float(np.sqrt(np.mean((p_l.solid_fraction - p_c.solid_fraction) ** 2)))
    print(f"RMS difference of the solid fraction: {rms:.4f} "
          f"(median noise of one profile {np.median(noise[mean > 0.05]):.4f})")
    ax.fill_betweenx(z, mean - 2 * noise, mean + 2 * noise, color="C1", alpha=0.3,
                     label="LAMMPS ± 2σ (time windows)")
    ax.plot(p_l.solid_fraction, p_l.height, "C1-", label="LAMMPS")
ax.plot(p_c.solid_fraction, p_c.height, "k--", label="collide DEM")
ax.set_xlabel("solid fraction φ")
ax.set_ylabel("height above the base [m]")
ax.set_title(f"100-sphere chute, profile over {T_AVG:g}–{T:g} s")
ax.legend()

# %%
# The export and both runs were written to a temporary folder:
import shutil

shutil.rmtree(work)
