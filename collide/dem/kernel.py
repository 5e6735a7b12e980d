r"""The compiled DEM step: velocity Verlet with a predicted velocity, many steps per call.

Integrator
----------
Velocity Verlet, second order, extended to velocity-dependent forces by an
explicit second-order velocity predictor (Adams-Bashforth 2):

.. math::

    v_{1/2} = v_n + \tfrac{h}{2} a_n,\quad
    x_{n+1} = x_n + h v_{1/2},\quad
    \tilde v_{n+1} = v_n + h\,(\tfrac32 a_n - \tfrac12 a_{n-1}),\\
    a_{n+1} = F(x_{n+1}, \tilde v_{n+1}) / m,\quad
    v_{n+1} = v_{1/2} + \tfrac{h}{2} a_{n+1},

and the same for the spins with the torques. Without damping and friction
the forces depend on positions only and this is plain, symplectic velocity
Verlet. (LAMMPS's ``fix nve/sphere`` evaluates the damping at v_{1/2}.)

Contact onset. The damping force (3), (3/2) A kappa sqrt(xi) dxi/dt, rises as
sqrt(t - t_0) when a contact begins at t_0 between two steps; the kicks of
velocity Verlet are a midpoint rule for its impulse, whose error for a
square-root onset is ``h^(3/2) c zeta(-1/2, phi)`` (generalised Euler-Maclaurin,
Navot 1961; zeta is the Hurwitz zeta function and phi h the time from onset to
the first step in contact). On that first step the kernel subtracts this term,
``zeta(-1/2, phi) F_dis(xi = h dxi/dt)`` with F_dis from :mod:`collide.contact`,
phi = xi / (h dxi/dt). Both measures together make the restitution of a
two-body collision converge at second order for every onset phase (without
them: order 1.5, and an error of 4e-4 at 50 steps per collision; with them:
below 7e-5). tests/test_dem_collision.py measures the order from a log-log fit.

J. N. Lyness and B. W. Ninham, Math. Comp. 21, 162 (1967), doi:10.2307/2004157
(the Navot/Euler-Maclaurin expansion for algebraic end-point singularities).

Forces (one home: :mod:`collide.contact`, generated from :mod:`collide.symbolic`)
---------------------------------------------------------------------------------
For a pair with centres r_i, r_j, n = (r_j - r_i)/|r_j - r_i|, t = z x n and
compression xi = R_i + R_j - |r_j - r_i| > 0 (eq. 1):
``F_n = max(0, kappa xi^(3/2) + (3/2) A kappa sqrt(xi) dxi/dt)`` (eqs. 2-3, clipped so
that it is never attractive), and ``F_t = -sign(v_t) min(gamma_t |v_t|, mu F_n)`` with
``v_t = (v_i - v_j).t + omega_i a_i + omega_j a_j`` the relative tangential velocity of
the contact point, the middle of the overlap, at distances ``a_i = R_i - xi/2`` and
``a_j = R_j - xi/2`` from the centres. Sphere i receives ``-F_n n + F_t t`` and the
torque ``a_i F_t``; j the opposite force and the torque ``a_j F_t`` (a_i + a_j is the
distance of the centres, so angular momentum is conserved). The compiled step contains only
the terms the scene asks for: :func:`make_advance` returns a small compiled
closure over the three flags into which the step is inlined, so each
combination is compiled (and cached) separately with the other terms removed.

The kernel is a pure function of arrays (it updates the arrays it is given,
which :mod:`collide.dem.run` copies from an immutable state), so a JAX kernel
could stand beside it.
"""

from __future__ import annotations

from functools import lru_cache

import numba
import numpy as np

from .. import contact
from .neighbours import build_verlet
from .space import periodic_dx

__all__ = ["make_advance", "make_forces", "OK", "OVERLAP", "NOT_FINITE", "STATUS"]

OK, OVERLAP, NOT_FINITE = 0, 1, 2
STATUS = {OK: "ok", OVERLAP: "overlap", NOT_FINITE: "not finite"}


#: LLVM flags of the compiled step: "afn" lets it evaluate pow(x, 1/2) and pow(x, 3/2) of
#: the generated laws with sqrt (+45 % speed), "arcp" and "contract" allow reciprocals and
#: fused multiply-adds (+8 %). No reassociation; NaN and infinities keep their meaning,
#: so the failure checks still work. Results differ from strict IEEE evaluation at the
#: level of rounding only.
_FASTMATH = {"afn", "arcp", "contract"}


@numba.njit(inline="always", cache=True)
def hurwitz_zeta_m12(a):
    """Hurwitz zeta(-1/2, a) for 0 < a <= 1 (to ~1e-9): 8 terms and Euler-Maclaurin."""
    tot = 0.0
    x = a
    for _ in range(8):
        tot += np.sqrt(x)
        x += 1.0
    r = np.sqrt(x)
    return tot - x * r / 1.5 + 0.5 * r - 1.0 / (24.0 * r) + 1.0 / (1920.0 * x * x * r)


# The laws of collide.contact, compiled once and inlined into the kernel. numba's cache
# tracks this file only: after regenerating collide/_generated.py, delete
# collide/dem/__pycache__/*.nbi (or NUMBA_CACHE_DIR) so that the kernel recompiles.
_normal_force = numba.njit(contact.normal_force_clipped, inline="always", cache=True)
_tangential_force = numba.njit(contact.tangential_force, inline="always", cache=True)
_hertz_kappa = numba.njit(contact.hertz_kappa, inline="always", cache=True)
_effective_radius = numba.njit(contact.effective_radius, inline="always", cache=True)


@numba.njit(inline="always", cache=True)
def forces(pos, vel, spin, radii, n, length, Y, nu, A, mu, gamma_t, max_overlap,
           start, nbr, force, torque, dt, friction, rotation, damping):
    """Contact forces and torques (see :func:`make_forces`); inlined into each variant,
    where the flags are constants."""
    use_vel = damping or friction
    force[:, :] = 0.0
    torque[:] = 0.0
    status = OK
    worst = 0.0
    bad_i = -1
    bad_j = -1
    for i in range(n):
        xi_ = pos[i, 0]
        yi_ = pos[i, 1]
        ri = radii[i]
        fx = 0.0
        fy = 0.0
        ti = 0.0
        vxi = vyi = wi = dvx = dvy = ai = aj = 0.0
        if use_vel:
            vxi = vel[i, 0]
            vyi = vel[i, 1]
            wi = spin[i] if rotation else 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = periodic_dx(pos[j, 0] - xi_, length)
            dy = pos[j, 1] - yi_
            rs = ri + radii[j]
            r2 = dx * dx + dy * dy
            if r2 >= rs * rs:
                continue
            r = np.sqrt(r2)
            comp = rs - r
            nx = dx / r
            ny = dy / r
            rj = radii[j]
            if comp > worst * min(ri, rj):
                worst = comp / min(ri, rj)
                if worst > max_overlap:
                    status = OVERLAP
                    bad_i = i
                    bad_j = j
            kappa = _hertz_kappa(Y, nu, Y, nu, _effective_radius(ri, rj))
            if use_vel:
                dvx = vxi - vel[j, 0]
                dvy = vyi - vel[j, 1]
            if damping:
                xd = dvx * nx + dvy * ny
                fn = _normal_force(comp, xd, kappa, A)
                if xd > 0.0 and comp < (1.0 + 1e-6) * xd * dt:
                    # first step in contact (the contact began phi*dt ago)
                    xs = xd * dt
                    fd = _normal_force(xs, xd, kappa, A) - _normal_force(xs, 0.0, kappa, 0.0)
                    fn -= hurwitz_zeta_m12(min(comp / xs, 1.0)) * fd
                    if fn < 0.0:
                        fn = 0.0
            else:
                fn = _normal_force(comp, 0.0, kappa, 0.0)
            gx = -fn * nx
            gy = -fn * ny
            if friction:
                vt = -dvx * ny + dvy * nx
                if rotation:
                    # lever arms to the contact point, the middle of the overlap:
                    # they add up to the distance, so angular momentum is conserved
                    ai = ri - 0.5 * comp
                    aj = rj - 0.5 * comp
                    vt += wi * ai + spin[j] * aj
                ft = _tangential_force(vt, gamma_t, mu, fn)
                gx -= ft * ny
                gy += ft * nx
                if rotation:
                    ti += ai * ft
                    torque[j] += aj * ft
            fx += gx
            fy += gy
            force[j, 0] -= gx
            force[j, 1] -= gy
        force[i, 0] += fx
        force[i, 1] += fy
        if rotation:
            torque[i] += ti
    return status, bad_i, bad_j, worst



@numba.njit(inline="always", cache=True)
def advance(pos, vel, spin, acc, ang, accp, angp, radii, inv_m, inv_I, n, length, dt, gx, gy,
            Y, nu, A, mu, gamma_t, skin, max_overlap, max_rows, nsteps, nbr, friction, rotation,
            damping):
    """See :func:`make_advance`; inlined into each variant, where the flags are constants."""
    use_vel = damping or friction
    N = pos.shape[0]
    h = 0.5 * dt
    start = np.empty(n + 1, dtype=np.int64)
    ref = pos[:n].copy()
    force = np.empty((N, 2))
    torque = np.empty(N)
    vp = np.zeros((N, 2))
    wp = np.zeros(N)
    lim2 = (0.5 * skin) ** 2
    n_builds = 0
    need = True
    status = OK
    bad_i = -1
    bad_j = -1
    worst = 0.0
    max_disp = 0.0
    done = 0
    for step in range(nsteps):
        # kick and drift
        d2max = 0.0
        bad = -1
        for i in range(n):
            for c in range(2):
                vh = vel[i, c] + h * acc[i, c]
                vel[i, c] = vh
                pos[i, c] += dt * vh
                if use_vel:
                    # v_n + dt (3/2 a_n - 1/2 a_{n-1}): Adams-Bashforth 2
                    vp[i, c] = vh + h * (2.0 * acc[i, c] - accp[i, c])
                    accp[i, c] = acc[i, c]
            if rotation:
                wh = spin[i] + h * ang[i]
                spin[i] = wh
                if use_vel:
                    wp[i] = wh + h * (2.0 * ang[i] - angp[i])
                    angp[i] = ang[i]
            ddx = pos[i, 0] - ref[i, 0]
            ddy = pos[i, 1] - ref[i, 1]
            d2 = ddx * ddx + ddy * ddy
            if d2 > d2max:
                d2max = d2
            if not d2 < 1e200:  # NaN or infinite: stop before building lists on it
                bad = i
        if bad >= 0:
            status = NOT_FINITE
            bad_i = bad
            done = step + 1
            break
        if d2max > max_disp and not need:
            max_disp = d2max
        # neighbour list: rebuilt before any sphere has moved skin/2
        if need or d2max > lim2:
            while True:
                count = build_verlet(pos, radii, n, length, skin, max_rows, start, nbr)
                if count <= nbr.size:
                    break
                nbr = np.empty(int(1.25 * count) + 16, dtype=np.int64)
            for i in range(n):
                ref[i, 0] = pos[i, 0]
                ref[i, 1] = pos[i, 1]
            n_builds += 1
            need = False
        # forces at the new positions and predicted velocities
        if use_vel:
            st, bi, bj, wv = forces(pos, vp, wp, radii, n, length, Y, nu, A, mu, gamma_t,
                                    max_overlap, start, nbr, force, torque, dt, friction, rotation,
                                    damping)
        else:
            st, bi, bj, wv = forces(pos, vel, spin, radii, n, length, Y, nu, A, mu,
                                    gamma_t, max_overlap, start, nbr, force, torque, dt, friction,
                                    rotation, damping)
        # second kick
        for i in range(n):
            a0 = force[i, 0] * inv_m[i] + gx
            a1 = force[i, 1] * inv_m[i] + gy
            acc[i, 0] = a0
            acc[i, 1] = a1
            vel[i, 0] += h * a0
            vel[i, 1] += h * a1
            if rotation:
                ang[i] = torque[i] * inv_I[i]
                spin[i] += h * ang[i]
        done = step + 1
        if wv > worst:
            worst = wv
        if st != OK:
            status, bad_i, bad_j = st, bi, bj
            break
    if status == OK:
        for i in range(n):
            if not (np.isfinite(pos[i, 0]) and np.isfinite(pos[i, 1])
                    and np.isfinite(vel[i, 0]) and np.isfinite(vel[i, 1])
                    and np.isfinite(spin[i])):
                status = NOT_FINITE
                bad_i = i
                break
    return status, done, n_builds, nbr, np.sqrt(max_disp), bad_i, bad_j, worst


@lru_cache(maxsize=None)
def make_forces(friction: bool, rotation: bool, damping: bool):
    """The compiled force routine for one choice of terms.

    ``forces(pos, vel, spin, radii, n, length, Y, nu, A, mu, gamma_t, max_overlap,
    start, nbr, force, torque, dt)`` (dt [s]: the step, for the onset correction; 0
    for none) overwrites ``force`` (N, 2) [N] and ``torque``
    (N,) [N m] and returns ``(status, i, j, xi_over_r)``: the largest compression
    relative to the smaller radius, and status ``OVERLAP`` with the pair (i, j)
    when it exceeds ``max_overlap``.
    """
    friction, rotation, damping = bool(friction), bool(rotation), bool(damping)

    # a closure over three constants only: numba compiles and caches one variant per
    # combination, with the unused terms removed
    @numba.njit(cache=True, fastmath=_FASTMATH)
    def forces_variant(pos, vel, spin, radii, n, length, Y, nu, A, mu, gamma_t, max_overlap,
                       start, nbr, force, torque, dt):
        return forces(pos, vel, spin, radii, n, length, Y, nu, A, mu, gamma_t, max_overlap,
                      start, nbr, force, torque, dt, friction, rotation, damping)

    return forces_variant


@lru_cache(maxsize=None)
def make_advance(friction: bool, rotation: bool, damping: bool):
    """The compiled multi-step integrator for one choice of terms.

    ``advance(pos, vel, spin, acc, ang, accp, angp, radii, inv_m, inv_I, n, length, dt, gx, gy,
    Y, nu, A, mu, gamma_t, skin, max_overlap, max_rows, nsteps, nbr)`` advances
    ``nsteps`` steps of size ``dt`` in place: pos (N, 2) [m] (rows n.. are the
    fixed base), vel (N, 2), spin (N,), acc (N, 2) and ang (N,) (accelerations
    at the current state, from :func:`make_forces`), accp and angp (those of
    the previous step, for the velocity predictor). ``nbr`` is the initial
    Verlet storage; it grows when a build needs more room.

    Returns ``(status, steps_done, n_builds, nbr, max_disp, bad_i, bad_j, worst)``
    (worst: the largest compression / smaller radius seen in the call):
    status is ``OK``, ``OVERLAP`` (a compression beyond ``max_overlap`` of the
    smaller radius) or ``NOT_FINITE``; on failure the arrays hold the failed
    step and the caller discards them.
    """
    friction, rotation, damping = bool(friction), bool(rotation), bool(damping)

    @numba.njit(cache=True, fastmath=_FASTMATH)
    def advance_variant(pos, vel, spin, acc, ang, accp, angp, radii, inv_m, inv_I, n, length,
                        dt, gx, gy, Y, nu, A, mu, gamma_t, skin, max_overlap, max_rows, nsteps,
                        nbr):
        return advance(pos, vel, spin, acc, ang, accp, angp, radii, inv_m, inv_I, n, length,
                       dt, gx, gy, Y, nu, A, mu, gamma_t, skin, max_overlap, max_rows, nsteps,
                       nbr, friction, rotation, damping)

    return advance_variant
