"""
Run the chute
=============

The paper's 2D chute flow at a size that runs in seconds: spheres of mean diameter 10 cm on a
rough, periodic plane inclined at 15°. We run it with a progress bar into a results folder,
interrupt and resume it, measure the density profile, and compare a faithfully scaled copy
(α = 1/4: every input scaled by Table II) with a naively scaled one (lengths only, the same
material). The full-size figure (1000 spheres, 10 m, 50 s) is ``collide reproduce``.
"""

# %%
# A small chute
# -------------
# :func:`collide.dem.chute_scene` builds the paper's original system; here 100 spheres on a
# 1 m period (the ``--quick`` size of ``collide reproduce``). The time step is fixed before
# scaling so that the faithfully scaled scene carries dt·√α.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import collide
from collide.dem import folder_profiles, run, suggest_timestep

T, T_AVG = 2.0, 1.0  # run 2 s; average the profile over [1 s, 2 s]
scene = collide.chute_scene(n_particles=100, length=1.0, duration=T, output_interval=0.05,
                            checkpoint_interval=1.0)
scene = scene.replace(dt=suggest_timestep(scene, 24))
print(f"{scene.n} spheres, {scene.n_base} base spheres, dt = {scene.dt:.3e} s")

# %%
# Run, interrupt, resume
# ----------------------
# :func:`collide.dem.run` writes a results folder (scene, code version, checkpoints, series,
# frames) and shows a tqdm progress bar on stderr. A run killed at any moment resumes from
# its last checkpoint; here we stop after 1 s and call again with the full duration, which
# continues the same run.
work = Path(tempfile.mkdtemp(prefix="collide-chute-"))
first = run(scene, 1.0, work / "original", progress=True)
print(f"stopped at t = {first.state.time:g} s after {first.state.step} steps")
resumed = run(scene, T, work / "original", progress=True)
print(f"resumed from t = {resumed.resumed_from:g} s, now at t = {resumed.state.time:g} s, "
      f"{resumed.particle_steps_per_second:.3g} particle-steps/s")

# %%
# The resumed run is bit for bit the run that was never interrupted:
straight = run(scene, T, work / "straight", progress=False)
print("positions identical:", np.array_equal(straight.state.positions, resumed.state.positions))

# %%
# Correct against naive scaling
# -----------------------------
# :func:`collide.scale` scales every field of the scene by its dimension (lengths α, times
# √α, the elastic constant α, A √α, γ_t α^{5/2}); :func:`collide.naive_scale` scales the
# lengths only and keeps the material, so b changes as α^{-9/10}.
alpha = 0.25
correct = collide.scale(scene, alpha)
naive = collide.naive_scale(scene, alpha)
naive = naive.replace(dt=suggest_timestep(naive, 24))
runs = {"original": (work / "original", 1.0),
        f"correct, α = {alpha}": (run(correct, correct.duration, work / "correct",
                                      progress=False).folder, alpha),
        f"naive, α = {alpha}": (run(naive, naive.duration, work / "naive",
                                    progress=False).folder, alpha)}

# %%
# The density profile (solid fraction against height above the base) averaged over the
# second half of the run; a scaled system is compared at heights / α and times · √α. Two
# seconds are the start of the flow (the spheres have settled from their lattice and are
# still accelerating), not its steady state: the paper's comparison, ``collide reproduce``,
# averages 25–50 s of 1000 spheres. The correctly scaled run repeats the original exactly
# (α = 1/4 multiplies every input by a power of two); the naive one already differs.
fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
profiles = {}
for (label, (folder, a)), style in zip(runs.items(), ["k-", "C0--", "C3-."]):
    p = folder_profiles(folder, T_AVG * np.sqrt(a), T * np.sqrt(a),
                        bin_width=0.01 * a, height=2.0 * a)
    profiles[label] = p
    ax.plot(p.solid_fraction, p.height / a, style, lw=2 if label == "original" else 1.5,
            label=label)
ax.set_xlabel("solid fraction φ")
ax.set_ylabel("height above the base / α [m]")
ax.legend()
ref = profiles["original"].solid_fraction
for label, p in profiles.items():
    print(f"{label:18s} RMS Δφ vs original = {np.sqrt(np.mean((p.solid_fraction - ref)**2)):.4f}")

# %%
# The results folders were temporary; a real study keeps them (they are what a later call
# resumes from and what ``folder_profiles`` reads).
import shutil

shutil.rmtree(work)
