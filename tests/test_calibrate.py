"""collide.calibrate: input errors, identifiability, misfit reporting, the e0 extension,
validity warnings, the real data set and the collide fit / design commands."""

import json
import math
import warnings

import numpy as np
import pytest

import collide
from collide import Material, material
from collide.calibrate import (ValidityWarning, example_data, fit_restitution,
                               model_restitution, read_csv, yield_speed)
from collide.cli import main
from collide.collision import collision_for, damping_parameter, restitution_for
from collide.errors import InputError
from collide.materials import load_materials, save_materials

GLASS = material("glass")
G = np.geomspace(0.3, 3.0, 7)
R = 0.005
A_TRUE = 0.1 / damping_parameter(1.0, GLASS, R, A=1.0)  # b(1 m/s) = 0.1
BALL = Material("croquet ball (assumed)", Y=2.0e9, nu=0.35, rho=1110.0, source="assumed")


def quiet_fit(*args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        return fit_restitution(*args, **kw)


# --- the forward model is collide's ----------------------------------------------------
def test_model_is_restitution_for():
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    # equal up to exp(ln A) rounding
    np.testing.assert_allclose(e, restitution_for(G, GLASS, R, A=A_TRUE), rtol=1e-14)
    wall = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R, wall=True)
    np.testing.assert_allclose(wall, restitution_for(G, GLASS, R, GLASS, math.inf, A=A_TRUE),
                               rtol=1e-14)


def _e_scipy(b):
    """e(b), force end, by scipy's solve_ivp on eq. (6) (a second integrator)."""
    from scipy.integrate import solve_ivp

    from collide import _generated as gen

    def rhs(t, y):
        x = max(y[0], 0.0)
        return [y[1], gen.dimensionless_rhs(x, y[1], b)]

    def force(t, y):  # total force (5/4) x^(3/2) + b sqrt(x) x' = 0 after the turn
        x = max(y[0], 0.0)
        return gen.dimensionless_force(x, y[1], b) if t > 1e-3 else 1.0

    force.terminal, force.direction = True, -1
    sol = solve_ivp(rhs, (0, 50), [0.0, 1.0], method="DOP853", rtol=1e-13, atol=1e-14,
                    events=force)
    return -sol.y_events[0][0][1]


def test_noise_free_recovery_against_a_second_integrator():
    """Data from scipy's DOP853 on eq. (6): A to the integrator's accuracy."""
    b = damping_parameter(G, GLASS, R, A=A_TRUE)
    e = np.array([_e_scipy(bi) for bi in b])
    assert np.max(np.abs(e - restitution_for(G, GLASS, R, A=A_TRUE))) < 1e-10
    res = fit_restitution(G, e, material_1=GLASS, radius_1=R)
    # e to ~1e-11 and de/dlnA ~ 0.08 here: A to ~1e-9
    assert res.A == pytest.approx(A_TRUE, rel=1e-8)


def test_jacobian_stderr_matches_linear_theory():
    """sigma given: stderr(ln A) = 1/sqrt(sum (de/dlnA / sigma)^2), de/dlnA by a
    difference of the forward model (independent of the fit's JAX Jacobian)."""
    sigma = 1e-3
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    res = fit_restitution(G, e, sigma, material_1=GLASS, radius_1=R)
    h = 1e-6
    d = (model_restitution(G, A_TRUE * math.exp(h), material_1=GLASS, radius_1=R)
         - model_restitution(G, A_TRUE * math.exp(-h), material_1=GLASS, radius_1=R)) / (2 * h)
    se = 1.0 / math.sqrt(np.sum((d / sigma) ** 2))
    assert res.A_stderr / res.A == pytest.approx(se, rel=1e-5)
    # exact data: the profile interval is +-1.96 se to first order (nonlinearity small)
    lo, hi = res.A_interval
    assert math.log(hi / res.A) == pytest.approx(1.959964 * se, rel=2e-2)
    assert math.log(res.A / lo) == pytest.approx(1.959964 * se, rel=2e-2)
    assert res.chi2 < 1e-12 and res.chi2_pvalue == pytest.approx(1.0)
    assert not res.sigma_estimated and "sigma given" in res.interval_method


def test_sigma_estimated_is_said():
    rng = np.random.default_rng(3)
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R) + 1e-3 * rng.standard_normal(7)
    res = fit_restitution(G, e, material_1=GLASS, radius_1=R)
    assert res.sigma_estimated and "estimated" in res.interval_method
    assert res.chi2_dof == pytest.approx(1.0)
    assert res.sigma[0] == pytest.approx(math.sqrt(np.sum(res.residuals**2) / 6), rel=1e-9)
    d = res.to_dict()
    for key in ("A", "A_stderr", "A_interval", "chi2_dof", "n_points"):
        assert key in d
    json.dumps(d, allow_nan=False)


# --- identifiability: e(v) alone cannot separate A and Y --------------------------------
def test_A_and_Y_need_durations():
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    with pytest.raises(InputError, match="durations"):
        fit_restitution(G, e, material_1=GLASS, radius_1=R, fit=("A", "Y"))
    # e is a function of A Y^(2/5) only: changing Y by 2 and A by 2^(-2/5) changes nothing
    # (same nu, one material: kappa ∝ Y)
    e2 = model_restitution(G, A_TRUE * 2 ** -0.4, material_1=GLASS.replace(Y=2 * GLASS.Y),
                           radius_1=R)
    np.testing.assert_allclose(e2, e, rtol=1e-13)


def test_joint_fit_of_A_and_Y_with_durations():
    true = GLASS.replace(Y=0.8 * GLASS.Y)
    c = collision_for(G, true, R, A=A_TRUE)
    rng = np.random.default_rng(5)
    e = c["e"] + 2e-4 * rng.standard_normal(G.size)
    tau = c["duration_s"] * (1 + 2e-3 * rng.standard_normal(G.size))
    res = fit_restitution(G, e, 2e-4, material_1=GLASS, radius_1=R, fit=("A", "Y"),
                          durations=tau, duration_sigma=2e-3 * c["duration_s"])
    assert res.parameters == ("A", "Y")
    for k, v in (("A", A_TRUE), ("Y", true.Y)):
        assert abs(res.estimate[k] - v) < 4 * res.stderr[k]
        lo, hi = res.interval[k]
        assert lo < res.estimate[k] < hi
    assert -1 < res.correlation[0, 1] < 1
    d = res.to_dict()
    assert {"Y", "Y_stderr", "correlation"} <= set(d)
    # noise-free durations and e: exact
    exact = fit_restitution(G, c["e"], material_1=GLASS, radius_1=R, fit=("A", "Y"),
                            durations=c["duration_s"])
    assert exact.estimate["Y"] == pytest.approx(true.Y, rel=1e-7)
    assert exact.A == pytest.approx(A_TRUE, rel=1e-7)


# --- misfit and the e0 extension -----------------------------------------------------------
def test_velocity_independent_loss_is_a_reported_misfit_and_e0_fixes_it():
    e = 0.9 * model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    pure = fit_restitution(G, e, 2e-4, material_1=GLASS, radius_1=R)
    assert pure.misfit and pure.chi2_dof > 10 and pure.chi2_pvalue < 1e-6
    assert pure.extension is None and "e0" not in pure.estimate  # never used silently
    assert len(pure.failing_speeds) >= 2
    ext = fit_restitution(G, e, 2e-4, material_1=GLASS, radius_1=R, extension="e0")
    assert ext.extension and "empirical" in ext.extension
    assert ext.estimate["e0"] == pytest.approx(0.9, rel=1e-9)
    assert ext.A == pytest.approx(A_TRUE, rel=1e-7)
    assert not ext.misfit
    same = fit_restitution(G, e, 2e-4, material_1=GLASS, radius_1=R, fit=("A", "e0"))
    assert same.estimate == ext.estimate


def test_trend_tests_detect_a_wrong_model_without_sigma():
    e = 0.9 * model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    res = fit_restitution(np.geomspace(0.3, 3, 12),
                          0.9 * model_restitution(np.geomspace(0.3, 3, 12), A_TRUE,
                                                  material_1=GLASS, radius_1=R),
                          material_1=GLASS, radius_1=R)
    assert res.misfit and res.trend["spearman_p"] < 0.05
    assert len(res.residual_runs) <= 3  # a smooth systematic pattern, not noise
    del e


def test_real_data_gugan():
    g, e, sigma = read_csv(example_data())
    assert g.size == 10 and sigma is None
    assert example_data().read_text().startswith("#")
    pure = fit_restitution(g, e, material_1=BALL, radius_1=0.046, wall=True)
    ext = fit_restitution(g, e, material_1=BALL, radius_1=0.046, wall=True, fit=("A", "e0"))
    # the data set's caveats (README of the shared data): rms ~0.005 pure, ~0.001 with e0
    assert 0.003 < pure.rms < 0.006 and pure.misfit
    assert pure.trend["spearman_p"] < 0.01
    assert ext.rms < 0.0015 and not ext.misfit
    assert 0.94 < ext.estimate["e0"] < 0.98
    lo, hi = ext.A_interval
    assert lo < ext.A < hi


# --- validity -------------------------------------------------------------------------------
def test_warnings_large_b_sound_speed_and_yield():
    A = 5.0 / damping_parameter(1.0, GLASS, R, A=1.0)
    e = model_restitution(G, A, material_1=GLASS, radius_1=R)
    with pytest.warns(ValidityWarning, match="quasi-static"):
        res = fit_restitution(G, e, material_1=GLASS, radius_1=R)
    assert any("b = " in w for w in res.warnings)
    rubber = material("rubber")  # sound speed sqrt(Y/rho) = 73 m/s
    fast_g = np.array([0.5, 1.0, 2.0, 4.0])
    A_r = 0.05 / damping_parameter(1.0, rubber, 0.01, A=1.0)
    e = model_restitution(fast_g, A_r, material_1=rubber, radius_1=0.01)
    with pytest.warns(ValidityWarning, match="sound speed"):
        fit_restitution(fast_g, e, material_1=rubber, radius_1=0.01)
    vy = yield_speed(1e6, material_1=rubber, radius_1=0.01)
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    vy_glass = yield_speed(50e6, material_1=GLASS, radius_1=R)
    assert vy > 0 and 0 < vy_glass < G.max()
    with pytest.warns(ValidityWarning, match="yield speed"):
        fit_restitution(G, e, material_1=GLASS, radius_1=R, yield_stress=50e6)


def test_yield_speed_against_johnson_closed_form():
    """Johnson (1985) eq. 11.24 for a sphere on a rigid-ish flat: rho V_y^2 / Y_y =
    26 (Y_y / E*)^4 for p_0 = 1.6 Y_y, E* the contact modulus."""
    m = material("steel")
    sy = 5e8
    vy = yield_speed(sy, material_1=m, radius_1=0.01, wall=True)
    e_star = 1 / (2 * (1 - m.nu**2) / m.Y)
    assert m.rho * vy**2 / sy == pytest.approx(26 * (sy / e_star) ** 4, rel=0.02)


# --- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("speeds, e, match", [
    ([1.0, -2.0, 3.0], [0.9, 0.9, 0.9], r"^speeds\[1\] = -2.0"),
    ([1.0, 2.0, 3.0], [0.9, 1.2, 0.9], r"^e\[1\] = 1.2"),
    ([1.0, 2.0, 3.0], [0.9, 0.0, 0.9], r"^e\[1\] = 0.0"),
    ([1.0], [0.9], r"^n_points = 1 is invalid"),
    ([1.0, 2.0], [0.9, math.nan], r"^e = nan"),
])
def test_bad_input(speeds, e, match):
    with pytest.raises(InputError, match=match):
        fit_restitution(speeds, e, material_1=GLASS, radius_1=R)


def test_unsorted_and_repeated_speeds_are_fine():
    g = np.array([2.0, 0.5, 1.0, 1.0, 3.0])
    e = model_restitution(g, A_TRUE, material_1=GLASS, radius_1=R)
    res = fit_restitution(g, e, material_1=GLASS, radius_1=R)
    assert res.A == pytest.approx(A_TRUE, rel=1e-8)


@pytest.mark.parametrize("text, match", [
    ("impact_speed,e\n1,0.9\n", "column 'restitution' is missing"),
    ("# c\nimpact_speed,restitution\n1,0.9\n2,abc\n", r"'restitution' in d.csv line 4 = 'abc'"),
    ("impact_speed,restitution\n1,0.9\n-2,0.8\n", r"impact_speed\[1\] = -2.0 .*line 3"),
    ("impact_speed,restitution\n1,0.9\n2,1.5\n", r"restitution\[1\] = 1.5 .*line 3"),
    ("impact_speed,restitution\n1,0.9,3\n", "has 3 cells"),
    ("impact_speed,restitution\n", "no data rows"),
    ("impact_speed,restitution,sigma\n1,0.9,0.01\n2,0.8,0\n", r"sigma\[1\] = 0.0 .*line 3"),
    ("impact_speed,restitution\n1,0.9\n2,inf\n", "must be finite"),
])
def test_read_csv_errors(tmp_path, text, match):
    p = tmp_path / "d.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_csv(p)


# --- materials with a fitted A ------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_saved_fitted_material_round_trips_and_drives_collide(tmp_path, suffix):
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    res = fit_restitution(G, e, 1e-3, material_1=GLASS, radius_1=R)
    mat = res.as_material("glass (fitted)", GLASS)
    path = save_materials(tmp_path / f"m{suffix}", mat)
    save_materials(path, material("steel").replace(name='odd "name" ü'))  # merge
    back = load_materials(path)
    assert back["glass (fitted)"] == mat
    assert back['odd "name" ü'].Y == material("steel").Y
    assert mat.A == res.A and mat.A_stderr == res.A_stderr and "collide fit" in mat.A_source
    # scale: A' = sqrt(alpha) A and its uncertainty alike
    s = collide.scale(mat, 0.25)
    assert s.A == pytest.approx(0.5 * mat.A) and s.A_stderr == pytest.approx(0.5 * mat.A_stderr)
    # the restitution library and the DEM's contact need nothing else
    assert restitution_for(1.0, mat, R) == pytest.approx(
        restitution_for(1.0, GLASS, R, A=A_TRUE), rel=1e-7)


def test_cli_fit_real_data_json_plot_and_save(tmp_path, capsys):
    out_png, mats = tmp_path / "fit.png", tmp_path / "mats.toml"
    rc = main(["fit", str(example_data()), "--radius", "0.046", "--wall", "--Y", "2e9",
               "--nu", "0.35", "--rho", "1110", "--fit", "A,e0", "--json", "--plot",
               str(out_png), "--save-material", "croquet", "--out", str(mats)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("A", "A_stderr", "A_interval", "chi2_dof", "n_points", "e0", "correlation"):
        assert key in d
    assert d["n_points"] == 10 and d["extension"]
    assert out_png.stat().st_size > 10_000
    saved = load_materials(mats)["croquet"]
    assert saved.A == pytest.approx(d["A"]) and saved.rho == 1110.0
    # the saved material feeds collide design
    rc = main(["design", "--material", "croquet", "--materials", str(mats), "--alpha", "0.5",
               "--speeds", "0.5", "6", "--radius", "0.046", "--json"])
    assert rc == 0
    dd = json.loads(capsys.readouterr().out)
    assert dd["required_A"] == pytest.approx(math.sqrt(0.5) * d["A"])


def test_cli_fit_text_reports_misfit(capsys):
    rc = main(["fit", str(example_data()), "--radius", "0.046", "--wall", "--Y", "2e9",
               "--nu", "0.35", "--rho", "1110"])
    out = capsys.readouterr().out
    assert rc == 0 and "MISFIT" in out and "--fit A,e0" in out


@pytest.mark.parametrize("argv, match", [
    (["--radius", "0.01"], "material = None"),
    (["--radius", "0.01", "--material", "stel"], "closest: steel"),
    (["--radius", "-1", "--material", "steel"], "radius_1 = -1.0"),
    (["--radius", "0.01", "--material", "steel", "--fit", "A,Q"], "fit = 'Q'"),
    (["--radius", "0.01", "--material", "steel", "--fit", "A,Y"], "durations"),
    (["--radius", "0.01", "--material", "steel", "--out", "x.toml"], "save_material"),
    (["--radius", "0.01", "--material", "steel", "--plot", "/no/such/dir/x.png"], "plot = "),
])
def test_cli_fit_bad_input_is_one_line_exit_2(capsys, argv, match):
    rc = main(["fit", str(example_data())] + argv)
    err = capsys.readouterr().err
    assert rc == 2 and match in err and err.count("\n") == 1


def test_cli_fit_bad_csv(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("impact_speed,restitution\n1.0,0.9\n2.0,x\n")
    rc = main(["fit", str(p), "--radius", "0.01", "--material", "glass"])
    err = capsys.readouterr().err
    assert rc == 2 and "line 3" in err and "'restitution'" in err


def test_result_is_frozen():
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R)
    res = fit_restitution(G, e, material_1=GLASS, radius_1=R)
    with pytest.raises(Exception):
        res.estimate = {}
    with pytest.raises(ValueError):
        res.residuals[0] = 1.0


def test_calibration_example_quick(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "paper_figures" / "calibration_example.py"
    spec = importlib.util.spec_from_file_location("calibration_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    d = mod.main(out_dir=tmp_path, quick=True)
    for ext in ("png", "pdf", "json", "md"):
        assert (tmp_path / f"calibration_example.{ext}").stat().st_size > 0
    doc = json.loads((tmp_path / "calibration_example.json").read_text())
    assert {"parameters", "provenance", "data"} <= set(doc)
    pure, ext = d["gugan"]["viscoelastic"], d["gugan"]["with_e0"]
    assert pure["misfit"] and not ext["misfit"] and ext["extension"]
    assert ext["rms"] < pure["rms"] / 3
    # A scales as Y^(-2/5) at fixed data (b depends on A Y^(2/5) only)
    a = d["gugan"]["A_with_e0_at_assumed_Y"]
    assert a["4e+09"] / a["1e+09"] == pytest.approx(4 ** -0.4, rel=1e-6)
    if "lammps" in d:
        assert abs(d["lammps"]["relative_error"]) < 2e-5
        g, e, _ = read_csv(d["lammps"]["csv"])
        assert g.size == 6


def test_geometric_end_round_trip():
    e = model_restitution(G, A_TRUE, material_1=GLASS, radius_1=R, end="geometric")
    np.testing.assert_allclose(e, restitution_for(G, GLASS, R, A=A_TRUE, end="geometric"),
                               rtol=1e-14)
    res = fit_restitution(G, e, material_1=GLASS, radius_1=R, end="geometric")
    assert res.A == pytest.approx(A_TRUE, rel=1e-8) and res.end == "geometric"
    # the force-end model on geometric-end data is a different A, and a detectable misfit
    other = fit_restitution(G, e, 1e-6, material_1=GLASS, radius_1=R)
    assert abs(other.A / A_TRUE - 1) > 1e-3 and other.misfit


def test_cli_fit_A_and_Y_from_a_duration_column(tmp_path, capsys):
    true = GLASS.replace(Y=1.5 * GLASS.Y)
    c = collision_for(G, true, R, A=A_TRUE)
    p = tmp_path / "with_tau.csv"
    rows = "\n".join(f"{g!r},{e!r},{t!r}" for g, e, t in
                     zip(G.tolist(), c["e"].tolist(), c["duration_s"].tolist()))
    p.write_text("# synthetic\nimpact_speed,restitution,duration\n" + rows + "\n")
    rc = main(["fit", str(p), "--radius", str(R), "--material", "glass", "--fit", "A,Y",
               "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert d["Y"] == pytest.approx(true.Y, rel=1e-6) and d["A"] == pytest.approx(A_TRUE, rel=1e-6)
    assert {"Y_stderr", "correlation"} <= set(d)


def test_csv_with_bom_and_capitalised_header(tmp_path):
    p = tmp_path / "excel.csv"
    p.write_bytes("\ufeffImpact_Speed, Restitution ,Sigma\n1.0,0.9,0.01\n2.0,0.85,0.01\n"
                  .encode("utf-8"))
    g, e, s = read_csv(p)
    np.testing.assert_array_equal(g, [1.0, 2.0])
    np.testing.assert_array_equal(s, [0.01, 0.01])


def test_sigma_of_the_wrong_shape():
    with pytest.raises(InputError, match="^sigma has shape"):
        fit_restitution(G, np.full(G.size, 0.9), [0.1, 0.2], material_1=GLASS, radius_1=R)


def test_a_saved_fitted_material_runs_in_the_dem(tmp_path):
    """Fit -> save -> load -> DEM: the DEM's head-on collisions with the loaded material
    reproduce the fitted e(v) to the DEM's accuracy at its default step (1e-4,
    tests/test_dem_collision.py)."""
    from collide.dem import Scene, advance, collision_time, initial_state, suggest_timestep

    chute, r = material("chute"), 0.05
    g = np.array([0.3, 1.0, 3.0])
    e = model_restitution(g, chute.A, material_1=chute, radius_1=r)
    res = fit_restitution(g, e, material_1=chute.replace(A=None), radius_1=r)
    path = save_materials(tmp_path / "fitted.toml", res.as_material("fitted chute", chute))
    fitted = load_materials(path)["fitted chute"]
    for v, e_fit in zip(g, res.model):
        s = Scene(positions=[[0.5, 0.3], [0.5, 0.3 + 2 * r]], radii=(r, r),
                  base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=fitted,
                  mu=0.0, gravity=0.0, velocities=[[0.0, v / 2], [0.0, -v / 2]],
                  impact_speed=v, friction=False, rotation=False)
        dt = suggest_timestep(s)
        n = int(1.6 * collision_time(s) / dt) + 5
        st = advance(s, initial_state(s), n, dt)
        e_dem = (st.velocities[1, 1] - st.velocities[0, 1]) / v
        assert abs(e_dem - e_fit) < 1e-4
