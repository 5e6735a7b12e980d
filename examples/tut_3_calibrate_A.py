"""
Calibrate A from a measurement
==============================

The similarity recipe needs two material constants: the elastic constant Y/(ρ(1−ν²)), which
tables give, and the dissipative constant A of eq. (3), which no table gives: it is measured
through the coefficient of restitution. :func:`collide.calibrate.fit_restitution` fits A to
measured e(v) with standard errors, a 95 % profile-likelihood interval and an honest misfit
report. Here: a real, published data set shipped with collide, a croquet ball dropped on a
clamped wooden mallet face (Gugan 2000; ten points, 0.5–6 m/s).
"""

# %%
# The data
# --------
# :func:`collide.calibrate.example_data` gives the path of a shipped CSV (its source is in
# its ``#`` header); :func:`collide.calibrate.read_csv` returns speeds [m/s], e and the
# uncertainty of e (None: the experimenter gave none).
import matplotlib.pyplot as plt

import collide
from collide import calibrate

path = calibrate.example_data("gugan_croquet_wood")
print("".join(line for line in path.read_text().splitlines(keepends=True)
              if line.startswith("#")))
speeds, e, sigma = calibrate.read_csv(path)
print(f"{speeds.size} points, {speeds.min():g}-{speeds.max():g} m/s, sigma = {sigma}")

# %%
# The fit
# -------
# The ball: M = 454 g, R = 46 mm, so ρ = 1.11 g/cm³; its Young modulus is not given, we assume
# a hard plastic, Y = 3 GPa, ν = 0.35 (the fitted A scales with that choice: b, and so e,
# depends on A (Y/(ρ(1−ν²)))^{2/5}). A drop on a clamped face is a sphere on a wall
# (``wall=True``: R_eff = R, m_eff = m). Without σ the fit estimates one σ from the residuals
# and says so.
ball = collide.Material("croquet ball (assumed Y, nu)", Y=3e9, nu=0.35, rho=1110.0,
                        source="Gugan (2000): M = 454 g, R = 46 mm; Y and nu assumed")
fit = calibrate.fit_restitution(speeds, e, sigma, material_1=ball, radius_1=0.046, wall=True)
lo, hi = fit.interval["A"]
print(f"A = {fit.estimate['A']:.3e} s ± {fit.stderr['A']:.1e} s, "
      f"95 % interval [{lo:.3e}, {hi:.3e}] s")
print(f"chi2/dof = {fit.chi2_dof:.3g} (sigma estimated: {fit.sigma_estimated}), "
      f"rms residual = {fit.rms:.4f}, misfit: {fit.misfit}")
print(f"b over the data: {fit.b_range[0]:.3g} .. {fit.b_range[1]:.3g}")

# %%
# The misfit, and the labelled extension
# --------------------------------------
# The residuals are not noise: they run in one sign at low speeds and the other at high
# speeds. The data extrapolate to e(v → 0) well below 1, a velocity-independent loss (vibration of
# the mallet, plasticity) that the viscoelastic law does not have (its e → 1 as v → 0). The
# fit says so (``misfit``, the trend test). An explicitly labelled empirical extension,
# e = e₀·e_visco(v), fits a constant factor as well; it is never applied silently.
fit_e0 = calibrate.fit_restitution(speeds, e, sigma, material_1=ball, radius_1=0.046,
                                   wall=True, fit=("A", "e0"))
print(f"with e0: A = {fit_e0.estimate['A']:.3e} s, e0 = {fit_e0.estimate['e0']:.4f}, "
      f"rms = {fit_e0.rms:.4f}, misfit: {fit_e0.misfit}")

fig, (ax, axr) = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True, layout="constrained",
                              gridspec_kw={"height_ratios": [3, 1.3]})
for f, colour, label in ((fit, "C0", "viscoelastic"), (fit_e0, "C2", "e₀ · viscoelastic")):
    c = f.curve
    ax.fill_between(c["speed"], c["low"], c["high"], color=colour, alpha=0.25)
    ax.plot(c["speed"], c["e"], color=colour, label=f"{label}, rms {f.rms:.4f}")
    axr.plot(f.speeds, f.residuals, "o", color=colour, ms=4)
ax.plot(speeds, e, "ko", label="Gugan (2000)")
ax.set_ylabel("e")
ax.legend()
axr.axhline(0, color="k", lw=0.5)
axr.set_xlabel("impact speed [m/s]")
axr.set_ylabel("residual")

# %%
# From the fitted A to a lab analogue: with A known, :func:`collide.scale` gives the A a
# scaled experiment needs (A' = √α A, eq. 14), e.g. for α = 0.1:
calibrated = ball.replace(A=fit.estimate["A"])
print(f"alpha = 0.1 needs A' = {collide.scale(calibrated, 0.1).A:.3e} s")
