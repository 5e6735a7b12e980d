"""
Scale your experiment
=====================

A field system, steel spheres of radius 5 cm on a 10 m chute, is to be studied in the lab at
one tenth of its size, α = 0.1. Gravity cannot be scaled, so the paper's similarity transform
(Table II) fixes everything else: times run √α faster, the elastic constant
Y/(ρ(1−ν²)) must shrink by α (eq. 15), the dissipative constant A by √α (eq. 14), and μ stays.
This tutorial computes those targets, ranks real materials as the lab analogue, and shows
what the choice does to the coefficient of restitution.
"""

# %%
# The field system and its faithful scaling
# -----------------------------------------
# :func:`collide.scale` transforms any dataclass whose fields declare their dimension: a
# quantity of dimension L^a T^b M^c is multiplied by α^(a + b/2 + 3c).
# Steel's A is not known (collide does not invent one), so we assume a measured value
# here, A = 1e-6 s, to show what the lab material's A must then be.
import matplotlib.pyplot as plt
import numpy as np

import collide
from collide.scaling import scale_factor

alpha = 0.1
steel = collide.material("steel").replace(A=1e-6)
field = collide.System(material=steel, radius=0.05, length=10.0, time=100.0,
                       impact_speed=1.0, mu=0.3)
lab = collide.scale(field, alpha)

print(f"radius      {field.radius:8.3g} m   -> {lab.radius:8.3g} m")
print(f"time        {field.time:8.3g} s   -> {lab.time:8.3g} s   "
      f"(x {scale_factor((0, 1, 0), alpha):.4f} = sqrt(alpha))")
print(f"impact      {field.impact_speed:8.3g} m/s -> {lab.impact_speed:8.3g} m/s")
print(f"Y/(rho(1-nu^2)) {steel.elastic_constant:.3e} -> {lab.material.elastic_constant:.3e} "
      "m^2/s^2 (x alpha, eq. 15)")
print(f"A           {steel.A:.3e} s -> {lab.material.A:.3e} s (x sqrt(alpha), eq. 14)")
print(f"mu          {field.mu} -> {lab.mu} (eq. 18)")

# %%
# Which real material?
# --------------------
# :func:`collide.find_analogue` ranks the shipped materials by how far their elastic
# constant is from the required one, and says what the mismatch does to the damping
# parameter b (b ∝ A E^{2/5} through eq. 8) when A is as required.
analogues = collide.find_analogue(steel, alpha)
for a in analogues[:5]:
    print(f"{a.name:<14} {a.elastic_constant:.3e} m^2/s^2  mismatch {a.relative_mismatch:+7.1%}"
          f"  b {a.b_relative_change:+6.2%}   required A = {a.required_A:.2e} s")

# %%
# The paper picks plexiglass (+4 %); nylon 6,6 from collide's table is closer still. Neither
# material's A is in the table: the lab material must be *measured* (see the tutorial
# "Calibrate A from a measurement") and should come out near the required √α A.
#
# What the choice does to the collisions
# --------------------------------------
# The coefficient of restitution against impact speed, with the lab speeds scaled by √α so
# that the same collision is compared. Faithful scaling reproduces the field curve exactly;
# keeping steel at the lab size ("naive" scaling) does not: b changes as α^(-9/10).
speeds = np.geomspace(0.01, 10.0, 60)
e_field = collide.restitution_for(speeds, steel, field.radius)
e_lab = collide.restitution_for(np.sqrt(alpha) * speeds, lab.material, lab.radius)
naive = collide.naive_scale(field, alpha)
e_naive = collide.restitution_for(np.sqrt(alpha) * speeds, naive.material, naive.radius)
best = analogues[0]
e_best = collide.restitution_for(np.sqrt(alpha) * speeds, best.material, lab.radius,
                                 A=best.required_A)

fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
ax.semilogx(speeds, e_field, "k-", lw=3, alpha=0.4, label="field: steel, R = 5 cm")
ax.semilogx(speeds, e_lab, "C0--", label=f"lab, faithful (α = {alpha})")
ax.semilogx(speeds, e_best, "C2:", lw=2, label=f"lab, {best.name} with A = √α A")
ax.semilogx(speeds, e_naive, "C3-.", label="lab, steel (naive)")
ax.set_xlabel("field impact speed g [m/s] (lab: √α g)")
ax.set_ylabel("coefficient of restitution e")
ax.legend()
print("max |e_lab - e_field| =", float(np.max(np.abs(e_lab - e_field))))
print("max |e_naive - e_field| =", float(np.max(np.abs(e_naive - e_field))))
