"""The kernel's layout: the neighbour list carried in the state, the cell order of the
arrays, the parallel kernel, and the failure checks of every step.

References are independent of the kernel: a brute-force O(N^2) pair list, the same
run with the spheres numbered differently, the same run with the list rebuilt every
step (skin 0: the exact contact set at every step), and conservation laws.
"""

import dataclasses

import numpy as np
import pytest

from collide.dem import (Scene, SimulationError, State, advance, chute_scene, collision_time,
                         initial_state, run, suggest_timestep)
from collide.dem.neighbours import build_list, min_length
from collide.dem.simulate import Arrays, kinetic_energy
from collide.materials import material

from _dem import across_strips, brute_close, pushed_into_nearest, strip_of, touching_pairs


@pytest.fixture(scope="module")
def flowing():
    """120 spheres released on a 1.5 m chute and flowing for 1 s: a dense flow (40-80
    contacts at a time; after 0.2 s, as before, the spheres were still falling apart from
    the lattice, with 1-4 contacts, too few for the claims below)."""
    s = chute_scene(n_particles=120, length=1.5, seed=2)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), 100000, dt)
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins), dt


def brute_pairs(pos, radii, n, length, skin):
    """All pairs (i, j), i mobile, j > i, closer than R_i + R_j + skin (minimum image)."""
    close = brute_close(pos, radii, n, length, skin)
    return {(i, j) for i, j in zip(*np.nonzero(close)) if j > i}


def listed_pairs(pos, radii, n, length, skin, max_rows):
    """The pairs of build_list, mapped back to the input's rows."""
    pos = pos.copy()
    start = np.empty(n + 1, dtype=np.int64)
    nbr = np.empty(1, dtype=np.int64)
    perm, count = build_list(pos, radii, n, length, skin, max_rows, start, nbr, True)
    nbr = np.empty(count, dtype=np.int64)
    perm, count2 = build_list(pos, radii, n, length, skin, max_rows, start, nbr, True)
    assert count2 == count
    assert sorted(perm) == list(range(n))
    old = lambda r: int(perm[r]) if r < n else int(r)  # noqa: E731
    out = set()
    for i in range(n):
        row = nbr[start[i]:start[i + 1]]
        assert np.all(row > i)  # a half list
        for j in row:
            a, b = old(i), old(j)
            out.add((min(a, b), max(a, b)) if b < n else (a, b))
    return out, pos


@pytest.mark.parametrize("length, n, max_rows", [(3.0, 300, 10_000), (3.0, 300, 2),
                                                 (0.55, 40, 10_000), (0.3, 12, 10_000)])
def test_list_equals_brute_force(length, n, max_rows):
    """Random dense spheres (partly overlapping), many cells or few (0.3 m: one column
    of cells; 0.55 m: two), the rows capped or not: the half list holds exactly the
    pairs within R_i + R_j + skin, across cell edges and the periodic boundary."""
    rng = np.random.default_rng(n)
    radii = np.concatenate([rng.uniform(0.03, 0.06, n), np.full(4, 0.05)])
    skin = 0.01
    assert length > min_length(radii.max(), skin)
    pos = np.column_stack([rng.uniform(-0.2, length + 0.2, n + 4),
                           rng.uniform(0.0, 0.01 * n / length, n + 4)])  # packing ~0.6
    pos[n:, 0] %= length  # base spheres lie in [0, length)
    listed, wrapped = listed_pairs(pos, radii, n, length, skin, max_rows)
    assert listed == brute_pairs(wrapped, radii, n, length, skin)
    assert len(listed) > n // 3


def test_pairs_at_cell_edges():
    """Pairs just inside the range, in neighbouring cells across an x edge, a y edge, a
    corner and the periodic boundary, and one just outside: exactly the inside ones."""
    r, skin = 0.05, 0.01
    cut = 2 * r + skin  # = the cell size (all radii equal)
    length = 10 * cut
    e = 1e-9
    pos = np.array([
        [cut - e, 0.0], [2 * cut - 2 * e, 0.0],                 # across the x edge 1|2
        [3.5 * cut, cut - e], [3.5 * cut, 2 * cut - 2 * e],     # across a y edge
        [6 * cut - e, cut - e], [6 * cut + 0.7 * cut - e, cut + 0.7 * cut - e],  # corner
        [e, 3 * cut], [length - cut + 2 * e, 3 * cut],          # across x = 0
        [8.2 * cut, 5 * cut], [8.2 * cut + cut + 1e-6, 5 * cut],  # just outside
        [0.5 * cut, -0.5 * cut]])                               # keeps the grid's bottom
    n = len(pos)
    radii = np.full(n, r)
    listed, wrapped = listed_pairs(pos, radii, n, length, skin, 1000)
    assert listed == brute_pairs(wrapped, radii, n, length, skin)
    assert {(0, 1), (2, 3), (4, 5), (6, 7)} <= listed and (8, 9) not in listed


@pytest.mark.parametrize("threads", [1, 2])
def test_state_round_trip_and_chunked_runs(flowing, threads):
    """A state rebuilt from its dict steps bit-identically, and 3000 steps of the dense
    flow in three calls, or cut at 39 random steps, are the same bits as in one
    call: the list travels with the state (rebuilt by the skin criterion only), and the
    kicks and drifts at a call's ends round as inside a call (before they were written
    with explicit fused multiply-adds, LLVM fused them differently there, and a run
    depended on how it was split into calls at the level of rounding)."""
    s, dt = flowing
    st = advance(s, initial_state(s), 50, dt, threads=threads)
    assert st.has_list
    again = State(**{k: np.array(v) for k, v in st.as_dict().items()})
    stats = {}
    one = advance(s, st, 3000, dt, stats=stats, threads=threads)
    parts = advance(s, advance(s, advance(s, again, 1000, dt, threads=threads), 1500, dt,
                                       threads=threads), 500, dt, threads=threads)
    cuts = np.sort(np.random.default_rng(threads).choice(np.arange(1, 3000), 39, replace=False))
    many = st
    for n in np.diff(np.concatenate([[0], cuts, [3000]])):
        many = advance(s, many, int(n), dt, threads=threads)
    for f in dataclasses.fields(State):
        np.testing.assert_array_equal(getattr(one, f.name), getattr(parts, f.name))
        np.testing.assert_array_equal(getattr(one, f.name), getattr(many, f.name))
    assert 1 <= stats["n_builds"] < 300  # rebuilt, but far from every step
    assert {k for k, v in st.as_dict().items()} == {f.name for f in dataclasses.fields(State)}


@pytest.mark.parametrize("kind", ["dense", "gas"])
def test_stale_list_misses_no_contact(flowing, kind):
    """3000 steps of a dense flow, and of a stirred gas, with the default skin (a list
    reused over many steps) equal the same runs with skin 0, whose list is rebuilt at every step and
    holds exactly the touching pairs: any contact missed by a stale list would show
    (a rebuild at a move of one skin instead of half a skin does)."""
    s, dt = flowing
    if kind == "gas":  # the released lattice, stirred: pairs close gaps > skin head-on
        s = chute_scene(n_particles=120, length=1.5, seed=2)
        s = s.replace(velocities=np.random.default_rng(3).normal(0.0, 3.0, (s.n, 2)))
    st = initial_state(s)
    stats_d = {}
    a = advance(s, st, 3000, dt, stats=stats_d)
    b, formed, n_builds = st, set(), 0
    for _ in range(150):  # (calls of 20 steps are the same steps as one call)
        stats_0 = {}
        b = advance(s.replace(skin=0.0), b, 20, dt, stats=stats_0)
        n_builds += stats_0["n_builds"]
        formed |= touching_pairs(s, b)
    assert n_builds == 3000 and 2 < stats_d["n_builds"] < 600
    # contacts that began during the run (seen every 20 steps; a contact lasts about
    # 40 steps), which the reused list had to hold: about 150 in both cases
    assert len(formed - touching_pairs(s, st)) >= 50
    scale = float(s.radii.mean())
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(a.velocities, b.velocities, rtol=0,
                               atol=1e-7 * np.abs(b.velocities).max())


def test_numbering_does_not_change_the_physics(flowing):
    """The same spheres numbered in a random order: the kernel sorts both by cell, the
    states come back in each user's order, and the run is the same to rounding
    (positions to 1e-10 R after 2000 steps; energies and momentum to 1e-12)."""
    s, dt = flowing
    perm = np.random.default_rng(5).permutation(s.n)
    sp = s.replace(positions=s.positions[perm], velocities=s.velocities[perm],
                   spins=s.spins[perm], radii=s.radii[perm])
    a = advance(s, initial_state(s), 2000, dt)
    b = advance(sp, initial_state(sp), 2000, dt)
    scale = float(s.radii.mean())
    np.testing.assert_allclose(b.positions, a.positions[perm], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(b.spins, a.spins[perm], rtol=0,
                               atol=1e-8 * np.abs(a.spins).max())
    ka, kb = kinetic_energy(s, a), kinetic_energy(sp, b)
    np.testing.assert_allclose(kb, ka, rtol=1e-10)
    m = s.masses
    np.testing.assert_allclose((sp.masses[:, None] * b.velocities).sum(0),
                               (m[:, None] * a.velocities).sum(0), rtol=1e-10)
    assert not np.array_equal(a.order, np.arange(s.n))  # the kernel did reorder


@pytest.fixture(scope="module")
def settled():
    """150 spheres settled for 0.6 s on a level 1 m chute: a dense bed (about 130
    contacts), some of them across the periodic seam."""
    s = chute_scene(n_particles=150, length=1.0, seed=2, slope_deg=0.0)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), 60000, dt)
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins), dt


def _touching_across_the_seam(s, st):
    """Touching mobile pairs whose centres lie on both sides of x = 0 (brute force)."""
    x = st.positions[:, 0]
    seam = np.abs(x[None, :] - x[:, None]) > 0.5 * s.length
    touch = brute_close(st.positions, s.radii, s.n, s.length)
    np.fill_diagonal(touch, False)
    return int((touch & seam).sum()) // 2


@pytest.mark.parametrize("scene, threads", [("flowing", 2), ("flowing", 4), ("flowing", 24),
                                            ("settled", 2), ("settled", 3)])
def test_parallel_kernel(request, scene, threads):
    """Threads: equal to the serial kernel to rounding, bit-identical run to run. Flowing,
    four strips of 1.5 m: every strip has spheres partnered across both its boundaries;
    24 strips of 5 rows: some touching pairs lie two or more strips apart, so their
    shares skip the strips between. Settled: a dense bed with contacts across the
    periodic seam, whose shares go from the first strip to the last."""
    s, dt = request.getfixturevalue(scene)
    st = initial_state(s)
    if scene == "settled":
        assert _touching_across_the_seam(s, st) >= 3
    stats = {}
    a1 = advance(s, st, 1000, dt, threads=threads, stats=stats)
    assert stats["n_builds"] >= 2  # the list's rows are rebuilt with it
    a2 = advance(s, st, 1000, dt, threads=threads)
    b, spanned = st, 0
    for _ in range(10):  # (the serial run in calls of 100 steps: the same steps)
        b = advance(s, b, 100, dt)
        spanned = max(spanned, _strips_spanned(s, b, threads))
    if threads == 24:
        assert spanned >= 2
    for f in ("positions", "velocities", "spins", "list_index"):
        np.testing.assert_array_equal(getattr(a1, f), getattr(a2, f))
    np.testing.assert_allclose(a1.positions, b.positions, rtol=0,
                               atol=1e-11 * float(s.radii.mean()))


@pytest.mark.parametrize("threads, block", [(2, 1), (2, 7), (3, 5)])
def test_blocks_of_a_strip_change_no_bit(flowing, threads, block):
    """A strip's rows that no other strip lists get phase 3 block by block, fused with
    phases 1 and 2 (kernel._sweep): any block gives the same bits in every array of the
    kernel as one block a strip, through rebuilds. A block finished before its sums
    were complete, or a row moved before a later row of the strip read it, would not."""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s, dt = flowing
    st = initial_state(s)
    p = S.params(s, dt)
    runs = []
    for b in (block, 1 << 30):
        k, nbr, built = S._kernel(s, S.Arrays.of(s), st)
        out = K.make_advance(*S._flags(s), threads)(k, p._replace(block=b), nbr, built, 2000)
        runs.append((out[:3], k, nbr))
    assert runs[0][0] == runs[1][0] and runs[0][0][0] == K.OK and runs[0][0][2] >= 2
    for name, a, b in zip(K.Kernel._fields, runs[0][1], runs[1][1]):
        np.testing.assert_array_equal(a, b, err_msg=name)
    # most rows are fused, in several blocks a strip (the list of the last build)
    k, nbr, n = runs[0][1], runs[0][2], s.n
    bounds = np.array([(t * n) // threads for t in range(threads + 1)])
    se = K._split(bounds, *K._receivers(k.start, nbr, bounds, n))
    assert (se[:, 1] - se[:, 0]).sum() >= 0.5 * n
    assert ((se[:, 1] - se[:, 0]) >= 3 * block).all()


@pytest.mark.parametrize("block", [0, -4])
def test_block_must_be_positive(flowing, block):
    """A block below 1 would finish no fused row: refused, naming the value and the range,
    and the arrays are left as they were."""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s, dt = flowing
    k, nbr, built = S._kernel(s, S.Arrays.of(s), initial_state(s))
    before = [a.copy() for a in k]
    p = S.params(s, dt)._replace(block=block)
    with pytest.raises(ValueError, match=f"Params.block = {block} is invalid: must be an "
                                         "integer >= 1"):
        K.make_advance(*S._flags(s), 2)(k, p, nbr, built, 1)
    for name, a, b in zip(K.Kernel._fields, k, before):
        np.testing.assert_array_equal(a, b, err_msg=name)


@pytest.mark.parametrize("threads", [0, -1, 1.5, True, "2"])
def test_bad_thread_count_is_refused(flowing, threads):
    s, dt = flowing
    with pytest.raises(ValueError, match="threads = .* is invalid: must be an integer >= 1"):
        advance(s, initial_state(s), 1, dt, threads=threads)


def test_parallel_kernel_conserves_momentum():
    """Damping, friction, no gravity, no base, two threads: linear and angular momentum
    conserved to rounding (Newton's third law across the strips' accumulators)."""
    rng = np.random.default_rng(7)
    g = np.stack(np.meshgrid(np.arange(12), np.arange(5)), -1).reshape(-1, 2) * 0.105
    pos = g + np.array([1.0, 1.0]) + rng.uniform(-0.002, 0.002, g.shape)
    vel = -(pos - pos.mean(axis=0)) * 3.0 + rng.normal(0, 0.3, g.shape)
    s = Scene(positions=pos, radii=rng.uniform(0.045, 0.052, len(pos)),
              base_positions=np.zeros((0, 2)), base_radii=[], length=6.0,
              material=material("chute"), mu=0.3, gamma_t=2000.0, gravity=0.0, velocities=vel,
              spins=rng.normal(0, 5.0, len(pos)), impact_speed=2.0)
    m, inertia = s.masses, 0.4 * s.masses * s.radii**2

    def momenta(st):
        x, v = st.positions, st.velocities
        return ((m[:, None] * v).sum(0),
                np.sum(m * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]) + inertia * st.spins))

    st = initial_state(s)
    p0, L0 = momenta(st)
    st = advance(s, st, 3000, collision_time(s) / 50, threads=2)
    p, L = momenta(st)
    pscale = np.sum(m * np.hypot(*vel.T))
    np.testing.assert_allclose(p, p0, rtol=0, atol=1e-13 * pscale)
    assert abs(L - L0) < 1e-12 * np.sum(m * np.hypot(*pos.T) * np.hypot(*vel.T))
    assert np.abs(st.velocities - vel).max() > 0.1  # they collided


@pytest.mark.parametrize("threads", [1, 2])
def test_a_move_failing_after_the_first_sweep_names_no_partner(threads):
    """Two spheres pushed 0.1 of a radius into each other and stepped at 100 times the
    suggested dt: the call's first drift passes, the first step's repulsion then kicks a
    sphere beyond max_overlap of its radius in one step, so the move into step 2 fails
    (found after a sweep, not at the call's start). A move has no partner (a mutant
    reporting list row 1 as the partner survived the rest of the suite)."""
    s = chute_scene(n_particles=30, length=1.0, seed=3)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), 10, dt)
    fields = st.as_dict()
    fields["positions"] = st.positions.copy()
    fields["positions"][1] = fields["positions"][0] + [1.9 * s.radii[0], 0.0]
    bad = State(**fields).without_list()
    with pytest.raises(SimulationError, match="tunnelling") as info:
        advance(s, bad, 100, 100 * dt, threads=threads)
    failure = info.value.failure
    assert failure["step"] == bad.step + 2 and failure["sphere"] in (0, 1)
    assert failure["partner"] is None


def test_forced_huge_step_stops_with_a_clear_error():
    """Issue 9's example: dt = 1 s forced. The first step moves every sphere metres:
    a SimulationError (not a run with spheres at -1.9e5 m), carrying the last good state
    and what failed."""
    scene = chute_scene(n_particles=10, duration=.01, output_interval=.005,
                        checkpoint_interval=.005)
    with pytest.raises(SimulationError, match="tunnelling at t = 1 s") as info:
        run(scene, 1.0, dt=1.0, force=True, progress=False)
    err = info.value
    assert err.failure["check"] == "tunnelling" and err.failure["step"] == 1
    assert err.state.time == 0.0 and np.all(np.isfinite(err.state.positions))
    assert err.state.positions[:, 1].min() > 0.0


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("fault", ["below", "nan", "overlap"])
def test_failure_checks(fault, threads):
    s = chute_scene(n_particles=30, length=1.0, seed=3)
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), 10, dt)
    fields = st.as_dict()
    if fault == "below":  # a sphere under the base (it came through it)
        fields["positions"] = st.positions.copy()
        fields["positions"][4, 1] = -0.3
        want = "below the base"
    elif fault == "nan":
        fields["velocities"] = st.velocities.copy()
        fields["velocities"][7, 0] = np.nan
        want = "not finite"
    else:  # two spheres pushed into each other by half a radius
        fields["positions"] = st.positions.copy()
        fields["positions"][1] = fields["positions"][0] + [0.6 * s.radii[0], 0.0]
        want = "overlap"
    bad = State(**fields).without_list()
    with pytest.raises(SimulationError, match=want) as info:
        advance(s, bad, 100, dt, threads=threads)
    assert info.value.failure["check"] == want and info.value.failure["step"] == bad.step + 1
    assert info.value.state is bad
    sphere = {"below": 4, "nan": 7, "overlap": None}[fault]
    if sphere is not None:
        assert info.value.failure["sphere"] == sphere  # the user's index, not the list row
        assert info.value.failure["partner"] is None  # a move has no partner
    else:
        assert {info.value.failure["sphere"], info.value.failure["partner"]} == {0, 1}


def _strips_spanned(s, st, strips):
    """The largest strip distance between two touching mobile spheres (brute force)."""
    n = s.n
    strip = strip_of(n, strips)
    pos, radii = st.positions[st.order], s.radii[st.order]  # list order
    i, j = np.nonzero(brute_close(pos, radii, n, s.length))
    return int(np.abs(strip[i] - strip[j]).max())


@pytest.mark.parametrize("fault", ["spin", "overlap"])
@pytest.mark.parametrize("threads", [2, 3])
def test_threads_name_the_serial_kernels_failing_sphere(flowing, threads, fault):
    """Several spheres fail in the same step: the threaded kernel names the sphere (and
    partner) the serial kernel names (the first in list order), also when one of them
    is partnered across strips (its sums come from two strips' accumulators). "spin":
    non-finite spins (their kicks fail in the step's sweep, and their partners' through
    the friction); "overlap": each of the chosen spheres moved into a neighbour by 0.6
    of its radius (several pairs beyond max_overlap). Random sets of 4 spheres, one
    partnered across strips among them."""
    from collide.dem import simulate as S

    s, dt = flowing
    st = advance(s, initial_state(s), 200, dt)
    n = s.n
    k, _, _ = S._kernel(s, S.Arrays.of(s), st)
    across = k.order[np.flatnonzero(across_strips(st, n, threads))]  # user indices
    assert across.size > 0
    rng = np.random.default_rng(threads)
    for trial in range(24):
        bad = rng.choice(n, size=4, replace=False)
        bad[0] = across[trial % across.size]
        if fault == "spin":
            spins = st.spins.copy()
            spins[bad] = np.nan
            start = dataclasses.replace(st, spins=spins)
        else:
            pos = pushed_into_nearest(st.positions, s.radii, bad, 0.6)
            start = dataclasses.replace(st, positions=pos)
        fails = []
        for T in (1, threads):
            with pytest.raises(SimulationError) as info:
                advance(s, start, 5, dt, threads=T)
            fails.append({key: info.value.failure[key]
                          for key in ("check", "step", "sphere", "partner")})
        want = "not finite" if fault == "spin" else "overlap"
        assert fails[0]["check"] == want and fails[0]["step"] == st.step + 1
        assert fails[1] == fails[0], (trial, bad)


@pytest.mark.parametrize("threads", [2, 3])
def test_threads_name_a_failing_move_in_a_strips_last_rows(flowing, threads):
    """One sphere put high above the flow, falling at just under the largest move a step
    (max_overlap of its radius): its move passes at the call's start, and gravity's g dt
    makes the next one, in phase 3 of the first step, a tunnelling. Put in turn in rows
    that phase 3 of the last strip finishes after its middle (``_split``'s rows e..n-1,
    in the list the step builds), it is named as the serial kernel names it. (A mutant
    naming row ``mbb - e`` for those rows survived the rest of the suite.)"""
    from collide.dem import kernel as K
    from collide.dem import simulate as S

    s, dt = flowing
    st = advance(s, initial_state(s), 200, dt)
    n, p = s.n, S.params(s, dt)
    top = st.positions[:, 1].max() + 20 * s.radii.max()

    def last_rows(state):  # the list rows e..n-1 of the last strip, as user indices
        k, nbr, _ = S._kernel(s, S.Arrays.of(s), state)
        bounds = np.array([(t * n) // threads for t in range(threads + 1)])
        e = int(K._split(bounds, *K._receivers(k.start, nbr, bounds, n))[-1, 1])
        return set(k.order[e:n].tolist())

    tried = 0
    for i in sorted(last_rows(st))[:12]:
        lim = p.max_overlap * s.radii[i]
        v_half = -(lim - 0.5 * abs(p.gy) * dt * dt) / dt  # |v| dt just under lim
        pos, vel = st.positions.copy(), st.velocities.copy()
        acc = st.accelerations.copy()
        pos[i, 1] = top
        acc[i] = [p.gx, p.gy]  # (free: gravity only)
        vel[i] = [-0.5 * dt * p.gx, v_half - 0.5 * dt * p.gy]
        start = dataclasses.replace(st, positions=pos, velocities=vel, accelerations=acc)
        built = advance(s, start, 1, dt, threads=threads)  # (its last step moves nothing)
        tried += i in last_rows(built)
        fails = []
        for T in (1, threads):
            with pytest.raises(SimulationError, match="tunnelling") as info:
                advance(s, start, 5, dt, threads=T)
            fails.append({key: info.value.failure[key]
                          for key in ("check", "step", "sphere", "partner")})
        assert fails[0] == {"check": "tunnelling", "step": st.step + 2, "sphere": i,
                            "partner": None}
        assert fails[1] == fails[0], i
    assert tried >= 3  # (it was in those rows of the list the step built)


@pytest.mark.parametrize("field", ["accelerations", "angular_accelerations",
                                   "previous_accelerations", "previous_angular_accelerations"])
def test_non_finite_accelerations_are_refused(flowing, field):
    """A state whose accelerations are not finite is refused, naming the field and the
    sphere (a NaN previous acceleration made a NaN predicted velocity, whose damping and
    friction forces the kernel clipped to zero: a silently wrong step)."""
    from collide.errors import InputError

    s, dt = flowing
    st = advance(s, initial_state(s), 5, dt)
    a = getattr(st, field).copy()
    a[17] = np.inf if a.ndim == 1 else [0.0, np.nan]
    with pytest.raises(InputError, match=f"state.{field} is not finite for sphere 17"):
        advance(s, dataclasses.replace(st, **{field: a}), 5, dt)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("sep", [0.0, 0.5, 1.4])
def test_overlapping_positions_are_refused_naming_the_pair(flowing, sep, threads):
    """Two spheres placed ``sep`` radii apart (0: the same centre) overlap by 2 - sep of
    the smaller radius: the scene's first state is refused with an InputError naming the
    pair, and a run from a state with that pair stops with an "overlap" SimulationError.
    The same centre had raised a bare ZeroDivisionError from the kernel's 1/|r_j - r_i|
    (numba's Python error model); the kernel now divides as NumPy does and its overlap
    check, made before the force is used, names the pair."""
    from collide.errors import InputError

    s, dt = flowing
    r = s.radii[40]
    pos = s.positions.copy()
    pos[40] = pos[70] = [0.5 * s.length, 3.0]  # above the flow: no other partner
    pos[70, 0] += sep * r
    radii = s.radii.copy()
    radii[70] = r
    bad = s.replace(positions=pos, radii=radii)
    with pytest.raises(InputError, match=rf"spheres (40 and 70|70 and 40) overlap by "
                                         rf"{2 - sep:.3g} of the smaller radius"):
        initial_state(bad)
    st = initial_state(s)
    st = dataclasses.replace(st, positions=pos)
    with pytest.raises(SimulationError, match="overlap") as err:
        advance(s.replace(radii=radii), st, 3, dt, threads=threads)
    assert "nan" not in str(err.value).lower()
