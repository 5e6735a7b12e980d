"""
Restitution curves in your code
===============================

The coefficient of restitution of two viscoelastic spheres depends on one number,
b = (3/2)(5/4)^{3/5} A (κ/m_eff)^{2/5} g^{1/5} (eq. 6). collide gives e(b) and e(v) from
NumPy, the same curve inside JAX (jit, grad) and numba kernels, and as the parameters of a
LAMMPS run. This tutorial shows each and checks that they agree.
"""

# %%
# e(b) and e(v) from NumPy
# ------------------------
# :func:`collide.restitution` evaluates the shipped approximant (max error 1e-12 on
# b ∈ [0, 1e3], large-b asymptotics beyond); ``method="ode"`` solves eq. (6) with diffrax
# instead. Two end criteria: the force vanishes (``"force"``, the default, what a DEM whose
# force is never attractive does) or the overlap returns to zero (``"geometric"``).
import matplotlib.pyplot as plt
import numpy as np

import collide

b = np.geomspace(1e-3, 1e2, 200)
e_force = collide.restitution(b)
e_geom = collide.restitution(b, end="geometric")

# e against impact speed [m/s] for the paper's chute material, spheres of radius 5 cm
chute = collide.material("chute")
speeds = np.geomspace(0.01, 10, 100)
e_v = collide.restitution_for(speeds, chute, 0.05)
print("e at 0.01, 0.1, 1, 10 m/s:", collide.restitution_for([0.01, 0.1, 1, 10], chute, 0.05))
print("b at 1 m/s:", collide.damping_parameter(1.0, chute, 0.05))

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.8, 3.6), layout="constrained")
ax1.semilogx(b, e_force, label='end="force"')
ax1.semilogx(b, e_geom, "--", label='end="geometric"')
ax1.set_xlabel("b")
ax1.set_ylabel("e")
ax1.legend()
ax2.semilogx(speeds, e_v, "C2")
ax2.set_xlabel("impact speed [m/s]")
ax2.set_ylabel("e (chute material, R = 5 cm)")

# %%
# Inside JAX: jit, vmap and grad
# ------------------------------
# Given a JAX array or tracer, :func:`collide.restitution` evaluates the same shipped table in
# ``jax.numpy``, so it can be jitted, vmapped and differentiated inside your own model; the SI
# functions differentiate in the impact speed, the radii and A.
import jax
import jax.numpy as jnp

e_jit = jax.jit(jax.vmap(collide.restitution))
de_db = jax.jit(jax.vmap(jax.grad(collide.restitution)))
print("max |e under jit - e from NumPy|:",
      float(jnp.max(jnp.abs(e_jit(jnp.asarray(b)) - e_force))))
h = 1e-6
fd = (collide.restitution(b + h) - collide.restitution(b - h)) / (2 * h)
print("max relative |de/db - finite difference|:",
      float(np.max(np.abs(de_db(jnp.asarray(b)) - fd) / np.abs(fd))))
print("jax.grad(collide.restitution)(0.1) =", float(jax.grad(collide.restitution)(0.1)))
de_dv = jax.grad(lambda s: collide.restitution_for(s, chute, 0.05))(1.0)
de_dA = jax.grad(lambda a: collide.restitution_for(1.0, chute, 0.05, A=a))(chute.A)
print(f"at 1 m/s: de/dv = {float(de_dv):.5f} s/m, de/dA = {float(de_dA):.4g} 1/s")

# %%
# Inside a numba kernel
# ---------------------
# The contact laws are generated from :mod:`collide.symbolic` as plain arithmetic
# (:mod:`collide.contact`), so ``numba.njit`` compiles them as they are. The approximant is a
# table of polynomial coefficients (:func:`collide.fast.table`): log e is a polynomial of
# degree 12 in a local variable on each of 32 intervals of u = w(b)/w(B),
# w(b) = √b/(√b + c), so a few lines give e(b) in compiled code too (here for b ≤ B = 1000),
# e.g. to assign restitution per contact in your own DEM.
import numba

from collide import contact, fast

piece = fast.table()["pieces"]["e_force"]
M, c, W = piece["M"], piece["c"], piece["W"]
damping_b = numba.njit(contact.damping_b)
hertz_kappa = numba.njit(contact.hertz_kappa)
coef_np = np.ascontiguousarray(np.array(piece["coef"]))


@numba.njit(cache=False)
def restitution_of_pairs(r1, r2, v, Y, nu, rho, A):
    """e of each pair (radii r1, r2 [m], impact speed v [m/s]) of one material."""
    out = np.empty(r1.size)
    for i in range(r1.size):
        m1 = 4.0 / 3.0 * np.pi * rho * r1[i] ** 3
        m2 = 4.0 / 3.0 * np.pi * rho * r2[i] ** 3
        kappa = hertz_kappa(Y, nu, Y, nu, r1[i] * r2[i] / (r1[i] + r2[i]))
        bb = damping_b(A, kappa, m1 * m2 / (m1 + m2), v[i])
        s = np.sqrt(bb)
        u = s / (s + c) * (M / W)
        k = min(int(u), M - 1)
        t = 2.0 * (u - k) - 1.0
        acc = 0.0
        for p in range(coef_np.shape[1] - 1, -1, -1):  # Horner
            acc = acc * t + coef_np[k, p]
        out[i] = np.exp(acc)
    return out


rng = np.random.default_rng(1)
r1, r2 = rng.uniform(0.04, 0.06, 300), rng.uniform(0.04, 0.06, 300)
v = rng.uniform(0.01, 5.0, 300)
e_numba = restitution_of_pairs(r1, r2, v, chute.Y, chute.nu, chute.rho, chute.A)
# collide's own evaluation, one pair at a time (restitution_for takes arrays of speeds)
e_ref = np.array([collide.restitution_for(vi, chute, a, chute, bb)
                  for vi, a, bb in zip(v, r1, r2)])
print("max |e_numba - collide.restitution_for|:", float(np.max(np.abs(e_numba - e_ref))))

# %%
# As LAMMPS parameters, and why the size classes exist
# ----------------------------------------------------
# LAMMPS's ``pair_style granular`` with ``hertz/material`` and ``damping viscoelastic``
# multiplies the damping by m_eff: its coefficient η_n0 is per pair of atom *types*, and
# collide's A corresponds to η_n0 = A·Y/(1−ν²)/m_eff. A polydisperse packing has a different
# m_eff for every pair, so ``collide export`` bins the spheres into size classes (atom types)
# so that the effective A of every pair is within a bound (default 1 %) of the true one.
from collide.export import size_classes

scene = collide.chute_scene()  # 1000 spheres, diameters 10 cm ± 20 %
tolerances = [0.1, 0.03, 0.01, 0.003]
classes = [size_classes(scene.masses, tolerance=tol) for tol in tolerances]
for tol, cl in zip(tolerances, classes):
    print(f"bound {tol:6.1%}: {cl.n_classes:3d} size classes, worst pair error "
          f"{cl.max_error:.2%}")

# %%
# ``collide export lammps --scene chute`` (or :func:`collide.export.lammps`) writes the
# deck; its ``pair_coeff`` lines carry η_n0 per type pair:
import tempfile
from pathlib import Path

from collide.export import lammps

with tempfile.TemporaryDirectory() as tmp:
    exp = lammps(collide.chute_scene(n_particles=50), Path(tmp) / "deck", duration=0.1)
    deck = exp.deck.read_text().splitlines()
print(f"{exp.n_classes} size classes for 50 spheres")
for line in [ln for ln in deck if ln.startswith(("pair_style", "pair_coeff"))][:4]:
    print(line)

fig, ax = plt.subplots(figsize=(6.4, 3.4), layout="constrained")
ax.semilogx([cl.max_error for cl in classes], [cl.n_classes for cl in classes], "o-")
ax.set_xlabel("worst error of the effective A over all pairs")
ax.set_ylabel("size classes (atom types)")
ax.set_title("1000-sphere chute, diameters ±20 %")
