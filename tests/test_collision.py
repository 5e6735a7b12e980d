"""The diffrax solver, the fast evaluator, the SI layer and the CLI of collide.collision,
checked against the mpmath reference (collide/data/restitution_reference.json, made by
scripts/fit_restitution.py; tests/test_reference.py recomputes points of it)."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import collide
from collide import _generated as gen
from collide import symbolic
from collide.cli import main
from collide.collision import (collision, collision_for, damping_parameter, pade_restitution,
                               restitution, restitution_for)
from collide.fast import DATA_PATH
from collide.materials import Material, material, pair

with open(DATA_PATH.with_name("restitution_reference.json")) as _fh:
    _REF = json.load(_fh)
GRID = {row["b"]: row for row in _REF["grid"]}
GRID_B = np.array(sorted(GRID))
ENDS = ("force", "geometric")
TAU_ELASTIC = float(symbolic.elastic_duration)  # (4/5) B(2/5, 1/2)
C1 = float(symbolic.restitution_c1)  # (4/5) B(3/5, 3/2)


def ref(end, key="e", bs=GRID_B):
    return np.array([float(GRID[b][f"{key}_{end}"]) for b in bs])


@pytest.fixture(scope="module")
def grid_results():
    # one solve per end on the reference grid (one compilation each), shared by the tests
    return {end: collision(GRID_B, end=end) for end in ENDS}


@pytest.fixture(params=ENDS)
def ode_grid(request, grid_results):
    return request.param, grid_results[request.param]


# --- diffrax against the reference -------------------------------------------------
def test_ode_matches_reference(ode_grid):
    # the target: |e - e_ref| <= 1e-10 for b <= 100 at the default tolerances
    end, res = ode_grid
    small = GRID_B <= 100
    err = np.abs(res.e - ref(end))
    assert err[small].max() <= 1e-10
    # b in (100, 1e3]: the return is stiff for an explicit solver; still 1e-6 relative
    assert np.all(np.abs(res.e / ref(end) - 1)[~small] <= 1e-6)


def test_ode_durations_and_compression(ode_grid):
    end, res = ode_grid
    small = GRID_B <= 100
    # tau_c is found by the root finder; at the force end of large b the force
    # crosses zero slowly (dF/dsigma ~ y v), so its time is less well conditioned than e
    assert np.abs(res.duration / ref(end, "duration") - 1)[small].max() <= 1e-7
    xmax = np.array([float(GRID[b]["max_compression"]) for b in GRID_B])
    assert np.abs(res.max_compression - xmax).max() <= 1e-10


def test_nearly_elastic_relative_loss(ode_grid):
    # 1 - e to relative 1e-6 at b = 1e-8 (e from the energy balance, not -v)
    end, res = ode_grid
    i = list(GRID_B).index(1e-8)
    assert abs((1 - res.e[i]) / (1 - float(GRID[1e-8][f"e_{end}"])) - 1) <= 1e-6


def test_elastic_limit(ode_grid):
    end, res = ode_grid
    assert GRID_B[0] == 0.0
    assert abs(res.e[0] - 1.0) <= 1e-14
    assert abs(res.duration[0] - TAU_ELASTIC) <= 1e-9
    assert abs(res.max_compression[0] - 1.0) <= 1e-10


def test_first_order_coefficient_from_the_solver(ode_grid):
    # e = 1 - c1 b + O(b^2) with c1 = (4/5) B(3/5, 3/2); c2 b ~ 0.6e-6 at b = 1e-6
    _, res = ode_grid
    small = (GRID_B > 0) & (GRID_B <= 1e-6)
    slope = (1 - res.e[small]) / GRID_B[small]
    assert np.all(np.abs(slope - C1) <= 1e-6)


def test_force_end_precedes_geometric_end(grid_results):
    f, g = grid_results["force"], grid_results["geometric"]
    pos = GRID_B > 0
    assert np.all(f.duration[pos] < g.duration[pos])
    # e_force - e_geometric = O(b^(5/2)) (Schwager & Pöschel 2008): below float64 at 1e-8
    assert np.all(f.e >= g.e) and np.all((f.e > g.e)[GRID_B >= 1e-4])
    # at the force end b v + (5/4) x = 0, so x_end / e = (4/5) b: the overlap then
    # closes in 1.5 A seconds whatever the speed (LAMMPS' contact time, see below)
    assert np.allclose(f.end_compression[pos] / f.e[pos], 0.8 * GRID_B[pos], rtol=1e-8, atol=0)
    assert np.all(g.end_compression <= 1e-20)


def test_hard_cases_finite_and_never_at_zero(ode_grid):
    # b = 0, 1e-8 ... 1e3: no NaN, no event missed (collision() raises) or found at 0
    _, res = ode_grid
    assert np.all(np.isfinite(res.e)) and np.all((res.e > 0) & (res.e <= 1))
    assert np.all(res.duration > 0.1) and np.all(res.max_compression > 0)


def test_trajectory():
    res = collision(0.5, end="geometric", trajectory=True, n_points=101)
    tau, x, v = res.trajectory
    assert np.all(np.diff(tau) > 0) and abs(tau[-1] - res.duration) < 1e-12
    assert np.all(x >= 0) and abs(x.max() - res.max_compression) < 1e-3
    assert abs(v[0] - 1) < 1e-15 and abs(-v[-1] - res.e) < 1e-12


def test_float32_is_promoted():
    b32 = np.float32(0.1)
    e = restitution(b32, method="ode")
    assert isinstance(e, float)
    assert e == restitution(float(b32), method="ode")  # the same float64 problem
    assert restitution(np.array([0.1, 1.0], dtype=np.float32)).dtype == np.float64


@pytest.mark.parametrize("bad", [-1e-3, math.nan, math.inf, [0.1, -2.0], "x"])
def test_bad_b(bad):
    for method in ("fast", "ode"):
        with pytest.raises(ValueError, match="b = "):
            restitution(bad, method=method)


def test_bad_choices_and_speed():
    with pytest.raises(ValueError, match="end = 'contact'"):
        restitution(0.1, end="contact")
    with pytest.raises(ValueError, match="method = "):
        restitution(0.1, method="rk4")
    for speed in (0.0, -1.0, math.nan, [1.0, 0.0]):
        with pytest.raises(ValueError, match="impact_speed = "):
            restitution_for(speed, "chute", 0.05)
    with pytest.raises(ValueError, match="A = None"):
        restitution_for(1.0, "steel", 0.05)


# --- fast evaluator ----------------------------------------------------------------
def test_fast_at_points_not_used_in_the_fit():
    rows = _REF["checks"]["rows"]
    for end in ENDS:
        for qty, tol in (("e", 1e-12), ("duration", 1e-11)):
            pts = [(b, float(v)) for b, e_, q, v in rows if e_ == end and q == qty]
            b = np.array([p[0] for p in pts])
            want = np.array([p[1] for p in pts])
            got = (restitution(b, end=end) if qty == "e"
                   else collide.collision.duration(b, end=end))
            err = np.abs(got - want) if qty == "e" else np.abs(got / want - 1)
            assert err.max() <= tol, (end, qty, err.max())


def test_fast_on_the_grid_and_beyond():
    for end in ENDS:
        assert np.abs(restitution(GRID_B, end=end) - ref(end)).max() <= 1e-12
        # the built-in large-b asymptotics continue the fit smoothly at its edge
        B = 1e3 if end == "force" else 8.0
        lo, hi = restitution(np.array([B * (1 - 1e-9), B * (1 + 1e-9)]), end=end)
        assert abs(hi / lo - 1) < 1e-8
    # force tail against a fresh reference value at b = 1e4 (not in the tail fit grid)
    from collide.reference import reference

    assert abs(restitution(1e4) / float(reference(1e4, geometric=False).e_force) - 1) < 1e-12


def test_fast_scalar_and_shape():
    assert isinstance(restitution(0.1), float)
    b = np.linspace(0, 50, 12).reshape(3, 4)
    assert restitution(b).shape == (3, 4)


# --- published approximations --------------------------------------------------------
def test_pade_matches_force_end_to_its_published_accuracy():
    # Müller & Pöschel's Padé approximants in x = sqrt(b (4/5)^(3/5)) describe the
    # force criterion; their first-order term is -C1 x^2 = -c1 b
    b = np.array([1e-6, 1e-3, 0.1, 1.0, 10.0])
    exact = restitution(b, end="force")
    assert abs((1 - pade_restitution(1e-6, "1/4")) / 1e-6 - C1) < 1e-4
    assert np.abs(pade_restitution(b, "3/6") - exact).max() < 5e-3
    assert np.abs(pade_restitution(b, "1/4") - exact).max() < 5e-2


# --- SI inputs -----------------------------------------------------------------------
def _b_by_hand(A, Y, nu, rho, R, g):
    # eq. (6) prefactor with eq. (2) kappa, two equal spheres (typed independently here)
    kappa = 2 * Y / (3 * (1 - nu**2)) * math.sqrt(R / 2)
    m_eff = 4 / 3 * math.pi * rho * R**3 / 2
    return 1.5 * 1.25**0.6 * A * (kappa / m_eff) ** 0.4 * g**0.2


@pytest.mark.parametrize("R", [1e-6, 1e-3, 1.0, 10.0])
@pytest.mark.parametrize("Y", [1e6, 1e9, 1e12])
def test_si_over_decades(R, Y):
    speeds = np.array([1e-4, 1e-2, 1.0, 1e2])
    mat = Material("test", Y=Y, nu=0.3, rho=2000.0, A=1e-6)
    e = restitution_for(speeds, mat, R)
    b = damping_parameter(speeds, mat, R)
    by_hand = np.array([_b_by_hand(1e-6, Y, 0.3, 2000.0, R, g) for g in speeds])
    assert np.allclose(b, by_hand, rtol=1e-13, atol=0)
    assert np.all(np.isfinite(e)) and np.all((e > 0) & (e <= 1))
    assert np.array_equal(e, restitution(b))


def test_si_against_a_dimensional_integration():
    # eq. (5) in SI units with scipy (independent of the scaling of eq. 7)
    p = pair(material("chute"), 0.05)
    g = 1.0
    k_m = p.kappa / p.m_eff

    def rhs(t, u):
        xi, xd = max(u[0], 0.0), u[1]
        return [xd, -gen.normal_force(xi, xd, p.kappa, p.A) / p.m_eff]

    def force(t, u):
        return gen.normal_force(max(u[0], 0.0), u[1], p.kappa, p.A)

    force.terminal, force.direction = True, -1
    t0 = 1e-9 * gen.tau0(p.m_eff, p.kappa, g)  # start just inside: xi = g t, xi' = g
    sol = solve_ivp(rhs, (t0, 1.0), [g * t0, g - 1.0 * k_m * p.A * (g * t0) ** 1.5],
                    method="DOP853", rtol=1e-12, atol=1e-20, events=force)
    e_si = -sol.y_events[0][0][1] / g
    out = collision_for(g, "chute", 0.05, method="ode")
    assert abs(out["e"] - e_si) < 1e-8
    assert abs(out["duration_s"] / sol.t_events[0][0] - 1) < 1e-6


def test_lammps_measurement():
    # literature.md: LAMMPS, two spheres R = 5 cm of the paper's chute material, dt = 1e-7 s,
    # limit_damping (the force end). Printed to 6 digits; the velocity-Verlet error grows
    # with dt / tau_c (tau_c = 4e-4 s at 10 m/s), hence 1e-5.
    speeds = np.array([0.01, 0.1, 1.0, 10.0])
    lammps_e = np.array([0.936378, 0.901662, 0.850200, 0.776814])
    lammps_t = np.array([1.69e-3, 1.07e-3, 6.8e-4, 4.3e-4])  # until the overlap vanishes
    out = collision_for(speeds, "chute", 0.05)
    assert np.abs(out["e"] - lammps_e).max() < 1e-5
    # the overlap closes 1.5 A after the force end (x_end / e = (4/5) b)
    contact = out["duration_s"] + 1.5 * material("chute").A
    assert np.allclose(contact, lammps_t, rtol=0.01)


# --- CLI -----------------------------------------------------------------------------
def test_cli_b_json(capsys):
    assert main(["restitution", "--b", "0.01", "0.1", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["b"] for r in rows] == [0.01, 0.1, 1.0]
    assert np.allclose([r["e"] for r in rows], restitution([0.01, 0.1, 1.0]), rtol=0, atol=0)
    assert all(r["duration"] > 0 for r in rows)


def test_cli_ode_geometric_text(capsys):
    assert main(["restitution", "--b", "0.5", "--end", "geometric", "--method", "ode"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "geometric" in out[0]
    # the ODE's documented error (collide.ode: 4.1e-12 at the geometric end)
    assert abs(float(out[-1].split()[1]) - restitution(0.5, end="geometric")) < 5e-12


def test_cli_speed_json(capsys):
    assert main(["restitution", "--material", "chute", "--radius", "0.05",
                 "--speed", "0.1", "1", "10", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"b", "e", "duration", "duration_s", "speed"} <= set(rows[0])
    assert np.allclose([r["e"] for r in rows], restitution_for([0.1, 1, 10], "chute", 0.05))


@pytest.mark.parametrize("argv", [["--b", "-1"], ["--material", "steel", "--radius", "0.05",
                                                  "--speed", "1"],
                                  ["--material", "chute", "--radius", "0.05", "--speed", "0"]])
def test_cli_bad_input(argv, capsys):
    assert main(["restitution", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("collide: error:")


# --- contract: conflicting flags, overflow, failure flags ----------------------------
@pytest.mark.parametrize("argv,name", [
    (["--b", "0.1", "--speed", "1", "--radius", "0.05"], "radius"),
    (["--b", "0.1", "--speed", "1"], "speed"),
    (["--b", "0.1", "--A", "1e-5"], "A"),
    (["--material", "chute", "--radius", "1e300", "--speed", "1"], "radius_1"),
    (["--material", "chute", "--radius", "1e-300", "--speed", "1"], "radius_1"),
    (["--material", "chute", "--radius", "0.05", "--radius2", "1e-300", "--speed", "1"],
     "radius_2"),
    (["--material", "chute", "--speed", "1"], "radius"),
])
def test_cli_refuses_with_one_line(argv, name, capsys):
    assert main(["restitution", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{name} = " in err[0] and "Traceback" not in err[0]


def test_cli_large_b(capsys):
    # issue 9: --b 1e4 printed tau_c = 1.059 (the ODE's ignored failure); 1e6 with
    # --method ode raised a RuntimeError. Both against the reference.
    from collide.reference import reference

    assert main(["restitution", "--b", "1e4", "1e6", "--method", "ode", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    for r in rows:
        ref = reference(r["b"], digits=30, geometric=False)
        assert abs(r["duration"] / float(ref.duration_force) - 1) < 1e-10
        assert abs(r["e"] / float(ref.e_force) - 1) < 1e-10


def test_failed_solve_raises_solver_error(monkeypatch):
    # a solve that cannot reach its end (max_steps too small) raises, never a number
    from collide import ode
    from collide.errors import SolverError

    fn = ode.tolerance_solver("force", max_steps=4)
    out = fn(np.array([0.5, 1.0]), 1e-12, 1e-12)
    assert not np.asarray(out["ok"]).any()
    assert "maximum number of" in ode.failure_message(np.asarray(out["result"])[0])
    # and through the public path: an interval too short for the end event
    monkeypatch.setattr(ode, "_SIGMA_MAX_FORCE", 0.5)
    ode._compiled.cache_clear()
    try:
        with pytest.raises(SolverError, match="b = 0.5 .*without the end event"):
            ode.solve_checked(np.array([0.5]), "force")
        with pytest.raises(SolverError):
            collision(0.5)
    finally:
        ode._compiled.cache_clear()


def test_loose_tolerances_give_loose_answers():
    # issue 10: Tsit5/Dopri8 at rtol >= 1e-9 failed on the force end for part of
    # b in [1e-8, 1e3] (Dopri8 at 1e-7: b = 10; 1e-6: b = 316); now every tolerance
    # answers, with an error of its order (tolerances traced: one compilation)
    from collide import fast, ode

    b = np.concatenate([np.geomspace(1e-8, 1e3, 12), [10.0, 316.22776601683796]])
    fn = ode.tolerance_solver("force", "Dopri8")
    for rtol in (1e-3, 1e-6, 1e-7, 1e-9):
        out = {k: np.asarray(v) for k, v in fn(b, rtol, rtol).items()}
        assert out["ok"].all()
        assert np.abs(out["e"] / fast.restitution(b) - 1).max() < 1e3 * rtol
        assert np.abs(out["duration"] / fast.duration(b) - 1).max() < 1e3 * rtol


@pytest.mark.parametrize("bad", [True, None, "x", object(), 1j])
def test_wrong_types_are_input_errors(bad):
    from collide.errors import InputError

    with pytest.raises(InputError, match="b = "):
        restitution(bad)
    with pytest.raises(InputError, match="material_1 = |material = "):
        restitution_for(1.0, bad, 0.05)
