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
The updates are written with explicit fused multiply-adds (:func:`_fma`), so that
a run split into calls is the same run, bit for bit.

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

Three phases per step, each a flat loop without data-dependent branches of note:
(1) :func:`_touching` compacts the list entries whose pairs touch (about a quarter of
the dense chute's listed pairs), (2) :func:`_pairs` adds their forces into both
spheres' sums, (3) :func:`_finish_rows` gives every sphere its second kick and the
first kick, drift and velocity prediction of the next step. Nothing moves before
phase 3, so every pair sees this step's positions.

Why three loops: a sweep that tested each pair and finished each row as it went was
limited by mispredicted branches (the contact test, the row's partner count), whose
patterns the branch predictor learns only for about 1000 spheres: its rate per
sphere fell by 20-30 % from N = 1000 to 2000 and beyond; the phased step is about
10 % faster at N = 1000 and 40-50 % from 4000 to 64 000, where its rate per sphere is
that of N = 1000 (benchmarks/README.md). Inside a call
``acc`` and ``ang`` live in ``accp`` and ``angp``; they are stored at the end of the
call.

Phase 3 (and the first drift of a call) works on flat views of the per-sphere arrays
(:class:`_Rows`: x and y of row i at 2i and 2i + 1) with unsigned indices, and keeps
no branch in its loop, so that LLVM vectorizes it (four rows at a time with AVX2; on
the 2-D arrays numba multiplies each index by a row length known only at run time,
and LLVM does not). The arithmetic of each row is unchanged, so are the results, bit
for bit: 1.07x a step at N = 1000 and 64 000 (docs/measured/issue11/s11/).

Failure checks, every step: a non-finite position or velocity, a sphere that moved
more than ``max_overlap`` of its radius in one step (it could pass through a partner
before the overlap check sees it: tunnelling), a centre below the lowest base centre
(it fell through the base), and a compression beyond ``max_overlap`` of the smaller
radius. The kernel stops at the first and reports it; moves beyond the skin are no
failure (the list is rebuilt before the forces).

Threads. ``threads >= 2`` splits the rows into that many contiguous strips of the
list order (columns of cells, so strips are slabs of the chute). A first parallel region
runs phases 1 and 2 of each strip, adding into the strip's own accumulator
``forces[t]``. The half list gives a row partners in its own or later strips only; the
rows that rows of earlier strips list (a few columns at each end of a strip where the
period wraps) are found at each build (:func:`_receivers`). All other rows of a strip
(:func:`_split`) get phase 3 in the same region, fused with phases 1 and 2 block by
block (:func:`_sweep`): two threads share the memory bus, and a block's arrays are still
in the cache for its phase 3 (1.14-1.17x on 2 threads at N = 10^6, 1.02x at 64 000;
:data:`BLOCK` rows a block, 1.5-2.5 % faster than 1024). In a second region each strip moves into
``forces[t]`` what earlier strips u < t added to its listed rows and finishes those rows.
(The serial kernel keeps its three whole sweeps: fused, it ran 0.94-0.98x at N = 1000
and 1.03x at 10^6; docs/measured/issue11/s12/.)
No races; the result is bit-identical from run to run for a fixed thread count, and
to the serial kernel except at rounding for spheres with partners in two strips.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic

from .. import contact
from .arrays import empty, flat, zeros
from .neighbours import build_list
from .space import periodic_dx

__all__ = ["Params", "Kernel", "make_advance", "BLOCK", "OK", "OVERLAP", "NOT_FINITE", "TUNNEL",
           "BELOW_BASE", "STATUS"]

OK, OVERLAP, NOT_FINITE, TUNNEL, BELOW_BASE = 0, 1, 2, 3, 4
#: rows a block of a threaded strip's step (:func:`_sweep`): about 1 MB of its arrays and
#: list entries (docs/measured/issue11/s12/: 1024 rows ran 0.97-0.985x)
BLOCK = 4096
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
    block: int          # rows a block of a threaded strip's step (:func:`_sweep`; >= 1)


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


# Compile time. numba's IR inlining (inline="always") copies a callee's IR into every
# call site and types it there, and each copied argument that holds arrays is reference
# counted array by array (a record of 13 arrays: some 300 instructions a copy); LLVM's
# inliner, which runs when a function is linked with the compiled code of its callees,
# does neither. So the three phases and the parts run once per call or build (drift,
# rebuild, the per-entry arrays) are separate njit functions without a CPython wrapper
# (:data:`_INNER`: only compiled code calls them), given the arrays they use rather than
# whole records where that is a few; the small helpers inside them are inlined by numba;
# the stepping loops are the bodies of the closures of :func:`make_advance`, whose flags
# are constants there; and the serial path's arrays come from :mod:`collide.dem.arrays`
# (numba's np.empty and np.zeros compile a function per signature). LLVM then inlines
# every callee into the closure and removes the unused terms. Against the phases inlined
# by numba and the flags passed as literals (numba.literally): 0.82x the cold compile of
# the default scene's first step (docs/measured/issue11/s9/); the loops in the closures,
# the allocations and views and the shorter argument lists: 0.76x again
# (docs/measured/issue11/s13/). The same results bit for bit. (The threaded closure keeps
# numpy's allocations for its per-call arrays, and both closures write the call's first
# drift out rather than call a helper: in one-process A/Bs those other spellings of the
# same code ran 3-8 % slower, from LLVM's code layout alone.)

#: LLVM flags of the compiled step: "afn" lets it evaluate pow(x, 1/2) and pow(x, 3/2) of
#: the generated laws with sqrt (+45 % speed), "arcp" and "contract" allow reciprocals and
#: fused multiply-adds (+8 %). No reassociation; NaN and infinities keep their meaning,
#: so the failure checks still work. Results differ from strict IEEE evaluation at the
#: level of rounding only.
_FASTMATH = {"afn", "arcp", "contract"}

#: The options of every compiled function of the step. NumPy's error model: a division by
#: zero gives inf or NaN instead of a ZeroDivisionError check at every division (a pair at
#: the same centre raised one; now the overlap check names it). With the unsigned indices
#: of :data:`_row`: 1.045x a step at N = 1000 (one-process A/B, 200 rounds;
#: docs/measured/issue11/s8/), the same results bit for bit.
_JIT = dict(fastmath=_FASTMATH, error_model="numpy", cache=True)
_INNER = dict(_JIT, no_cpython_wrapper=True, no_cfunc_wrapper=True)


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (LLVM's fma, which is never split into a multiply and an add).

    The kicks, drifts, predictions and accelerations of :func:`_kick` and :func:`_move`
    are written with it. With "contract" alone, LLVM fuses a multiply and an add only
    where the product has one use: inside a call the two half kicks share h a (one
    product, two adds, not fused), at a call's end and the next call's start they do not
    (each fused). A run split into calls then differed from the same run in one call at
    the level of rounding (a dense 120-sphere flow in 24 calls: 220 of 240 coordinates
    after 6000 steps), and chaos makes that a different trajectory."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


#: List entries and rows are read as unsigned, so that indexing with them skips numba's
#: wraparound of negative indices (3-6 instructions an access in phases 1 and 2).
_row = np.uint32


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


class _Rows(NamedTuple):
    """Flat views of rows lo..hi-1 of the per-sphere arrays that phase 3 and
    :func:`_drift` work on: x and y of row i at 2i and 2i + 1 (``vp``, ``wp``: the
    predicted velocities and spins). Views of the same memory as the :class:`Kernel`
    record, so they stay valid through the rebuilds, which reorder in place."""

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
    ref: np.ndarray
    vp: np.ndarray
    wp: np.ndarray


@numba.njit(inline="always")
def _rows(k, vp, wp, n):
    """The :class:`_Rows` of the n mobile rows."""
    return _Rows(flat(k.pos[:n]), flat(k.vel), k.spin, flat(k.acc), k.ang, flat(k.accp),
                 k.angp, k.radii[:n], k.inv_m, k.inv_I, flat(k.ref), flat(vp[:n]), wp[:n])


# flat offsets, unsigned (so that numba drops the wraparound of negative indices)
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
#: a row's mark in phase 3: its move's status (OK ... BELOW_BASE, in the bits of
#: _MOVE) | _KICK if its kick is not finite
_KICK = 8
_MOVE = _KICK - 1


@intrinsic
def _bits(typingctx, x):
    """The bits of a float64 as an int64: for x >= 0 (and NaN) they order as x does, so
    the largest squared move is an integer maximum, which LLVM vectorizes."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))

    return types.int64(types.float64), codegen


@intrinsic
def _float(typingctx, b):
    """The float64 of the bits b (the inverse of :func:`_bits`)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return types.float64(types.int64), codegen


@numba.njit(inline="always")
def _kick(f, p, i, fx, fy, ti, h, rotation):
    """Row i of the :class:`_Rows` f (i unsigned), its total force (fx, fy) and torque ti
    known: the second kick of this step (``h = 0``: the accelerations only, the initial
    state). Returns (a0, a1, al, vx, vy, w, whether the kicked velocity or spin is not
    finite); nothing is stored."""
    x0 = _U2 * i
    x1 = x0 + _U1
    a0 = _fma(fx, f.inv_m[i], p.gx)
    a1 = _fma(fy, f.inv_m[i], p.gy)
    vx = _fma(h, a0, f.vel[x0])
    vy = _fma(h, a1, f.vel[x1])
    al = 0.0
    w = 0.0
    if rotation:
        al = ti * f.inv_I[i]
        w = _fma(h, al, f.spin[i])
    return a0, a1, al, vx, vy, w, not (abs(vx) + abs(vy) + abs(w) < np.inf)


@numba.njit(inline="always")
def _move(f, p, i, vx, vy, w, a0, a1, al, h, use_vel, rotation):
    """Row i of the :class:`_Rows` f at velocity (vx, vy), spin w and accelerations
    (a0, a1, al) of step n: the first kick and drift of step n + 1 and the predicted
    velocities at its end. Returns (squared move since the list was built, the move's
    status)."""
    x0 = _U2 * i
    x1 = x0 + _U1
    vx = _fma(h, a0, vx)
    vy = _fma(h, a1, vy)
    f.vel[x0] = vx
    f.vel[x1] = vy
    x = _fma(p.dt, vx, f.pos[x0])
    y = _fma(p.dt, vy, f.pos[x1])
    f.pos[x0] = x
    f.pos[x1] = y
    if use_vel:
        # v_n + dt (3/2 a_n - 1/2 a_{n-1}): Adams-Bashforth 2 (2 a_n is exact)
        f.vp[x0] = _fma(h, 2.0 * a0 - f.accp[x0], vx)
        f.vp[x1] = _fma(h, 2.0 * a1 - f.accp[x1], vy)
        f.accp[x0] = a0
        f.accp[x1] = a1
    if rotation:
        w = _fma(h, al, w)
        f.spin[i] = w
        if use_vel:
            f.wp[i] = _fma(h, 2.0 * al - f.angp[i], w)
            f.angp[i] = al
    ddx = x - f.ref[x0]
    ddy = y - f.ref[x1]
    why = OK
    lim = p.max_overlap * f.radii[i]
    if not (_fma(vx, vx, vy * vy) * (p.dt * p.dt) <= lim * lim):  # the move; also NaN
        why = TUNNEL if np.isfinite(vx) and np.isfinite(vy) else NOT_FINITE
    elif y < p.y_floor:
        why = BELOW_BASE
    return _fma(ddx, ddx, ddy * ddy), why


@numba.njit(**_INNER)
def _drift(f, p, h, use_vel, rotation):
    """:func:`_move` of the rows of the :class:`_Rows` f from their stored velocities and
    accelerations (the first step of a call). Returns (largest squared move since the
    build, a failing row or -1, its status)."""
    d2max = 0.0
    bad = -1
    why = OK
    for r in range(f.radii.size):
        i = np.uint64(r)
        x0 = _U2 * i
        x1 = x0 + _U1
        d2, w = _move(f, p, i, f.vel[x0], f.vel[x1], f.spin[i] if rotation else 0.0,
                      f.acc[x0], f.acc[x1], f.ang[i] if rotation else 0.0, h, use_vel,
                      rotation)
        if w != OK and bad < 0:
            bad, why = r, w
        d2max = d2 if d2 > d2max else d2max
    return d2max, bad, why


@numba.njit(**_INNER)
def _entries(pos, radii, start, p, nbr, row_of, cl):
    """Per list entry, at each build or call: ``kap[m, 0]``, the Hertz prefactor kappa
    (eq. 2) of the pair (computed here instead of at each contact and step: +10 % at
    N = 1000), ``kap[m, 1]``, the periodic shift of x_j - x_i to the pair's minimum image
    (0 or -+length), and its row; ``cl``, room for the touching entries. ``row_of`` and
    ``cl`` are grown with the list. Returns (kap, row_of, cl).

    The shift holds until the next build: positions are wrapped only at builds, both
    spheres move less than skin/2 in between, and a period of at least
    :func:`~collide.dem.neighbours.min_length` leaves a listed pair's minimum image
    unique while it can touch (the per-step :func:`periodic_dx` it replaces gave the same
    bits: 1.05x at N = 1000)."""
    if row_of.size < nbr.size:
        row_of = empty(nbr.size, np.int32)
        cl = empty(nbr.size, np.int32)
    kap = empty((nbr.size, 2), np.float64)
    for i in range(p.n):
        ri = radii[i]
        for m in range(start[i], start[i + 1]):
            j = nbr[m]
            kap[m, 0] = _hertz_kappa(p.Y, p.nu, p.Y, p.nu, _effective_radius(ri, radii[j]))
            dx = pos[j, 0] - pos[i, 0]
            kap[m, 1] = periodic_dx(dx, p.length) - dx
            row_of[m] = i
    return kap, row_of, cl


@numba.njit(inline="always")
def _gap(pos, radii, i, j, shift):
    """The pair (i, j) with its periodic shift (:func:`_entries`): the minimum-image
    displacement r_j - r_i (dx, dy) and R_i + R_j (the compression of eq. 1 is
    R_i + R_j - |r_j - r_i|)."""
    return ((pos[j, 0] - pos[i, 0]) + shift, pos[j, 1] - pos[i, 1],
            radii[i] + radii[j])


@numba.njit(**_INNER)
def _touching(pos, radii, nbr, row_of, kap, lo, hi, cl):
    """Phase 1 of a step: the list entries lo..hi-1 whose pairs touch, compacted into
    ``cl[lo:c]`` in list order without a branch. Returns c.

    Whether a listed pair touches is the step's least predictable branch (about a
    quarter of the dense chute's listed pairs touch); testing it apart, branch-free,
    leaves the force loop only pairs in contact."""
    c = lo
    for m in range(lo, hi):
        i = _row(row_of[m])
        j = _row(nbr[m])
        dx, dy, rs = _gap(pos, radii, i, j, kap[m, 1])
        cl[c] = m
        c += dx * dx + dy * dy < rs * rs
    return c


@numba.njit(**_INNER)
def _pairs(pos, radii, p, nbr, row_of, cl, c0, c1, kap, vp, wp, out, friction, rotation, damping):
    """Phase 2: the forces of the touching pairs ``cl[c0:c1]`` (list entries), added
    into ``out`` (N, 3: fx, fy, torque) for row i and its partner j, in list order (a
    base partner's share is dropped).

    Returns (status, i, j, worst): OVERLAP and the first pair (in list order) whose
    compression exceeds ``max_overlap`` of the smaller radius, and the largest
    compression / smaller radius."""
    use_vel = damping or friction
    n = p.n
    status = OK
    worst = 0.0
    bad_i = -1
    bad_j = -1
    dvx = dvy = ai = aj = ti = tj = 0.0
    for c in range(c0, c1):
        m = _row(cl[c])
        i = _row(row_of[m])
        j = _row(nbr[m])
        dx, dy, rs = _gap(pos, radii, i, j, kap[m, 1])
        ri = radii[i]
        rj = radii[j]
        r = np.sqrt(dx * dx + dy * dy)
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
        kappa = kap[m, 0]
        if use_vel:
            dvx = vp[i, 0] - vp[j, 0]
            dvy = vp[i, 1] - vp[j, 1]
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
                vt += wp[i] * ai + wp[j] * aj
            ft = _tangential_force(vt, p.gamma_t, p.mu, fn)
            gx -= ft * ny
            gy += ft * nx
            if rotation:
                ti = ai * ft
                tj = aj * ft
        out[i, 0] += gx
        out[i, 1] += gy
        if rotation:
            out[i, 2] += ti
        if j < n:  # (the base is fixed)
            out[j, 0] -= gx
            out[j, 1] -= gy
            if rotation:
                out[j, 2] += tj
    return status, bad_i, bad_j, worst


@numba.njit(**_INNER)
def _finish_rows(f, p, out, marks, h, drift, use_vel, rotation):
    """Phase 3: the rows of the :class:`_Rows` f, their forces complete in ``out``
    (flat, 3 a row: fx, fy, torque; reset to zero here), then :func:`_kick` and (if
    ``drift``) :func:`_move` into the next step. ``marks`` (a byte a row) is scratch.

    Returns (d2max, move_bad, move_status, kick_bad): the largest squared move since
    the build, the first row whose move failed and why, the first whose kick is not
    finite (-1: none).

    The loop of a step has no branch of note, so that LLVM vectorizes it: each row's
    outcome goes into ``marks`` (its move's status | :data:`_KICK`), the outcomes are
    or-ed, and the largest squared move is an integer maximum of their bits
    (:func:`_bits`). Only if a row failed is ``marks`` searched for the first."""
    m = f.radii.size
    if not drift:  # the end of a call: a kick, no move
        kbad = -1
        for r in range(m):
            i = np.uint64(r)
            c = _U3 * i
            a0, a1, al, vx, vy, w, kb = _kick(f, p, i, out[c], out[c + _U1], out[c + _U2], h,
                                              rotation)
            # only here are acc and ang stored (inside a call they live in accp and
            # angp, so a step writes 24 bytes less per sphere)
            x0 = _U2 * i
            f.acc[x0] = a0
            f.acc[x0 + _U1] = a1
            f.vel[x0] = vx
            f.vel[x0 + _U1] = vy
            if rotation:
                f.ang[i] = al
                f.spin[i] = w
            if kb and kbad < 0:
                kbad = r
        out[:] = 0.0
        return 0.0, -1, OK, kbad
    failed = 0
    top = 0
    for r in range(m):
        i = np.uint64(r)
        c = _U3 * i
        a0, a1, al, vx, vy, w, kb = _kick(f, p, i, out[c], out[c + _U1], out[c + _U2], h,
                                          rotation)
        d2, why = _move(f, p, i, vx, vy, w, a0, a1, al, h, use_vel, rotation)
        s = why | (_KICK if kb else 0)
        marks[i] = s
        failed |= s
        b = _bits(d2)
        top = b if b > top else top
    out[:] = 0.0
    mbad = -1
    mwhy = OK
    kbad = -1
    if failed:  # (then the step fails, and d2max is not used)
        for r in range(m):
            if marks[r] & _MOVE and mbad < 0:
                mbad, mwhy = r, marks[r] & _MOVE
            if marks[r] & _KICK and kbad < 0:
                kbad = r
    return _float(top), mbad, mwhy, kbad


@numba.njit(**_INNER)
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
        nbr = empty(np.int64(1.25 * count) + 16, np.int32)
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


@numba.njit(**_INNER)
def _copy_velocities(vel, spin, vp, wp, n, rotation):
    for i in range(n):
        vp[i, 0] = vel[i, 0]
        vp[i, 1] = vel[i, 1]
        if rotation:
            wp[i] = spin[i]


@numba.njit(inline="always")
def _outcome(step, st, bi, bj, kbad, mbad, mwhy):
    """(status, sphere, partner, steps done) after the sweep of ``step``: the pair check
    first, then a kick that is not finite, then the move into the next step."""
    if st != OK:
        return st, bi, bj, step
    if kbad >= 0:
        return NOT_FINITE, kbad, -1, step
    if mbad >= 0:
        return mwhy, mbad, -1, step + 1
    return OK, -1, -1, step


@numba.njit(inline="always")
def _scratch(N, size):
    """The serial call's arrays: predicted velocities and spins, the force sums (one
    accumulator), the list's row and touching arrays, and phase 3's marks. (The threaded
    closure allocates the same with numpy, one accumulator per strip: see "Compile
    time" above.)"""
    return (zeros((N, 2), np.float64), zeros(N, np.float64), zeros((1, N, 3), np.float64),
            empty(size, np.int32), empty(size, np.int32), empty(N, np.uint8))


# --- threads ---------------------------------------------------------------------------
# the parallel region calls these as opaque functions (bodies inlined into prange gave
# wrong forces with numba 0.68); each works on one strip
@numba.njit(inline="always")
def _entries_forces(k, p, nbr, row_of, cl, kap, vp, wp, out, lo, hi, friction, rotation,
                    damping):
    """Phases 1 and 2 of rows lo..hi-1: :func:`_touching` and :func:`_pairs` on views
    of their list entries (loops from a constant 0: with a start known only at run time
    the two loops are 15-20 % slower)."""
    e0, e1 = k.start[lo], k.start[hi]
    nbr_b, row_b, cl_b, kap_b = nbr[e0:e1], row_of[e0:e1], cl[e0:e1], kap[e0:e1]
    c = _touching(k.pos, k.radii, nbr_b, row_b, kap_b, 0, e1 - e0, cl_b)
    return _pairs(k.pos, k.radii, p, nbr_b, row_b, cl_b, 0, c, kap_b, vp, wp, out, friction,
                  rotation, damping)


@numba.njit(inline="always")
def _part(f, lo, hi):
    """Rows lo..hi-1 of the :class:`_Rows` f (slices of the flat views: no reshape)."""
    a, b = 2 * lo, 2 * hi
    return _Rows(f.pos[a:b], f.vel[a:b], f.spin[lo:hi], f.acc[a:b], f.ang[lo:hi],
                 f.accp[a:b], f.angp[lo:hi], f.radii[lo:hi], f.inv_m[lo:hi], f.inv_I[lo:hi],
                 f.ref[a:b], f.vp[a:b], f.wp[lo:hi])


@numba.njit(inline="always")
def _sweep(k, f, p, nbr, row_of, cl, kap, vp, wp, out, outf, marks, lo, hi, h, drift, use_vel,
           friction, rotation, damping, block):
    """Phases 1, 2 and 3 of a step for rows lo..hi-1, ``block`` rows at a time, so that
    a block's arrays are still in the cache for its phase 3.

    The same step, bit for bit: a row's sums get shares only from rows it lists and rows
    that list it, and the half list gives the latter lower indices; so when phases 1 and 2
    have passed row r, its sums are complete in the same order, and the rows phase 3 then
    moves are never read again in this step (a row reads only partners of higher index).
    Returns (status, i, j, worst, d2max, move_bad, move_status, kick_bad) of
    :func:`_pairs` and :func:`_finish_rows` together (the first failure of each check
    in row order)."""
    st, bi, bj, worst = OK, -1, -1, 0.0
    d2max, mbad, mwhy, kbad = 0.0, -1, OK, -1
    for r0 in range(lo, hi, block):
        r1 = min(r0 + block, hi)
        s, i, j, w = _entries_forces(k, p, nbr, row_of, cl, kap, vp, wp, out, r0, r1,
                                     friction, rotation, damping)
        worst = max(worst, w)
        if st == OK and s != OK:
            st, bi, bj = s, i, j
        d2, mb, mw, kb = _finish_rows(_part(f, r0, r1), p, outf[3 * r0:3 * r1], marks[r0:r1],
                                      h, drift, use_vel, rotation)
        d2max = max(d2max, d2)
        if mbad < 0 and mb >= 0:
            mbad, mwhy = mb + r0, mw
        if kbad < 0 and kb >= 0:
            kbad = kb + r0
    return st, bi, bj, worst, d2max, mbad, mwhy, kbad


@numba.njit(**_JIT)
def _strip_forces(k, f, p, nbr, row_of, cl, kap, vp, wp, forces, marks, t, lo, s, e, hi, h,
                  drift, use_vel, friction, rotation, damping, block):
    """The first parallel region, strip t (rows lo..hi-1): phases 1 and 2 of all its
    rows, and phase 3 (:func:`_sweep`) of the rows s..e-1 that no other strip lists
    (rows lo..s-1 and e..hi-1 hold all that are listed, :func:`_split`): their sums are
    complete in ``forces[t]``, and no other strip reads them. Returns :func:`_sweep`'s
    results."""
    # compiled per value of the flags, so that unused terms are removed (+30 %)
    numba.literally(friction)
    numba.literally(rotation)
    numba.literally(damping)
    numba.literally(use_vel)
    out = forces[t]
    st, bi, bj, worst = _entries_forces(k, p, nbr, row_of, cl, kap, vp, wp, out, lo, s,
                                        friction, rotation, damping)
    st2, bi2, bj2, w2, d2, mb, mw, kb = _sweep(
        k, f, p, nbr, row_of, cl, kap, vp, wp, out, flat(out[:p.n]), marks, s, e, h,
        drift, use_vel, friction, rotation, damping, block)
    st3, bi3, bj3, w3 = _entries_forces(k, p, nbr, row_of, cl, kap, vp, wp, out, e, hi,
                                        friction, rotation, damping)
    if st == OK:
        st, bi, bj = (st2, bi2, bj2) if st2 != OK else (st3, bi3, bj3)
    return st, bi, bj, max(worst, w2, w3), d2, mb, mw, kb


@numba.njit(**_JIT)
def _strip_finish(f, p, t, lo, s, e, hi, forces, recv, rows, marks, h, drift, use_vel,
                  rotation):
    """The second parallel region, strip t: the shares that earlier strips u < t added
    to its rows ``rows[recv[t]:recv[t + 1]]`` moved into ``forces[t]`` in strip order,
    then :func:`_finish_rows` of rows lo..s-1 and e..hi-1. Returns the results of both
    (:func:`_finish_rows`', with list rows)."""
    numba.literally(use_vel)
    numba.literally(rotation)
    out = forces[t]
    for r in range(recv[t], recv[t + 1]):
        i = rows[r]
        for u in range(t):
            out[i, 0] += forces[u, i, 0]
            out[i, 1] += forces[u, i, 1]
            out[i, 2] += forces[u, i, 2]
            forces[u, i, 0] = 0.0
            forces[u, i, 1] = 0.0
            forces[u, i, 2] = 0.0
    outf = flat(out[:p.n])
    d2a, mba, mwa, kba = _finish_rows(_part(f, lo, s), p, outf[3 * lo:3 * s], marks[lo:s],
                                      h, drift, use_vel, rotation)
    d2b, mbb, mwb, kbb = _finish_rows(_part(f, e, hi), p, outf[3 * e:3 * hi], marks[e:hi],
                                      h, drift, use_vel, rotation)
    return (d2a, (mba + lo if mba >= 0 else mba), mwa, (kba + lo if kba >= 0 else kba),
            d2b, (mbb + e if mbb >= 0 else mbb), mwb, (kbb + e if kbb >= 0 else kbb))


@numba.njit(cache=True)
def _split(bounds, recv, rows):
    """Per strip t, rows ``se[t, 0]``..``se[t, 1] - 1`` that no list entry of another
    strip names (:func:`_receivers`): all such rows lie below the strip's middle row
    or at or above it, so the named ones lie at its ends (a few columns: in practice
    the strip's first columns and, in the last strip, the last, named across the
    period). Returns se."""
    T = bounds.size - 1
    se = empty((T, 2), np.int64)
    for t in range(T):
        lo, hi = bounds[t], bounds[t + 1]
        mid = (lo + hi) // 2
        s, e = lo, hi
        for r in range(recv[t], recv[t + 1]):
            i = rows[r]
            if i < mid:
                s = max(s, i + 1)
            else:
                e = min(e, i)
        se[t, 0] = s
        se[t, 1] = e
    return se


@numba.njit(cache=True)
def _receivers(start, nbr, bounds, n):
    """The rows that list entries of earlier strips name (their shares lie in those
    strips' accumulators), per strip: rows ``rows[recv[t]:recv[t + 1]]`` of strip t,
    ascending. Returns (recv, rows)."""
    T = bounds.size - 1
    mark = zeros(n, np.bool_)
    for u in range(T):
        for m in range(start[bounds[u]], start[bounds[u + 1]]):
            j = nbr[m]
            if j < n and j >= bounds[u + 1]:
                mark[j] = True
    recv = zeros(T + 1, np.int64)
    rows = empty(np.int64(mark.sum()), np.int64)
    c = 0
    for t in range(T):
        recv[t] = c
        for i in range(bounds[t], bounds[t + 1]):
            if mark[i]:
                rows[c] = i
                c += 1
    recv[T] = c
    return recv, rows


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
    ``threads >= 2`` compiles the parallel kernel (see the module docstring), whose
    strips step ``p.block`` rows at a time (:func:`_sweep`; any block gives the same bits).
    """
    friction, rotation, damping = bool(friction), bool(rotation), bool(damping)
    threads = int(threads)
    # (compiled closures with the flags as constants: called from Python with plain bools,
    # a numba.literally function re-runs its typing at every call, 1.25 s a call)
    if threads <= 1:
        @numba.njit(**_JIT, no_cfunc_wrapper=True)
        def advance_serial(k, p, nbr, built, nsteps):
            """The serial stepping loop: the three phases a step."""
            use_vel = damping or friction
            n = p.n
            h = 0.5 * p.dt if nsteps > 0 else 0.0
            vp, wp, forces, row_of, cl, marks = _scratch(k.pos.shape[0], nbr.size)
            kap, row_of, cl = _entries(k.pos, k.radii, k.start, p, nbr, row_of, cl)
            lim2 = 0.25 * p.skin * p.skin  # (x ** 2 compiles numba's integer power: 0.2 s)
            n_builds = 0
            worst = 0.0
            f = _rows(k, vp, wp, n)
            out = flat(forces[0][:n])  # (phase 3's view of the sums)
            # the first kick, drift and prediction (from the state's accelerations)
            need = not built
            max_disp = 0.0
            bad, why = -1, OK
            if nsteps > 0:
                d2max, bad, why = _drift(f, p, h, use_vel, rotation)
                if not need:
                    max_disp = d2max
                    need = d2max > lim2
            if bad >= 0:
                return why, 1, 0, nbr, 0.0, bad, -1, 0.0
            status, bad_i, bad_j, done = OK, -1, -1, 0
            for step in range(1 if nsteps > 0 else 0, nsteps + 1):
                # the list is rebuilt before any sphere has moved skin/2
                if need:
                    nbr = _rebuild(k, p, nbr, vp, wp)
                    n_builds += 1
                    kap, row_of, cl = _entries(k.pos, k.radii, k.start, p, nbr, row_of, cl)
                if step == 0 and use_vel:  # the forces of the given state
                    _copy_velocities(k.vel, k.spin, vp, wp, n, rotation)
                c = _touching(k.pos, k.radii, nbr, row_of, kap, 0, k.start[n], cl)
                st, bi, bj, wv = _pairs(k.pos, k.radii, p, nbr, row_of, cl, 0, c, kap, vp, wp,
                                        forces[0], friction, rotation, damping)
                d2max, mbad, mwhy, kbad = _finish_rows(f, p, out, marks, h, step < nsteps, use_vel,
                                                       rotation)
                worst = wv if wv > worst else worst
                status, bad_i, bad_j, done = _outcome(step, st, bi, bj, kbad, mbad, mwhy)
                if status != OK:
                    break
                if not need and d2max > max_disp:
                    max_disp = d2max
                need = d2max > lim2
            return status, done, n_builds, nbr, np.sqrt(max_disp), bad_i, bad_j, worst

        return advance_serial

    @numba.njit(**_JIT, no_cfunc_wrapper=True, parallel=True)
    def advance_parallel(k, p, nbr, built, nsteps):
        """The stepping loop over ``threads`` strips: per step one parallel region for
        phases 1 and 2 of the strips (and phase 3 of their unlisted rows), one for the
        phase 3 of the rest."""
        use_vel = damping or friction
        n = p.n
        h = 0.5 * p.dt if nsteps > 0 else 0.0
        T = threads
        block = p.block
        if block < 1:  # (a range with a step < 1 would finish no fused row)
            raise ValueError("Params.block = " + str(block)
                             + " is invalid: must be an integer >= 1")
        N = k.pos.shape[0]
        vp, wp, forces = np.zeros((N, 2)), np.zeros(N), np.zeros((T, N, 3))
        row_of, cl = np.empty(nbr.size, dtype=np.int32), np.empty(nbr.size, dtype=np.int32)
        marks = np.empty(N, dtype=np.uint8)
        bounds = empty(T + 1, np.int64)
        for t in range(T + 1):
            bounds[t] = (t * n) // T
        res = zeros((T, 16), np.float64)  # per strip: the results of its phases
        kap, row_of, cl = _entries(k.pos, k.radii, k.start, p, nbr, row_of, cl)
        recv, rows = _receivers(k.start, nbr, bounds, n)
        se = _split(bounds, recv, rows)
        lim2 = 0.25 * p.skin * p.skin
        n_builds = 0
        worst = 0.0
        f = _rows(k, vp, wp, n)
        # the first kick, drift and prediction (from the state's accelerations)
        need = not built
        max_disp = 0.0
        bad, why = -1, OK
        if nsteps > 0:
            d2max, bad, why = _drift(f, p, h, use_vel, rotation)
            if not need:
                max_disp = d2max
                need = d2max > lim2
        if bad >= 0:
            return why, 1, 0, nbr, 0.0, bad, -1, 0.0
        status, bad_i, bad_j, done = OK, -1, -1, 0
        for step in range(1 if nsteps > 0 else 0, nsteps + 1):
            if need:
                nbr = _rebuild(k, p, nbr, vp, wp)
                n_builds += 1
                kap, row_of, cl = _entries(k.pos, k.radii, k.start, p, nbr, row_of, cl)
                recv, rows = _receivers(k.start, nbr, bounds, n)
                se = _split(bounds, recv, rows)
            if step == 0 and use_vel:
                _copy_velocities(k.vel, k.spin, vp, wp, n, rotation)
            drift = step < nsteps
            for t in numba.prange(T):
                a0, a1, a2, a3, a4, a5, a6, a7 = _strip_forces(
                    k, f, p, nbr, row_of, cl, kap, vp, wp, forces, marks, t, bounds[t], se[t, 0],
                    se[t, 1], bounds[t + 1], h, drift, use_vel, friction, rotation, damping, block)
                res[t, 0], res[t, 1], res[t, 2], res[t, 3] = a0, a1, a2, a3
                res[t, 4], res[t, 5], res[t, 6], res[t, 7] = a4, a5, a6, a7
            for t in numba.prange(T):
                # (a strip's rows get shares from rows of their own and earlier strips only)
                b0, b1, b2, b3, b4, b5, b6, b7 = _strip_finish(
                    f, p, t, bounds[t], se[t, 0], se[t, 1], bounds[t + 1], forces, recv, rows,
                    marks, h, drift, use_vel, rotation)
                res[t, 8], res[t, 9], res[t, 10], res[t, 11] = b0, b1, b2, b3
                res[t, 12], res[t, 13], res[t, 14], res[t, 15] = b4, b5, b6, b7
            # strips in row order, and in a strip its first rows, the middle (res[t, 4:8])
            # and its last rows: the first failure of each check is the serial kernel's
            st, bi, bj, d2max, mbad, mwhy, kbad = OK, -1, -1, 0.0, -1, OK, -1
            for t in range(T):
                worst = max(worst, res[t, 3])
                if st == OK and res[t, 0] != OK:
                    st, bi, bj = int(res[t, 0]), int(res[t, 1]), int(res[t, 2])
                for q in (8, 4, 12):
                    d2max = max(d2max, res[t, q])
                    if mbad < 0 and res[t, q + 1] >= 0:
                        mbad, mwhy = int(res[t, q + 1]), int(res[t, q + 2])
                    if kbad < 0 and res[t, q + 3] >= 0:
                        kbad = int(res[t, q + 3])
            status, bad_i, bad_j, done = _outcome(step, st, bi, bj, kbad, mbad, mwhy)
            if status != OK:
                break
            if not need and d2max > max_disp:
                max_disp = d2max
            need = d2max > lim2
        return status, done, n_builds, nbr, np.sqrt(max_disp), bad_i, bad_j, worst

    return advance_parallel
