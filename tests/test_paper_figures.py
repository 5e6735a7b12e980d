"""The paper_figures scripts in their quick mode: files written, and the paper's numbers.

The reference values below are typed in from the paper (Tables I-II, the worked
example) independently of the scripts' own copies, so a wrong script fails here.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from collide.cli import main as cli_main
from collide.cli.reproduce import SCRIPTS, figures_dir, load


def _written(out, stem, exts=("png", "pdf", "json")):
    for ext in exts:
        p = out / f"{stem}.{ext}"
        assert p.is_file() and p.stat().st_size > 0, p


def _doc(out, stem):
    d = json.loads((out / f"{stem}.json").read_text())
    assert {"parameters", "provenance", "data"} <= set(d)
    return d


# Table I of the paper in its own units.
_TABLE1 = {  # column: (plane length m, diameter m, rho g/cm3, Y/(1-nu2) GPa, A s, mu)
    "original": (10.0, 0.10, 2.0, 8.0, 2e-5, 0.1),
    "scaled I": (0.625, 0.00625, 2.0, 0.5, 5e-6, 0.1),
    "scaled II": (160.0, 1.60, 2.0, 128.0, 8e-5, 0.1),
}


def test_every_script_exists_and_has_main():
    d = figures_dir()
    for name in SCRIPTS:
        assert (d / f"{name}.py").is_file(), name


def test_table1(tmp_path):
    res = load("table1_materials").main(out_dir=tmp_path, quick=True)
    _written(tmp_path, "table1_materials", ("png", "pdf", "json", "csv", "tex", "txt"))
    for col, (L, d, rho, E, A, mu) in _TABLE1.items():
        c = res["table"][col]
        assert c["plane length"] == pytest.approx(L, rel=1e-12)
        assert c["particle diameter"] == pytest.approx(d, rel=1e-12)
        assert c["rho"] / 1e3 == pytest.approx(rho, rel=1e-12)
        assert c["Y/(1-nu^2)"] / 1e9 == pytest.approx(E, rel=1e-12)
        assert c["A"] == pytest.approx(A, rel=1e-12)
        assert c["mu"] == pytest.approx(mu, rel=1e-12)
    saved = _doc(tmp_path, "table1_materials")["data"]["table"]
    assert saved["scaled II"]["A"] == pytest.approx(8e-5)
    assert "0.625" in (tmp_path / "table1_materials.txt").read_text()


def test_table2(tmp_path):
    import sympy as sp

    res = load("table2_scaling").main(out_dir=tmp_path, quick=True)
    _written(tmp_path, "table2_scaling", ("png", "pdf", "json", "tex", "txt"))
    a = sp.Symbol("alpha", positive=True)
    expected = {"all lengths": a, "time": sp.sqrt(a), "elastic constant": a,
                "dissipative constant": sp.sqrt(a)}
    rows = {r["quantity"]: r for r in res["rows"]}
    for name, factor in expected.items():
        got = sp.sympify(rows[name]["factor"], locals={"alpha": a})
        assert sp.simplify(got - factor) == 0, name
        assert rows[name]["agrees_with_paper"] is True
    mu = next(r for q, r in rows.items() if q.startswith("friction"))
    assert sp.sympify(mu["factor"]) == 1
    tex = (tmp_path / "table2_scaling.tex").read_text()
    assert r"\sqrt{\alpha}" in tex


def test_plexiglass_example(tmp_path):
    d = load("plexiglass_example").main(out_dir=tmp_path, quick=True)
    _written(tmp_path, "plexiglass_example", ("png", "pdf", "json", "csv", "txt"))
    # the paper: 2.92e7 -> ~0.29e7 (plexiglass 0.30e7), t' = 31.6 s
    assert d["steel_elastic_constant"] == pytest.approx(2.92e7, rel=2e-3)
    assert d["required_elastic_constant"] == pytest.approx(0.292e7, rel=2e-3)
    assert d["plexiglass"]["elastic_constant"] == pytest.approx(0.30e7, rel=0.02)
    assert d["scaled_time"] == pytest.approx(31.6, abs=0.05)
    assert d["scaled_length"] == pytest.approx(1.0)
    # honest ranking: ordered by |log mismatch|, plexiglass within 5 %
    mism = [abs(math.log1p(r["relative_mismatch"])) for r in d["ranking"]]
    assert mism == sorted(mism)
    assert abs(d["plexiglass"]["relative_mismatch"]) < 0.05
    assert d["plexiglass"]["rank"] <= 2
    # b ∝ E^(2/5) at fixed A
    p = d["plexiglass"]
    assert p["b_relative_change_at_required_A"] == pytest.approx(
        (1 + p["relative_mismatch"]) ** 0.4 - 1, rel=1e-9)


def test_reproduce_cli_rejects_unknown_script(capsys):
    assert cli_main(["reproduce", "--only", "nope"]) == 2
    assert "unknown" in capsys.readouterr().err


def test_reproduce_cli_runs_a_subset(tmp_path, capsys):
    code = cli_main(["reproduce", "--quick", "--out", str(tmp_path),
                     "--only", "table1_materials,table2_scaling"])
    assert code == 0
    assert (tmp_path / "table1_materials.png").is_file()
    assert (tmp_path / "table2_scaling.json").is_file()
    assert not (tmp_path / "plexiglass_example.json").exists()


def test_restitution_vs_alpha(tmp_path):
    res = load("restitution_vs_alpha").main(out_dir=tmp_path, quick=True)
    _written(tmp_path, "restitution_vs_alpha", ("png", "pdf", "json", "csv"))
    s, c, a = res["summary"], res["curves"], res["alphas"]
    assert a.min() == pytest.approx(1e-2) and a.max() == pytest.approx(1e2)
    # correct scaling: flat, for both end criteria
    for end in ("force", "geometric"):
        assert np.ptp(c[f"correct_{end}"]) < 1e-9
    # LAMMPS (literature.md): two equal chute spheres at 1 m/s, limit_damping: e = 0.850200
    assert s["e0"]["force"] == pytest.approx(0.850200, abs=5e-5)
    assert c["correct_force"][0] == pytest.approx(0.850200, abs=5e-5)
    # naive scaling: b ~ alpha^(-9/10); smaller systems more damped, monotone in alpha
    assert np.allclose(res["b_naive"] / s["b0"], a ** -0.9, rtol=1e-12)
    for end in ("force", "geometric"):
        e = c[f"naive_{end}"]
        assert np.all(np.diff(e) > 0)
        assert e[0] < 0.1 and e[-1] > 0.99
    m = s["paper_alphas"]
    assert m["1/16"]["e_naive_force"] < s["e0"]["force"] < m["16"]["e_naive_force"] \
        < m["49"]["e_naive_force"]
    # the published approximations against the exact curve
    b, ex = res["b"], res["exact"]
    small = b < 0.01
    ram = res["approx"]["Ramirez series (2nd order)"]
    assert np.max(np.abs(ram - ex["geometric"])[small]) < 1e-4
    assert np.max(np.abs(res["approx"]["Pade [3/6]"] - ex["force"])) < 2e-3
    assert np.max(np.abs(res["approx"]["Pade [1/4]"] - ex["force"])) < 2e-2


# --- the chute (Fig. 1, Fig. 2) at the quick size: 100 spheres on a 1 m plane ---------------
@pytest.fixture(scope="module")
def chute_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("chute")
    res = load("fig2_density_profile").main(out_dir=out, quick=True, progress=False)
    return out, res


def test_fig2_quick_files(chute_out):
    out, _ = chute_out
    _written(out, "fig2_density_profile_quick", ("png", "pdf", "json", "csv"))
    s = _doc(out, "fig2_summary_quick")
    assert s["parameters"]["size"] == "quick"
    assert {"collapse_metric", "noise", "comparisons", "steady_state", "checks"} <= set(s["data"])
    # every run left a results folder with its scene and checkpoint
    for key in s["data"]["runs"]:
        folder = out / "chute_runs" / "quick" / key
        assert (folder / "scene.json").is_file() and (folder / "checkpoint.npz").is_file()


def test_fig2_quick_correct_scaling_collapses(chute_out):
    _, res = chute_out
    s, prof = res["summary"], res["profiles"]
    noise = s["noise"]["level"]
    assert 0 < noise < 0.2
    for key in ("correct_alpha1_16", "correct_alpha16"):
        # recomputed here from the profiles, heights already divided by alpha
        p, q = prof["original_seed0"]["phi"], prof[key]["phi"]
        np.testing.assert_allclose(prof[key]["z"], prof["original_seed0"]["z"], rtol=1e-9)
        m = (p > 0.01) | (q > 0.01)
        D = np.sqrt(np.mean((p[m] - q[m]) ** 2))
        assert D == pytest.approx(s["comparisons"][key]["D"], rel=1e-9)
        assert D <= noise
        # the mass centre of the correctly scaled flow is the original's, within noise
        zc = prof[key]["scalars"]["centre_of_mass"]
        assert zc == pytest.approx(prof["original_seed0"]["scalars"]["centre_of_mass"],
                                   abs=max(0.03, 3 * s["original_scalars_se"]["centre_of_mass"]))
    assert s["checks"]["correct_scaling_collapses"]


def test_fig2_quick_naive_deviations(chute_out):
    _, res = chute_out
    s, prof = res["summary"], res["profiles"]
    c = s["comparisons"]
    # alpha = 16 (more elastic: e = 0.986 against 0.85) is more dilute and thicker, beyond noise
    assert c["naive_alpha16"]["D"] > 3 * s["noise"]["level"]
    assert c["naive_alpha16"]["scalars"]["bulk_solid_fraction"]["difference"] < 0
    assert c["naive_alpha16"]["scalars"]["h95"]["difference"] > 0
    assert prof["naive_alpha16"]["scalars"]["bulk_solid_fraction"] \
        < prof["original_seed0"]["scalars"]["bulk_solid_fraction"] - 0.05
    # alpha = 49 for twice the time: no steady state
    assert not s["steady_state"]["naive_alpha49"]["verdict"]
    assert s["checks"]["naive49_not_steady"]
    assert s["checks"]["naive16_more_dilute"] and s["checks"]["naive16_thicker"]


def test_fig2_quick_rerun_reads_finished_runs(chute_out):
    out, _ = chute_out
    import _chute  # on sys.path via load()

    r = _chute.run_case(_chute.cases("quick")[0], "quick", out, progress=False)
    assert r["record"]["read_back"] is True
    assert r["record"]["steps"] > 0


def test_fig1_quick_snapshot(chute_out):
    out, _ = chute_out
    d = load("fig1_snapshot").main(out_dir=out, quick=True, progress=False)
    _written(out, "fig1_snapshot_quick", ("png", "pdf", "json"))
    assert d["positions"].shape == (100, 2)
    assert d["time"] == pytest.approx(20.0, abs=0.2)
    assert 0 < d["speed_mean"] < 10


def test_work_precision(tmp_path):
    d = load("work_precision").main(out_dir=tmp_path, quick=True)
    _written(tmp_path, "work_precision", ("png", "pdf", "json", "csv"))
    m = d["methods"]
    fast = [v for k, v in m.items() if k.startswith("fast")]
    assert fast and all(v["max_abs_error"] < 1e-9 for v in fast)
    pade = {k: v for k, v in m.items() if "3/6" in k}
    assert pade and all(v["max_abs_error"] < 2e-3 for v in pade.values())
    assert all(v["seconds_per_eval"] > 0 for v in m.values())


def test_batch_of_jobs_keeps_task_order_and_stops_on_kill():
    """_jobs.Batch (``--jobs``): results in the order of the tasks whatever order the
    processes finish in; ``close(kill=True)`` stops running jobs at once."""
    import time

    load("fig2_density_profile")  # puts paper_figures/ on sys.path
    import _jobs

    batch = _jobs.Batch(pow, [(2, 10), (3, 2), (5, 1)], jobs=2)
    assert batch.results() == [1024, 9, 5]
    assert _jobs.Batch(pow, [(2, 3)], jobs=1).results() == [8]
    slow = _jobs.Batch(time.sleep, [(60,), (60,), (60,)], jobs=2)
    time.sleep(2.0)  # the two workers are sleeping now
    t0 = time.perf_counter()
    slow.close(kill=True)
    assert time.perf_counter() - t0 < 20.0
