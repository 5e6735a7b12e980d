"""DEM behaviour that the mutation run found untested (docs/mutation.md).

Neighbour lists near cell edges and across the periodic seam (a pair inside the skin is
in the first list), a stale list in a long run (against one rebuilt every step), the
number of rebuilds for a known motion, absolute values of observables (a known lattice
-> known solid fraction, a known velocity field -> known temperature, hand-worked
energies). Only public APIs: collide.dem.Scene / initial_state / advance / observables.
"""

import dataclasses
import math

import numpy as np
import pytest

from collide import contact, dem, material
from collide.collision import restitution
from collide.dem import Scene, advance, initial_state, suggest_timestep

from _dem import across_strips, pushed_into_nearest

CHUTE = material("chute")


def gas(pos, vel, radii, length, **kw):
    """Free spheres, no base, no gravity, no friction: only normal contacts."""
    kw = dict(dict(mu=0.0, gravity=0.0, friction=False, rotation=False, damping=True), **kw)
    return Scene(positions=pos, radii=radii, base_positions=np.zeros((0, 2)), base_radii=[],
                 length=length, material=CHUTE, velocities=vel, **kw)


def run_pair(scene, nsteps, dt):
    state = advance(scene, initial_state(scene), nsteps, dt)
    return np.array(state.velocities)


# --- the first list holds every pair inside the skin, wherever the cell edges fall ---------
RB, RS, SKIN, V = 0.02, 0.01, 0.004, 1.0
DIRECTIONS = {"x": (1.0, 0.0), "y": (0.0, 1.0), "diagonal": (math.sqrt(0.5), math.sqrt(0.5))}


@pytest.mark.parametrize("direction", sorted(DIRECTIONS))
def test_pair_inside_the_skin_is_listed_at_every_cell_offset(direction):
    """Two big spheres 0.9 skin apart approach head-on; each moves 0.45 skin < skin/2 before
    they touch, so the contact must come from the first list. The pair's midpoint is swept
    across a cell (cells are 2 R_max + skin wide) and across the periodic seam; small
    spheres far away set the grid's origin in y. Reference: the same run with skin = 0
    (rebuilt every step), and the two-body restitution e(b) of the library."""
    n = np.array(DIRECTIONS[direction])
    L = 0.44  # 10 cells of 2 RB + SKIN
    cell = 2 * RB + SKIN
    d = 2 * RB + 0.9 * SKIN
    filler = [[0.05, 0.01], [0.3, 0.012]]
    for k, off in enumerate(np.linspace(0.0, cell, 7)[:-1].tolist() + [L - 0.001]):
        mid = np.array([0.2 + off if off < L - 0.01 else off, 0.2 + 0.37 * off])
        pos = [mid - 0.5 * d * n, mid + 0.5 * d * n] + filler
        vel = [V * n, -V * n, [0.0, 0.0], [0.0, 0.0]]
        s = gas(pos, vel, [RB, RB, RS, RS], L, skin=SKIN, impact_speed=2 * V)
        dt = suggest_timestep(s)
        steps = int((0.45 * SKIN / V + 3 * dem.collision_time(s)) / dt)
        got = run_pair(s, steps, dt)
        ref = run_pair(s.replace(skin=0.0), steps, dt)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * V, err_msg=f"offset {k}")
        v_rel = float((got[1] - got[0]) @ n)  # separating after the collision
        kappa = 2 / 3 * CHUTE.Y / (1 - CHUTE.nu**2) * math.sqrt(RB / 2)  # E* = Y/(2(1-nu^2))
        m = 4 / 3 * math.pi * CHUTE.rho * RB**3
        b = 1.5 * 1.25**0.6 * CHUTE.A * (kappa / (m / 2)) ** 0.4 * (2 * V) ** 0.2
        assert v_rel == pytest.approx(restitution(b) * 2 * V, rel=2e-3), f"offset {k}"


# --- a long run with the default skin against one rebuilt every step -----------------------
def ring(n=10, R=0.01, seed=3, damping=False):
    """Spheres on a line in a periodic ring (y equal: the motion stays one-dimensional, so
    rounding does not grow chaotically), random velocities of zero mean."""
    rng = np.random.default_rng(seed)
    L = n * 3.2 * R
    x = (np.arange(n) + 0.5) * L / n + rng.uniform(-0.5, 0.5, n) * R
    v = rng.normal(0.0, 1.0, n)
    v -= v.mean()
    pos = np.column_stack([x, np.full(n, 0.1)])
    vel = np.column_stack([v, np.zeros(n)])
    return gas(pos, vel, np.full(n, R), L, impact_speed=2 * float(np.abs(v).max()),
               damping=damping)


@pytest.mark.parametrize("damping", [False, True])
def test_long_run_default_skin_equals_rebuild_every_step(damping):
    s = ring(damping=damping)
    dt = suggest_timestep(s)
    stats, stats0 = {}, {}
    nsteps = 6000  # ~ 120 collision times: every sphere meets its neighbours many times
    a = advance(s, initial_state(s), nsteps, dt, stats=stats)
    b = advance(s.replace(skin=0.0), initial_state(s), nsteps, dt, stats=stats0)
    assert stats0["n_builds"] >= nsteps  # the reference really rebuilt every step
    assert 10 < stats["n_builds"] < nsteps / 5  # and the default list was reused
    np.testing.assert_allclose(a.velocities, b.velocities, rtol=0, atol=1e-8)
    dx = dem.space.periodic_dx_array(a.positions[:, 0] - b.positions[:, 0], s.length)
    np.testing.assert_allclose(dx, 0.0, atol=1e-10)
    if not damping:  # elastic: the kinetic energy comes back after every collision
        e0 = sum(dem.kinetic_energy(s, initial_state(s)))
        e1 = sum(dem.kinetic_energy(s, a)) + dem.simulate.elastic_energy(s, a)
        assert e1 == pytest.approx(e0, rel=1e-4)


@pytest.mark.parametrize("threads", [1, 2])
def test_rebuilds_of_a_sphere_in_uniform_motion(threads):
    """One sphere at speed v: the list must be rebuilt before it has moved skin/2 since the
    last build, and need not be earlier: at the first step whose move exceeds skin/2, every
    k = floor(skin / (2 v dt)) + 1 steps after the first build (a companion far away at
    rest keeps the box legal). At most one extra build is allowed. The first build is
    made by ``initial_state`` (the list travels in the state), so ``advance`` itself
    counts the rebuilds after it. ``max_displacement`` is the trigger, k v dt. Serial
    and on 2 threads (the two stepping loops keep these counts each)."""
    v, skin = 0.7, 0.002
    s = gas([[0.1, 0.1], [0.1, 0.4]], [[v, 0.0], [0.0, 0.0]], [0.01, 0.01], 1.0, skin=skin,
            impact_speed=1.0)
    dt = 1e-4
    for nsteps in (50, 333):
        stats = {}
        st = advance(s, initial_state(s), nsteps, dt, stats=stats, threads=threads)
        moved = v * nsteps * dt
        k = math.floor(0.5 * skin / (v * dt)) + 1
        lazy = 1 + (nsteps - 1) // k
        assert lazy - 1 <= stats["n_builds"] <= lazy
        assert st.positions[0, 0] == pytest.approx(0.1 + moved, rel=1e-12)
        # the largest move since a build, the one that triggers each rebuild included:
        # k steps, every build interval alike (not only the last one's)
        assert stats["max_displacement"] == pytest.approx(k * v * dt, rel=1e-9)
        assert stats["max_displacement"] <= 0.5 * skin + v * dt


# --- absolute values of observables ---------------------------------------------------------
def test_solid_fraction_of_square_and_hexagonal_lattices():
    """Rows of touching discs: square stacking -> pi/4, hexagonal -> pi/(2 sqrt 3) in the
    interior, counted over bins one row spacing high."""
    R, L, rows = 0.01, 0.2, 6
    per_row = int(round(L / (2 * R)))
    for spacing, shift, phi_want in ((2 * R, 0.0, math.pi / 4),
                                     (math.sqrt(3) * R, R, math.pi / (2 * math.sqrt(3)))):
        pos = [[(k + 0.5) * 2 * R + (shift if r % 2 else 0.0), (r + 0.5) * spacing]
               for r in range(rows) for k in range(per_row)]
        z, phi = dem.density_profile(np.array(pos), np.full(len(pos), R), L, 0.0,
                                     bin_width=spacing, height=rows * spacing)
        np.testing.assert_allclose(z, (np.arange(rows) + 0.5) * spacing, rtol=1e-12)
        # square: each disc fills exactly its own bin; hexagonal: a disc reaches the
        # neighbouring bins only, so every bin with rows on both sides holds one row's area
        inner = phi if shift == 0.0 else phi[1:-1]
        np.testing.assert_allclose(inner, phi_want, rtol=1e-12)
    # a single disc: the profile integrates to its area, centred on the disc
    z, phi = dem.density_profile([[0.05, 0.3]], [0.02], 0.5, 0.1, bin_width=0.001, height=0.4)
    assert float(np.sum(phi) * 0.5 * 0.001) == pytest.approx(math.pi * 0.02**2, rel=1e-12)
    assert float(np.sum(z * phi) / np.sum(phi)) == pytest.approx(0.2, rel=1e-9)


def test_granular_temperature_of_a_known_field():
    """Shear u(y) = (gamma y, 0) plus fluctuations of known size about each strip's
    mass-weighted mean: T = sum m |v - u|^2 / (2 sum m)."""
    rng = np.random.default_rng(0)
    w, c, gamma = 0.01, 0.3, 5.0
    pos, vel, m = [], [], []
    want_num, want_den = 0.0, 0.0
    for strip in range(8):
        y = (strip + 0.5) * w
        u = np.array([gamma * y, 0.0])
        m1, m2 = rng.uniform(1.0, 3.0, 2)
        d = rng.normal(size=2)
        d *= c / np.linalg.norm(d)
        # m1 d1 + m2 d2 = 0: the strip's mean velocity is u exactly
        pos += [[0.1 * strip, y - 0.2 * w], [0.1 * strip + 0.05, y + 0.2 * w]]
        vel += [u + d, u - d * m1 / m2]
        m += [m1, m2]
        want_num += m1 * c**2 + m2 * (c * m1 / m2) ** 2
        want_den += m1 + m2
    T = dem.granular_temperature(np.array(pos), np.array(vel), np.array(m), 0.0, bin_width=w)
    assert T == pytest.approx(want_num / (2 * want_den), rel=1e-12)
    # a uniform flow has no temperature; a uniform shift of all velocities changes nothing
    assert dem.granular_temperature(np.array(pos), np.tile([2.0, -1.0], (16, 1)), np.array(m),
                                    0.0, bin_width=w) == pytest.approx(0.0, abs=1e-12)


def test_energies_hand_worked():
    """E_kin = sum m v^2/2 + (2/5) m R^2 w^2/2, m = (4/3) pi rho R^3; Hertz energy
    (2/5) kappa xi^(5/2) of one overlap; gravity potential -m g.r."""
    R1, R2, xi = 0.01, 0.02, 1e-4
    pos = [[0.3, 0.2], [0.3 + R1 + R2 - xi, 0.2]]
    vel = [[0.5, -0.2], [0.0, 1.5]]
    spins = [3.0, -7.0]
    s = Scene(positions=pos, radii=[R1, R2], base_positions=np.zeros((0, 2)), base_radii=[],
              length=1.0, material=CHUTE, velocities=vel, spins=spins, slope_deg=20.0)
    st = initial_state(s)
    m = [4 / 3 * math.pi * CHUTE.rho * r**3 for r in (R1, R2)]
    trans = 0.5 * sum(mk * (v[0] ** 2 + v[1] ** 2) for mk, v in zip(m, vel))
    rot = 0.5 * sum(0.4 * mk * r**2 * w**2 for mk, r, w in zip(m, (R1, R2), spins))
    got_t, got_r = dem.kinetic_energy(s, st)
    assert got_t == pytest.approx(trans, rel=1e-14)
    assert got_r == pytest.approx(rot, rel=1e-14)
    kappa = 2 / 3 * CHUTE.Y / (1 - CHUTE.nu**2) * math.sqrt(R1 * R2 / (R1 + R2))
    assert dem.simulate.elastic_energy(s, st) == pytest.approx(0.4 * kappa * xi**2.5, rel=1e-9)
    g = 9.81 * np.array([math.sin(math.radians(20)), -math.cos(math.radians(20))])
    grav = -sum(mk * float(np.dot(p, g)) for mk, p in zip(m, pos))
    assert dem.total_energy(s, st) == pytest.approx(trans + rot + 0.4 * kappa * xi**2.5 + grav,
                                                    rel=1e-12)
    # the initial accelerations: Hertz + damping force along n (gamma_t = 0: no tangential
    # force) + gravity; dxi/dt = (v_1 - v_2).n = 0.5 m/s with n from 1 to 2 along +x
    fn = kappa * xi**1.5
    xd = vel[0][0] - vel[1][0]
    fn_d = max(0.0, fn + 1.5 * CHUTE.A * kappa * math.sqrt(xi) * xd)
    want_a0 = np.array([-fn_d / m[0], 0.0]) + g
    np.testing.assert_allclose(st.accelerations[0], want_a0, rtol=1e-9)
    np.testing.assert_allclose(st.accelerations[1], np.array([fn_d / m[1], 0.0]) + g, rtol=1e-9)


def test_collision_time_and_suggested_step_hand_worked():
    """tau_c = tau_c(b) tau_0 for two of the smallest spheres (a base sphere counts) at the
    impact speed (eqs. 6-7), from the mpmath reference; the step is tau_c / k with k the
    documented default ``STEPS_PER_COLLISION`` (from the target error in e)."""
    from collide.reference import reference

    s = dem.chute_scene(n_particles=30, length=2.0, seed=1, impact_speed=0.8)
    r = float(min(s.radii.min(), s.base_radii.min()))
    kappa = 2 / 3 * CHUTE.Y / (1 - CHUTE.nu**2) * math.sqrt(r / 2)
    m_eff = 0.5 * 4 / 3 * math.pi * CHUTE.rho * r**3
    g = 0.8
    b = 1.5 * 1.25**0.6 * CHUTE.A * (kappa / m_eff) ** 0.4 * g**0.2
    tau_c = float(reference(b, geometric=False).duration_force) * (1.25 * m_eff / kappa) ** 0.4 \
        * g**-0.2
    assert dem.collision_time(s) == pytest.approx(tau_c, rel=1e-10)
    assert suggest_timestep(s) == pytest.approx(tau_c / dem.simulate.STEPS_PER_COLLISION,
                                                rel=1e-10)
    # without damping: the elastic duration
    s0 = s.replace(damping=False)
    tau_e = float(reference(0.0, geometric=False).duration_force) * (1.25 * m_eff / kappa) ** 0.4 \
        * g**-0.2
    assert dem.collision_time(s0) == pytest.approx(tau_e, rel=1e-10)


def test_initial_angular_accelerations_of_a_sliding_contact():
    """Two overlapping spheres with relative tangential motion: torque a_i F_t with
    F_t = -sign(v_t) min(gamma_t |v_t|, mu F_n), a_i = R_i - xi/2, I = (2/5) m R^2."""
    R1, R2, xi, mu, gamma_t = 0.01, 0.02, 1e-4, 0.3, 50.0
    pos = [[0.3, 0.2], [0.3 + R1 + R2 - xi, 0.2]]  # n = +x, t = z x n = +y
    vel = [[0.0, 0.4], [0.0, -0.1]]
    spins = [2.0, 5.0]
    s = Scene(positions=pos, radii=[R1, R2], base_positions=np.zeros((0, 2)), base_radii=[],
              length=1.0, material=CHUTE, velocities=vel, spins=spins, gravity=0.0, mu=mu,
              gamma_t=gamma_t, damping=False)
    st = initial_state(s)
    kappa = 2 / 3 * CHUTE.Y / (1 - CHUTE.nu**2) * math.sqrt(R1 * R2 / (R1 + R2))
    fn = kappa * xi**1.5
    a1, a2 = R1 - xi / 2, R2 - xi / 2
    vt = (vel[0][1] - vel[1][1]) + spins[0] * a1 + spins[1] * a2
    ft = -math.copysign(1.0, vt) * min(gamma_t * abs(vt), mu * fn)
    m = [4 / 3 * math.pi * CHUTE.rho * r**3 for r in (R1, R2)]
    inertia = [0.4 * mk * r**2 for mk, r in zip(m, (R1, R2))]
    np.testing.assert_allclose(st.angular_accelerations,
                               [a1 * ft / inertia[0], a2 * ft / inertia[1]], rtol=1e-9)
    np.testing.assert_allclose(st.accelerations[0], [-fn / m[0], ft / m[0]], rtol=1e-9)
    np.testing.assert_allclose(st.accelerations[1], [fn / m[1], -ft / m[1]], rtol=1e-9)


# --- session 6: survivors of the mutation run on the current code (docs/mutation.md) -------
def brute_rows(pos, radii, n, length, skin):
    """Row i's partners j > i closer than R_i + R_j + skin (minimum image), sorted."""
    d = pos[None, :, :] - pos[:n, None, :]
    d[..., 0] -= length * np.round(d[..., 0] / length)
    close = np.hypot(d[..., 0], d[..., 1]) < radii[:n, None] + radii[None, :] + skin
    return [[int(j) for j in np.nonzero(close[i])[0] if j > i] for i in range(n)]


@pytest.mark.parametrize("columns", [2, 3, 4, 6])
def test_build_verlet_rows_against_brute_force(columns):
    """build_verlet lists row i's partners in the caller's numbering (no reordering), each
    once: its rows against a brute-force O(N^2) list, as multisets, for 2, 3, 4 and 6 cell
    columns (3 is where the searched columns ix-1, ix, ix+1 wrap onto each other)."""
    from collide.dem.neighbours import build_verlet

    rng = np.random.default_rng(7 + columns)
    R, skin = 0.01, 0.004
    length = (columns + 0.5) * (2 * R + skin)  # cells of at least 2 R_max + skin
    n, n_base = 30, 6
    radii = np.concatenate([rng.uniform(0.5, 1.0, n) * R, np.full(n_base, R)])
    pos = np.column_stack([rng.uniform(0, length, n + n_base), rng.uniform(0, 0.1, n + n_base)])
    start = np.empty(n + 1, dtype=np.int64)
    nbr = np.empty(20 * n, dtype=np.int64)
    count = build_verlet(pos.copy(), radii, n, length, skin, 4 * (n + n_base) + 16, start, nbr)
    assert count <= nbr.size and start[n] == count
    want = brute_rows(pos, radii, n, length, skin)
    got = [sorted(int(j) for j in nbr[start[i]:start[i + 1]]) for i in range(n)]
    assert got == want
    assert sum(map(len, want)) > n  # the sets are not trivial


@pytest.mark.parametrize("x_mid", [0.0, 1 / 3, 2 / 3])
def test_contact_force_across_each_edge_of_three_cells(x_mid):
    """A chute three cells long: a touching pair straddling each cell edge (the periodic
    seam among them) feels the Hertz force kappa xi^(3/2) once (collide.contact's law,
    checked against eq. 2 in tests/test_symbolic.py); counted twice if the list held the
    pair twice."""
    R, skin, xi = 0.01, 0.004, 1e-4
    length = 3.5 * (2 * R + skin)
    x0 = x_mid * length
    pos = [[(x0 - 0.5 * (2 * R - xi)) % length, 0.2], [(x0 + 0.5 * (2 * R - xi)) % length, 0.2],
           [(x0 + 0.5 * length) % length, 0.05]]  # a third sphere, far from both
    s = gas(pos, np.zeros((3, 2)), [R, R, R], length, skin=skin, damping=False,
            impact_speed=1.0)
    force, _ = dem.simulate.contact_forces(s, s.positions)
    kappa = contact.hertz_kappa(CHUTE.Y, CHUTE.nu, CHUTE.Y, CHUTE.nu,
                                contact.effective_radius(R, R))
    fn = contact.normal_force(xi, 0.0, kappa, 0.0)
    np.testing.assert_allclose(force, [[-fn, 0.0], [fn, 0.0], [0.0, 0.0]], rtol=1e-9,
                               atol=1e-9 * fn)


def test_a_state_from_a_scene_of_another_skin_gets_a_new_list():
    """A state whose list was built for a much smaller skin, advanced in a scene with the
    default one: its list cannot hold a pair that is 0.9 skin apart and closing, so it must
    be rebuilt; the run must equal the one from the scene's own initial state. A state whose
    list is of the scene's skin is reused (no build in a step of small motion)."""
    R, skin, V = 0.02, 0.004, 1.0
    d = 2 * R + 0.9 * skin
    pos = [[0.2, 0.2], [0.2 + d, 0.2], [0.05, 0.01]]
    vel = [[V, 0.0], [-V, 0.0], [0.0, 0.0]]
    big = gas(pos, vel, [R, R, 0.01], 0.44, skin=skin, impact_speed=2 * V)
    tiny = big.replace(skin=1e-3 * skin)
    dt = suggest_timestep(big)
    steps = int((0.45 * skin / V + 3 * dem.collision_time(big)) / dt)
    ref = advance(big, initial_state(big), steps, dt)
    got = advance(big, initial_state(tiny), steps, dt)
    np.testing.assert_allclose(got.velocities, ref.velocities, rtol=0, atol=1e-12 * V)
    assert float(ref.velocities[1, 0] - ref.velocities[0, 0]) > 0.5 * V  # they collided
    stats = {}
    advance(big, initial_state(big), 1, dt, stats=stats)
    assert stats["n_builds"] == 0


def test_too_many_spheres_for_the_32_bit_list_at_the_bound():
    """The kernel's list is int32 with room for 32 entries per sphere: 2^31 / 32 =
    67108864 spheres (mobile + base) are allowed, one more is refused naming n. (A stand-in
    scene: the check comes before anything else is read from it.)"""
    from types import SimpleNamespace

    from collide.errors import InputError

    bound = 2**31 // 32
    with pytest.raises(InputError, match=f"n = {bound + 1} spheres is invalid"):
        dem.simulate._kernel(SimpleNamespace(n=bound - 9, n_base=10), None, None)
    with pytest.raises(AttributeError):  # past the check: the stand-in has no more fields
        dem.simulate._kernel(SimpleNamespace(n=bound - 10, n_base=10), None, None)


@pytest.mark.parametrize("threads", [1, 2])
def test_kernel_with_no_steps_only_evaluates_the_forces(threads):
    """The kernel's contract for nsteps = 0 (``make_advance``): build the list and set the
    accelerations, move nothing and kick no velocity, whatever dt the parameters carry
    (collide's own callers pass dt = 0). Against initial_state's accelerations (dt = 0)
    and the given velocities and spins, in the list's order."""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s = dem.chute_scene(n_particles=60, length=1.0, seed=3)
    st = initial_state(s)
    k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
    vel, spin, acc_ref = k.vel.copy(), k.spin.copy(), k.acc.copy()
    k.acc[:] = 0.0
    out = K.make_advance(*S._flags(s), threads)(k, S.params(s, suggest_timestep(s)), nbr,
                                                 built, 0)
    assert out[0] == K.OK and out[1] == 0
    np.testing.assert_array_equal(k.vel, vel)
    np.testing.assert_array_equal(k.spin, spin)
    np.testing.assert_allclose(k.acc, acc_ref, rtol=1e-12, atol=1e-12 * np.abs(acc_ref).max())
    assert np.abs(acc_ref[:, 1]).max() > 1.0  # gravity and contacts: not a trivial state


@pytest.mark.parametrize("threads", [2, 3])
def test_threads_name_the_serial_kernels_failing_move(threads):
    """A move that fails in a step's sweep (found in a strip's phase 3, not at the call's
    start) names the sphere the serial kernel names, also in a later strip: a mutant that
    subtracted the strip's first row from the failing row, instead of adding it,
    survived the suite (its failing moves all lay in strip 0). Three spheres of the later
    strips are each pushed 0.15 of a radius into their nearest neighbour (max_overlap is
    0.25) and stepped at 25 times the suggested dt, at which the flow itself steps
    cleanly: the call's first drift passes, and the first sweep's repulsion kicks a
    pushed sphere or its neighbour beyond max_overlap of its radius in one step
    ("tunnelling" at the move into step 2)."""
    s = dem.chute_scene(n_particles=90, length=1.2, seed=5)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), 30000, dt)
    advance(s, st, 5, 25 * dt)  # no failure without the pushes
    n, rng, later = s.n, np.random.default_rng(threads), 0
    for trial in range(8):
        # st.order: list row -> the user's sphere; rows from n // threads on: later strips
        bad = st.order[rng.choice(np.arange(n // threads, n), size=3, replace=False)]
        pos = pushed_into_nearest(st.positions, s.radii, bad, 0.15)
        # the pushed spheres and what touches them (their repulsion kicks those too)
        gap = pos[None, :, :] - pos[bad, None, :]
        gap[..., 0] -= s.length * np.round(gap[..., 0] / s.length)  # the periodic image
        d = np.hypot(gap[..., 0], gap[..., 1])
        near = set(np.flatnonzero((d < s.radii[bad, None] + s.radii[None, :]).any(axis=0)))
        start = dataclasses.replace(st, positions=pos).without_list()
        fails = []
        for T in (1, threads):
            with pytest.raises(dem.SimulationError) as info:
                advance(s, start, 5, 25 * dt, threads=T)
            fails.append({key: info.value.failure[key]
                          for key in ("check", "step", "sphere", "partner")})
        assert fails[0]["check"] == "tunnelling" and fails[0]["step"] == st.step + 2
        assert fails[0]["sphere"] in near and fails[0]["partner"] is None
        assert fails[1] == fails[0], (trial, bad)
        # the rows of the failing call's list (built from the same positions)
        order = advance(s, start, 1, 1e-9 * dt).order
        later += int(np.flatnonzero(order == fails[0]["sphere"])[0]) >= n // threads
    assert later >= 4  # most failures lie in a strip whose first row is not 0


@pytest.fixture(scope="module")
def pile():
    """90 spheres settled at rest on a flat base (every sphere in contact), carrying
    the neighbour list."""
    s = dem.chute_scene(n_particles=90, length=1.2, slope_deg=0.0, seed=0)
    dt = suggest_timestep(s)
    return s, dt, advance(s, initial_state(s), 150000, dt)


@pytest.mark.parametrize("threads", [2, 3, 4])
def test_receivers_are_the_rows_partnered_from_another_strip(pile, threads):
    """The threaded kernel merges, into each strip's sums, the shares that earlier strips
    added to its rows: exactly the rows that a row of another strip lists (against a
    brute-force pass over the list). A mutant that also took the strips' own partners
    (and base rows, beyond the array) survived: adding the zeros of the other
    accumulators changes no force."""
    from collide.dem import kernel as K

    s, _, st = pile
    n = s.n
    bounds = np.array([(t * n) // threads for t in range(threads + 1)])
    recv, rows = K._receivers(st.list_start.astype(np.int32), st.list_index.astype(np.int32),
                              bounds, n)
    want = np.flatnonzero(across_strips(st, n, threads))
    assert want.size > 0
    np.testing.assert_array_equal(rows, want)  # ascending, each once
    np.testing.assert_array_equal(recv, np.searchsorted(want, bounds))  # a strip's share


@pytest.mark.parametrize("threads", [2, 3])
@pytest.mark.parametrize("fault", ["move", "kick"])
def test_threads_name_a_failing_first_row_of_a_strip(pile, threads, fault):
    """The first row of each later strip is made to fail in the call's first sweep: its
    inverse mass scaled by 1e12 (its contact force then kicks it beyond max_overlap of
    its radius in one step: "move") or set to inf (its kick is not finite: "kick"). The
    threaded kernel reports the list row the serial kernel reports, that row (a strip
    returns its failing rows local to the strip; a mutant that left a failing local row
    0 untranslated survived: no test had made a strip's first row fail)."""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s, dt, st = pile
    n = s.n
    p = S.params(s, dt)
    for t in range(1, threads):
        r0 = (t * n) // threads
        outs = []
        for T in (1, threads):
            k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
            assert np.hypot(*(k.acc[r0] - [p.gx, p.gy])) > 1.0  # r0 is in contact
            k.inv_m[r0] = np.inf if fault == "kick" else 1e12 * k.inv_m[r0]
            out = K.make_advance(*S._flags(s), T)(k, p, nbr, built, 5)
            outs.append((out[0], out[1], out[2], out[5], out[6]))
        want = (K.NOT_FINITE, 1, 0, r0, -1) if fault == "kick" else (K.TUNNEL, 2, 0, r0, -1)
        assert outs[0] == want, (t, outs)
        assert outs[1] == outs[0], (t, outs)


@pytest.mark.parametrize("threads", [2, 3, 4])
def test_split_leaves_the_rows_listed_across_strips_at_the_ends(pile, threads):
    """kernel._split: in each strip, the rows that no other strip lists and that lie
    between the last such row below the strip's middle and the first at or above it
    (against numpy over the brute-force rows of the test above). Narrower, the fused
    rows would be fewer (the same physics, slower); wider, a row would be finished
    before another strip's share reached it."""
    from collide.dem import kernel as K

    s, _, st = pile
    n = s.n
    bounds = np.array([(t * n) // threads for t in range(threads + 1)])
    listed = np.flatnonzero(across_strips(st, n, threads))
    se = K._split(bounds, *K._receivers(st.list_start.astype(np.int32),
                                         st.list_index.astype(np.int32), bounds, n))
    for t in range(threads):
        lo, hi = bounds[t], bounds[t + 1]
        mid = (lo + hi) // 2
        mine = listed[(listed >= lo) & (listed < hi)]
        below, above = mine[mine < mid], mine[mine >= mid]
        want = (below.max() + 1 if below.size else lo, above.min() if above.size else hi)
        assert tuple(se[t]) == want, (t, se[t], want)
    assert (se[:, 1] - se[:, 0]).sum() >= 0.25 * n  # (this pile has rows to fuse)


@pytest.mark.parametrize("threads", [2, 3])
@pytest.mark.parametrize("faults", [("move", "move"), ("kick", "kick"), ("move", "kick"),
                                    ("kick", "move")])
@pytest.mark.parametrize("where", ["later block", "last rows"])
def test_blocks_name_the_first_failing_row(pile, threads, faults, where):
    """Two rows of the last strip fail in the call's first sweep (the faults of the test
    above): one of its fused rows (kernel._split), and one in a later block of 4 fused
    rows or among the strip's last, listed rows, finished in the second parallel region.
    With blocks of 4 rows and of K.BLOCK (a whole strip), the threaded kernel reports
    what the serial kernel reports: a kick that is not finite before a failing move,
    and the lower row of the two for the same check."""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s, dt, st = pile
    n = s.n
    p = S.params(s, dt)
    k, nbr, _ = S._kernel(s, S.Arrays.of(s), st)
    bounds = np.array([(t * n) // threads for t in range(threads + 1)])
    lo, e = K._split(bounds, *K._receivers(k.start, nbr, bounds, n))[threads - 1]
    hi = bounds[threads]
    assert e - lo >= 10 and hi - e >= 2  # (the pile: the last strip has both)
    rows = (lo + 1, lo + 9) if where == "later block" else (lo + 1, hi - 1)
    outs = []
    for T, block in ((1, K.BLOCK), (threads, 4), (threads, K.BLOCK)):
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        for r, fault in zip(rows, faults):
            assert np.hypot(*(k.acc[r] - [p.gx, p.gy])) > 1.0  # r is in contact
            k.inv_m[r] = np.inf if fault == "kick" else 1e12 * k.inv_m[r]
        out = K.make_advance(*S._flags(s), T)(k, p._replace(block=block), nbr, built, 5)
        outs.append((out[0], out[1], out[2], out[5], out[6]))
    first = rows[faults.index("kick")] if "kick" in faults else rows[0]
    want = (K.NOT_FINITE, 1, 0, first, -1) if "kick" in faults else (K.TUNNEL, 2, 0, first, -1)
    assert outs[0] == want, outs
    assert outs[1] == outs[0] and outs[2] == outs[0], outs


@pytest.mark.parametrize("axis", [0, 1])
def test_a_pair_drifted_exactly_into_contact_feels_no_force(axis):
    """Two spheres that a step's drift brings exactly to contact (|r_j - r_i| = R_i + R_j
    in floating point, dyadic positions and step), approaching fast: at zero compression
    the force is zero (eqs. 2-3), so the step leaves their velocities and accelerations
    unchanged. Against ``<=`` in the touching test, which passes the pair to the force
    loop, where the onset correction for a contact begun at phase 0 gives it a push."""
    from collide.dem import Scene, advance, initial_state
    from collide.materials import material

    g, dt = 2.0 ** -10, 2.0 ** -20
    u = g / (2 * dt)  # each sphere moves g/2 in one step: the gap closes exactly
    p0, p1 = [2.0, 1.0], [2.0, 1.0]
    p1[axis] += 0.5 + g
    v0, v1 = [0.0, 0.0], [0.0, 0.0]
    v0[axis], v1[axis] = u, -u
    s = Scene(positions=[p0, p1], radii=[0.25, 0.25], base_positions=np.zeros((0, 2)),
              base_radii=[], length=4.0, material=material("chute"), mu=0.0, gravity=0.0,
              velocities=[v0, v1], impact_speed=2 * u, friction=False, rotation=False)
    st = advance(s, initial_state(s), 1, dt)
    d = st.positions[1] - st.positions[0]
    assert d[axis] == 0.5 and d[1 - axis] == 0.0  # exactly in contact
    assert np.array_equal(st.velocities, s.velocities)
    assert not st.accelerations.any()
