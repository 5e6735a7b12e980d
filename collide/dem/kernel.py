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
distance of the centres, so angular momentum is conserved).

Layout
------
:func:`make_advance` returns one compiled function per choice of terms (friction,
rotation, damping: constants, so unused terms are removed) and of threads. It
works on a :class:`Kernel` record of arrays in the list's order (see
:mod:`collide.dem.neighbours`): at every neighbour-list build all per-sphere arrays
are reordered by cell, column by column along the flow (LAMMPS's ``atom_modify
sort``, jax-md's ``sort_map``), so that spheres near in space are near in memory;
``order`` maps list rows back to the user's sphere index. The constants of a run are
one :class:`Params` record. ``nsteps = 0`` only builds the list and evaluates the
forces (the initial state).

Failure checks, every step: a non-finite position or velocity, a sphere that moved
more than ``max_overlap`` of its radius in one step (it could pass through a partner
before the overlap check sees it: tunnelling), a centre below the lowest base centre
(it fell through the base), and a compression beyond ``max_overlap`` of the smaller
radius. The kernel stops at the first and reports it; moves beyond the skin are no
failure (the list is rebuilt before the forces).

Threads. ``threads >= 2`` splits the spheres into that many contiguous strips of the
list order (columns of cells, so strips are slabs of the chute); each thread adds its
pairs' forces into its own accumulator, and a second parallel loop sums the
accumulators in a fixed order. No races, and the result is bit-identical from run to
run for a fixed thread count (it differs from the serial kernel at rounding).
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numba
import numpy as np

from .. import contact
from .neighbours import build_list
from .space import periodic_dx

__all__ = ["Params", "Kernel", "make_advance", "OK", "OVERLAP", "NOT_FINITE", "TUNNEL",
           "BELOW_BASE", "STATUS"]

OK, OVERLAP, NOT_FINITE, TUNNEL, BELOW_BASE = 0, 1, 2, 3, 4
STATUS = {OK: "ok", OVERLAP: "overlap", NOT_FINITE: "not finite",
          TUNNEL: "tunnelling", BELOW_BASE: "below the base"}


class Params(NamedTuple):
    """The constants of a run, built once (:func:`collide.dem.simulate.params`)."""

    n: int              # mobile spheres
    length: float       # period in x [m]
    dt: float           # step [s]
    gx: float           # gravity [m/s^2]
    gy: float
    Y: float            # Young's modulus [Pa]
    nu: float           # Poisson ratio
    A: float            # dissipative constant [s] (0: no damping)
    mu: float           # Coulomb friction
    gamma_t: float      # tangential damping [kg/s]
    skin: float         # Verlet skin [m]
    max_overlap: float  # largest compression / smaller radius; also the largest move / R
    max_rows: int       # cap on cell rows
    y_floor: float      # lowest base centre [m] (-inf: no base)


class Kernel(NamedTuple):
    """Arrays the kernel works on, mobile rows in list order (updated in place).

    ``pos`` and ``radii`` have N = n + n_base rows (the fixed base last, never
    reordered); the others n. ``ref`` holds the positions at the last build.
    """

    pos: np.ndarray
    vel: np.ndarray
    spin: np.ndarray
    acc: np.ndarray
    ang: np.ndarray
    accp: np.ndarray
    angp: np.ndarray
    radii: np.ndarray
    inv_m: np.ndarray
    inv_I: np.ndarray
    order: np.ndarray
    ref: np.ndarray
    start: np.ndarray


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


@numba.njit(inline="always")
def _pair_forces(k, p, lo, hi, nbr, vp, wp, out, friction, rotation, damping):
    """Forces of the listed pairs of spheres lo..hi-1, added into ``out`` (N, 3):
    (fx, fy, torque). Returns (status, i, j, largest compression / smaller radius)."""
    use_vel = damping or friction
    pos = k.pos
    radii = k.radii
    start = k.start
    length = p.length
    status = OK
    worst = 0.0
    bad_i = -1
    bad_j = -1
    for i in range(lo, hi):
        x_i = pos[i, 0]
        y_i = pos[i, 1]
        ri = radii[i]
        fx = 0.0
        fy = 0.0
        ti = 0.0
        vxi = vyi = wi = dvx = dvy = ai = aj = 0.0
        if use_vel:
            vxi = vp[i, 0]
            vyi = vp[i, 1]
            wi = wp[i] if rotation else 0.0
        for m in range(start[i], start[i + 1]):
            j = nbr[m]
            dx = periodic_dx(pos[j, 0] - x_i, length)
            dy = pos[j, 1] - y_i
            rj = radii[j]
            rs = ri + rj
            r2 = dx * dx + dy * dy
            if r2 >= rs * rs:
                continue
            r = np.sqrt(r2)
            comp = rs - r
            nx = dx / r
            ny = dy / r
            rmin = min(ri, rj)
            if comp > worst * rmin:
                worst = comp / rmin
                if worst > p.max_overlap and status == OK:
                    status = OVERLAP
                    bad_i = i
                    bad_j = j
            kappa = _hertz_kappa(p.Y, p.nu, p.Y, p.nu, _effective_radius(ri, rj))
            if use_vel:
                dvx = vxi - vp[j, 0]
                dvy = vyi - vp[j, 1]
            if damping:
                xd = dvx * nx + dvy * ny
                fn = _normal_force(comp, xd, kappa, p.A)
                if xd > 0.0 and comp < (1.0 + 1e-6) * xd * p.dt:
                    # first step in contact (the contact began phi*dt ago)
                    xs = xd * p.dt
                    fd = _normal_force(xs, xd, kappa, p.A) - _normal_force(xs, 0.0, kappa, 0.0)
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
                    vt += wi * ai + wp[j] * aj
                ft = _tangential_force(vt, p.gamma_t, p.mu, fn)
                gx -= ft * ny
                gy += ft * nx
                if rotation:
                    ti += ai * ft
                    out[j, 2] += aj * ft
            fx += gx
            fy += gy
            out[j, 0] -= gx
            out[j, 1] -= gy
        out[i, 0] += fx
        out[i, 1] += fy
        out[i, 2] += ti
    return status, bad_i, bad_j, worst


@numba.njit(inline="always")
def _kick_drift(k, p, lo, hi, forces, vp, wp, h, kick, use_vel, rotation):
    """For spheres lo..hi-1: the second kick of the last step (if ``kick``: the
    accelerations from ``forces`` (N, 3): fx, fy, torque),
    then the first kick, drift and velocity prediction of the next.

    Returns (largest squared move since the build, a failing sphere or -1, its status,
    a sphere whose kicked velocity or spin is not finite or -1)."""
    pos, vel, acc, accp = k.pos, k.vel, k.acc, k.accp
    dt = p.dt
    d2max = 0.0
    bad = -1
    why = OK
    kbad = -1
    for i in range(lo, hi):
        if kick:
            f0 = forces[i, 0]
            f1 = forces[i, 1]
            f2 = forces[i, 2]
            a0 = f0 * k.inv_m[i] + p.gx
            a1 = f1 * k.inv_m[i] + p.gy
            acc[i, 0] = a0
            acc[i, 1] = a1
            vel[i, 0] += h * a0
            vel[i, 1] += h * a1
            if rotation:
                k.ang[i] = f2 * k.inv_I[i]
                k.spin[i] += h * k.ang[i]
            if rotation and not abs(k.spin[i]) < np.inf and kbad < 0:
                kbad = i  # (a non-finite velocity shows in the drift below)
        vx = vel[i, 0] + h * acc[i, 0]
        vy = vel[i, 1] + h * acc[i, 1]
        vel[i, 0] = vx
        vel[i, 1] = vy
        sx = dt * vx
        sy = dt * vy
        pos[i, 0] += sx
        pos[i, 1] += sy
        if use_vel:
            # v_n + dt (3/2 a_n - 1/2 a_{n-1}): Adams-Bashforth 2
            vp[i, 0] = vx + h * (2.0 * acc[i, 0] - accp[i, 0])
            vp[i, 1] = vy + h * (2.0 * acc[i, 1] - accp[i, 1])
            accp[i, 0] = acc[i, 0]
            accp[i, 1] = acc[i, 1]
        if rotation:
            wh = k.spin[i] + h * k.ang[i]
            k.spin[i] = wh
            if use_vel:
                wp[i] = wh + h * (2.0 * k.ang[i] - k.angp[i])
                k.angp[i] = k.ang[i]
        ddx = pos[i, 0] - k.ref[i, 0]
        ddy = pos[i, 1] - k.ref[i, 1]
        d2 = ddx * ddx + ddy * ddy
        if d2 > d2max:
            d2max = d2
        lim = p.max_overlap * k.radii[i]
        if not (sx * sx + sy * sy <= lim * lim):  # also NaN
            if bad < 0:
                bad = i
                why = TUNNEL if np.isfinite(sx) and np.isfinite(sy) else NOT_FINITE
        elif pos[i, 1] < p.y_floor and bad < 0:
            bad = i
            why = BELOW_BASE
    return d2max, bad, why, kbad


@numba.njit(inline="always")
def _kick(k, p, lo, hi, forces, h, rotation):
    """The second kick alone (the last step of a call); returns a sphere with a
    non-finite velocity or spin, or -1."""
    bad = -1
    for i in range(lo, hi):
        f0 = forces[i, 0]
        f1 = forces[i, 1]
        f2 = forces[i, 2]
        a0 = f0 * k.inv_m[i] + p.gx
        a1 = f1 * k.inv_m[i] + p.gy
        k.acc[i, 0] = a0
        k.acc[i, 1] = a1
        k.vel[i, 0] += h * a0
        k.vel[i, 1] += h * a1
        if rotation:
            k.ang[i] = f2 * k.inv_I[i]
            k.spin[i] += h * k.ang[i]
        if not (abs(k.vel[i, 0]) + abs(k.vel[i, 1]) + abs(k.spin[i]) < np.inf) and bad < 0:
            bad = i
    return bad


# parfor regions call these as opaque functions (the bodies inlined into prange gave
# wrong forces with numba 0.68); each one works on one strip
@numba.njit(fastmath=_FASTMATH, cache=True)
def _strip_forces(k, p, lo, hi, nbr, vp, wp, out, friction, rotation, damping):
    out[:, :] = 0.0
    return _pair_forces(k, p, lo, hi, nbr, vp, wp, out, friction, rotation, damping)


@numba.njit(inline="always")
def _sum_strip(acc_f, lo, hi):
    """acc_f[0, lo:hi] = acc_f[0, lo:hi] + acc_f[1, lo:hi] + ..., in that order."""
    for i in range(lo, hi):
        for c in range(3):
            tot = acc_f[0, i, c]
            for u in range(1, acc_f.shape[0]):
                tot += acc_f[u, i, c]
            acc_f[0, i, c] = tot


@numba.njit(fastmath=_FASTMATH, cache=True)
def _strip_kick_drift(k, p, lo, hi, acc_f, vp, wp, h, kick, use_vel, rotation):
    if kick:
        _sum_strip(acc_f, lo, hi)
    return _kick_drift(k, p, lo, hi, acc_f[0], vp, wp, h, kick, use_vel, rotation)


@numba.njit(fastmath=_FASTMATH, cache=True)
def _strip_kick(k, p, lo, hi, acc_f, h, rotation):
    _sum_strip(acc_f, lo, hi)
    return _kick(k, p, lo, hi, acc_f[0], h, rotation)


@numba.njit(inline="always")
def _rebuild(k, p, nbr, vp, wp):
    """Wrap x, reorder every per-sphere array (and the predicted velocities ``vp``,
    ``wp``) by cell, and build the half list.

    Returns the (possibly grown) list storage."""
    n = p.n
    while True:
        perm, count = build_list(k.pos, k.radii, n, p.length, p.skin, p.max_rows, k.start,
                                 nbr, True)
        if count <= nbr.size:
            break
        nbr = np.empty(int(1.25 * count) + 16, dtype=np.int64)
    # the list was built for the new order: move every per-sphere array with it
    for a in (k.pos, k.vel, k.acc, k.accp, vp):
        tmp = a[:n].copy()
        for i in range(n):
            a[i, 0] = tmp[perm[i], 0]
            a[i, 1] = tmp[perm[i], 1]
    for b in (k.spin, k.ang, k.angp, k.radii, k.inv_m, k.inv_I, wp):
        tmp1 = b[:n].copy()
        for i in range(n):
            b[i] = tmp1[perm[i]]
    tmpo = k.order.copy()
    for i in range(n):
        k.order[i] = tmpo[perm[i]]
        k.ref[i, 0] = k.pos[i, 0]
        k.ref[i, 1] = k.pos[i, 1]
    return nbr


@numba.njit(inline="always")
def _advance_serial(k, p, nbr, built, nsteps, friction, rotation, damping):
    """The serial stepping loop (see :func:`make_advance`)."""
    use_vel = damping or friction
    n = p.n
    N = k.pos.shape[0]
    h = 0.5 * p.dt
    vp = np.zeros((N, 2))
    wp = np.zeros(N)
    forces = np.zeros((N, 3))  # fx, fy, torque
    lim2 = (0.5 * p.skin) ** 2
    n_builds = 0
    status = OK
    bad_i = -1
    bad_j = -1
    worst = 0.0
    max_disp = 0.0
    done = 0
    need = not built
    for step in range(0 if nsteps == 0 else 1, nsteps + 1):
        if step > 0:
            # the second kick of the step before (none on the first: acc is given),
            # then the first kick, drift and prediction of this one
            d2max, bad, why, kbad = _kick_drift(k, p, 0, n, forces, vp, wp, h, step > 1,
                                                use_vel, rotation)
            if kbad >= 0:
                status = NOT_FINITE
                bad_i = kbad
                done = step - 1
                break
            if bad >= 0:
                status = why
                bad_i = bad
                done = step
                break
            if d2max > max_disp and not need:
                max_disp = d2max
            need = need or d2max > lim2
        # neighbour list: rebuilt before any sphere has moved skin/2
        if need:
            nbr = _rebuild(k, p, nbr, vp, wp)
            n_builds += 1
            need = False
        if step == 0 and use_vel:  # the forces of the given state
            _copy_velocities(k, vp, wp, n, rotation)
        # forces at the new positions and predicted velocities
        forces[:, :] = 0.0
        st, bi, bj, wv = _pair_forces(k, p, 0, n, nbr, vp, wp, forces, friction, rotation,
                                      damping)
        if wv > worst:
            worst = wv
        if st != OK:
            status, bad_i, bad_j = st, bi, bj
            done = step
            break
        done = step
    if status == OK:
        # the second kick of the last step (nsteps = 0: the given state's
        # accelerations, without a kick)
        kbad = _kick(k, p, 0, n, forces, h if nsteps > 0 else 0.0, rotation)
        if kbad >= 0:
            status = NOT_FINITE
            bad_i = kbad
    return status, done, n_builds, nbr, np.sqrt(max_disp), bad_i, bad_j, worst


@numba.njit(inline="always")
def _copy_velocities(k, vp, wp, n, rotation):
    for i in range(n):
        vp[i, 0] = k.vel[i, 0]
        vp[i, 1] = k.vel[i, 1]
        if rotation:
            wp[i] = k.spin[i]


@numba.njit(inline="always")
def _advance_parallel(k, p, nbr, built, nsteps, friction, rotation, damping, threads):
    """The stepping loop over ``threads`` strips (see :func:`make_advance`)."""
    use_vel = damping or friction
    n = p.n
    N = k.pos.shape[0]
    h = 0.5 * p.dt
    T = threads
    vp = np.zeros((N, 2))
    wp = np.zeros(N)
    forces = np.zeros((T, N, 3))  # T accumulators (one per strip), summed in order
    bounds = np.empty(T + 1, dtype=np.int64)
    for t in range(T + 1):
        bounds[t] = (t * n) // T
    st_t = np.zeros(T, dtype=np.int64)
    bi_t = np.zeros(T, dtype=np.int64)
    bj_t = np.zeros(T, dtype=np.int64)
    kb_t = np.zeros(T, dtype=np.int64)
    wv_t = np.zeros(T)
    d2_t = np.zeros(T)
    lim2 = (0.5 * p.skin) ** 2
    n_builds = 0
    status = OK
    bad_i = -1
    bad_j = -1
    worst = 0.0
    max_disp = 0.0
    done = 0
    need = not built
    for step in range(0 if nsteps == 0 else 1, nsteps + 1):
        if step > 0:
            # the second kick of the step before (none on the first: acc is given),
            # then the first kick, drift and prediction of this one
            kick = step > 1
            for t in numba.prange(T):
                d2_t[t], bi_t[t], st_t[t], kb_t[t] = _strip_kick_drift(
                    k, p, bounds[t], bounds[t + 1], forces, vp, wp, h, kick, use_vel, rotation)
            d2max, bad, why, kbad = 0.0, -1, OK, -1
            for t in range(T):
                d2max = max(d2max, d2_t[t])
                if bad < 0 and bi_t[t] >= 0:
                    bad, why = bi_t[t], st_t[t]
                if kbad < 0 and kb_t[t] >= 0:
                    kbad = kb_t[t]
            if kbad >= 0:
                status = NOT_FINITE
                bad_i = kbad
                done = step - 1
                break
            if bad >= 0:
                status = why
                bad_i = bad
                done = step
                break
            if d2max > max_disp and not need:
                max_disp = d2max
            need = need or d2max > lim2
        # neighbour list: rebuilt before any sphere has moved skin/2
        if need:
            nbr = _rebuild(k, p, nbr, vp, wp)
            n_builds += 1
            need = False
        if step == 0 and use_vel:  # the forces of the given state
            _copy_velocities(k, vp, wp, n, rotation)
        # forces at the new positions and predicted velocities
        for t in numba.prange(T):
            st_t[t], bi_t[t], bj_t[t], wv_t[t] = _strip_forces(
                k, p, bounds[t], bounds[t + 1], nbr, vp, wp, forces[t], friction, rotation,
                damping)
        st, bi, bj, wv = OK, -1, -1, 0.0
        for t in range(T):
            wv = max(wv, wv_t[t])
            if st == OK and st_t[t] != OK:
                st, bi, bj = st_t[t], bi_t[t], bj_t[t]
        if wv > worst:
            worst = wv
        if st != OK:
            status, bad_i, bad_j = st, bi, bj
            done = step
            break
        done = step
    if status == OK:
        # the second kick of the last step done (nsteps = 0: the given state's
        # accelerations, without a kick)
        hk = h if nsteps > 0 else 0.0
        for t in numba.prange(T):
            kb_t[t] = _strip_kick(k, p, bounds[t], bounds[t + 1], forces, hk, rotation)
        kbad = -1
        for t in range(T):
            if kbad < 0 and kb_t[t] >= 0:
                kbad = kb_t[t]
        if kbad >= 0:
            status = NOT_FINITE
            bad_i = kbad
    return status, done, n_builds, nbr, np.sqrt(max_disp), bad_i, bad_j, worst


@lru_cache(maxsize=None)
def make_advance(friction: bool, rotation: bool, damping: bool, threads: int = 1):
    """The compiled multi-step integrator for one choice of terms and threads.

    ``advance(k, p, nbr, built, nsteps)`` advances the :class:`Kernel` record ``k``
    ``nsteps`` steps of ``p.dt`` in place (``p``: :class:`Params`). ``k.start`` and
    ``nbr`` hold the half list (CSR: the partners of row i are
    ``nbr[start[i]:start[i + 1]]``, all > i, in list order); ``built`` says whether
    they and ``k.ref`` are valid (else the first step builds them). ``nsteps = 0``
    builds the list if needed and sets ``acc`` and ``ang`` from the forces.

    Returns ``(status, steps_done, n_builds, nbr, max_disp, bad_i, bad_j, worst)``
    (worst: the largest compression / smaller radius seen; bad_i, bad_j rows of ``k``);
    on failure the arrays hold the failed step and the caller discards them.
    ``threads >= 2`` compiles the parallel kernel (see the module docstring).
    """
    friction, rotation, damping = bool(friction), bool(rotation), bool(damping)
    threads = int(threads)

    if threads <= 1:
        @numba.njit(cache=True, fastmath=_FASTMATH)
        def advance_serial(k, p, nbr, built, nsteps):
            return _advance_serial(k, p, nbr, built, nsteps, friction, rotation, damping)

        return advance_serial

    @numba.njit(cache=True, fastmath=_FASTMATH, parallel=True)
    def advance_parallel(k, p, nbr, built, nsteps):
        return _advance_parallel(k, p, nbr, built, nsteps, friction, rotation, damping,
                                 threads)

    return advance_parallel
