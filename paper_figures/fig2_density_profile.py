"""Fig. 2 of the paper: density profiles of the chute flow, correct against naive scaling.

Runs (resumable, see ``_chute.py``): the original chute with two seeds, its correct
scalings I (alpha = 1/16) and II (alpha = 16), the naive scalings alpha = 1/16 and 16
(lengths only, material kept), and the naive alpha = 49 run for twice the time. Heights
are divided by alpha and times by sqrt(alpha), so that the profiles overlay.

What is measured (``fig2_summary.json``):

* profile distance D(p, q): RMS over height bins (where either profile exceeds 0.01)
  of the solid-fraction difference, heights in the original's units;
* noise: the averaging window [t_avg, T] is cut into blocks; the block means give each
  profile's standard error per bin, and sigma(p, q) = RMS of sqrt(se_p^2 + se_q^2) is
  the expected D between two independent realizations. The noise level is 2 sigma
  (about 95 %). It is checked against the measured D between two seeds of the original;
* collapse: D(correct, original) against the noise;
* naive deviations: bulk solid fraction (mean of phi over 2 d <= z <= z_cm of the
  original) and flow thickness (height below which 95 % of the solid lies, and the
  centre of mass), each with its block standard error, as differences from the original
  in units of their combined standard error;
* steady-state verdicts: :func:`collide.dem.steady_state` (a linear trend over the
  second half of a run within 2 x the residual noise) on the kinetic energy and the
  mean height of every run.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _chute  # noqa: E402
import _common  # noqa: E402

N_BLOCKS = 5
BIN_DIAMETERS = 0.1  # bin width in mean diameters
TOP_DIAMETERS = 150.0  # profile top in mean diameters (dilute naive flows rise high)
MASK = 0.01  # bins where either profile exceeds this enter D


def _profile(frames, alpha, bin_width, height, t0, t1):
    from collide.dem import time_averaged_profiles

    p = time_averaged_profiles(frames, bin_width=bin_width * alpha, height=height * alpha,
                               t_min=t0, t_max=t1)
    return p.height / alpha, p.solid_fraction, p.n_frames


def _scalars(z, phi, band):
    """Bulk solid fraction in ``band`` [m], centre-of-mass height and h_95 [m]."""
    k = (z >= band[0]) & (z <= band[1])
    bulk = float(phi[k].mean())
    w = phi / phi.sum()
    zcm = float(np.sum(w * z))
    cum = np.cumsum(w)
    h95 = float(np.interp(0.95, cum, z))
    return {"bulk_solid_fraction": bulk, "centre_of_mass": zcm, "h95": h95}


def _distance(p, q):
    m = (p > MASK) | (q > MASK)
    return float(np.sqrt(np.mean((p[m] - q[m]) ** 2)))


def _sigma(p, q, se_p, se_q):
    m = (p > MASK) | (q > MASK)
    return float(np.sqrt(np.mean(se_p[m] ** 2 + se_q[m] ** 2)))


def analyse(runs, size):
    """Profiles, scalars and their standard errors for every run."""
    from collide.dem import load_frames, steady_state

    p = _chute.SIZES[size]
    d = float(np.mean(runs["original_seed0"]["scene"].radii)) * 2.0
    bw, top = BIN_DIAMETERS * d, TOP_DIAMETERS * d
    out = {}
    for key, r in runs.items():
        case, scene, folder = r["case"], r["scene"], r["folder"]
        a, tu = case.alpha, math.sqrt(case.alpha)
        frames = load_frames(folder)
        t_end = float(frames.times[-1])
        series = r["series"]
        t = series["t"] / tu
        ke = (series["kinetic_translational"] + series["kinetic_rotational"]) \
            / scene.masses.sum() / a  # per unit mass, in the original's units [m^2/s^2]
        zc = series["mean_height"] / a
        half = 0.5 * t_end / tu
        stopped = r["record"]["stopped"]
        verdicts = {"kinetic_energy": steady_state(t, ke, half).as_dict(),
                    "mean_height": steady_state(t, zc, half).as_dict()}
        if stopped:  # a run that ended on an overlap is not steady, whatever its tail says
            for v in verdicts.values():
                v["steady"] = False
                v["stopped"] = stopped
        entry = {"case": case, "series": {"t": t, "ke_per_mass": ke, "mean_height": zc},
                 "steady": verdicts, "frames_times": frames.times / tu,
                 "stopped_at": (r["record"].get("stopped_time") or t_end) / tu if stopped
                 else None, "data_until": t_end / tu}
        if case.time_factor == 1.0:
            t0, t1 = p["t_avg"] * tu, t_end
            if stopped and t1 < scene.duration:  # stopped early: its last quarter
                t0 = 0.75 * t1
                entry["late_window_of_stopped_run"] = True
            z, phi, nf = _profile(frames, a, bw, top, t0, t1)
            edges = np.linspace(t0, t1, N_BLOCKS + 1)
            blocks = [_profile(frames, a, bw, top, edges[i], edges[i + 1])[1]
                      for i in range(N_BLOCKS)]
            blocks = np.array(blocks)
            se = blocks.std(axis=0, ddof=1) / math.sqrt(N_BLOCKS)
            entry.update(z=z, phi=phi, se=se, blocks=blocks, n_frames=nf,
                         window=[t0 / tu, t1 / tu])
        else:  # the alpha = 49 run: its instantaneous profile at the end
            z, phi, _ = _profile(frames, a, bw, top, frames.times[-1], frames.times[-1])
            # and a late average for reference (last tenth of the run)
            entry.update(z=z, phi=phi, se=None, n_frames=1, window=[frames.times[-1] / tu] * 2,
                         instantaneous=True)
        out[key] = entry
    # scalar band from the original
    z0, phi0 = out["original_seed0"]["z"], out["original_seed0"]["phi"]
    band = [2.0 * d, _scalars(z0, phi0, [0.0, np.inf])["centre_of_mass"]]
    for e in out.values():
        e["scalars"] = _scalars(e["z"], e["phi"], band)
        if e.get("blocks") is not None:
            sb = [_scalars(e["z"], b, band) for b in e["blocks"]]
            e["scalars_se"] = {k: float(np.std([s[k] for s in sb], ddof=1) / math.sqrt(N_BLOCKS))
                               for k in e["scalars"]}
        else:
            e["scalars_se"] = {k: 0.0 for k in e["scalars"]}
    return out, {"mean_diameter": d, "bin_width": bw, "top": top, "bulk_band": band}


def _height_at(prof, key, t):
    ser = prof[key]["series"]
    return float(np.interp(t, ser["t"], ser["mean_height"]))


def summarise(prof, geometry, records, size):
    o0 = prof["original_seed0"]
    seeds = [k for k in prof if k.startswith("original_seed")]
    ref = o0
    noise_pairs = {}
    for k in seeds[1:]:
        o = prof[k]
        noise_pairs[k] = {"D": _distance(ref["phi"], o["phi"]),
                          "sigma": _sigma(ref["phi"], o["phi"], ref["se"], o["se"])}
    # the noise level: the larger of 2 sigma (block standard errors) and the measured
    # difference between two realizations of the original
    sig = max(v["sigma"] for v in noise_pairs.values())
    d_seed = max(v["D"] for v in noise_pairs.values())
    noise = max(2.0 * sig, d_seed)

    def compare(key):
        e = prof[key]
        se = e["se"] if e["se"] is not None else np.zeros_like(e["phi"])
        D = _distance(ref["phi"], e["phi"])
        s = _sigma(ref["phi"], e["phi"], ref["se"], se)
        dev = {}
        for q, v in e["scalars"].items():
            dq = v - ref["scalars"][q]
            err = math.hypot(ref["scalars_se"][q], e["scalars_se"][q])
            # floor the error at the seed-to-seed difference of that scalar
            seed_q = max(abs(prof[k]["scalars"][q] - ref["scalars"][q]) for k in seeds[1:])
            err = max(err, seed_q)
            dev[q] = {"value": v, "original": ref["scalars"][q], "difference": dq,
                      "relative_difference": dq / ref["scalars"][q],
                      "standard_error": err, "z": dq / err if err > 0 else math.inf}
        return {"D": D, "sigma": s, "D_over_noise": D / noise, "max_abs_difference":
                float(np.max(np.abs(ref["phi"] - e["phi"]))), "scalars": dev}

    comp = {k: compare(k) for k in prof if k != "original_seed0"}
    collapse = {k: comp[k] for k in ("correct_alpha1_16", "correct_alpha16")}
    collapse_metric = max(v["D"] for v in collapse.values())
    n16, n1_16, n49 = comp["naive_alpha16"], comp["naive_alpha1_16"], comp["naive_alpha49"]

    def sig_dir(c, q, sign):
        s = c["scalars"][q]
        return bool(np.sign(s["difference"]) == sign and abs(s["z"]) > 2.0)

    # the verdict is the test on the mean height (the first moment of the density profile,
    # what Fig. 2 is about); the kinetic-energy test is reported beside it
    t_common = min(prof[k]["data_until"] for k in ("naive_alpha16", "naive_alpha49"))
    steady = {k: {"verdict": e["steady"]["mean_height"]["steady"],
                  "kinetic_energy": e["steady"]["kinetic_energy"]["steady"],
                  "mean_height": e["steady"]["mean_height"]["steady"],
                  "kinetic_energy_relative_drift": e["steady"]["kinetic_energy"]["trend"]
                  / e["steady"]["kinetic_energy"]["mean"],
                  "mean_height_relative_drift": e["steady"]["mean_height"]["trend"]
                  / e["steady"]["mean_height"]["mean"]} for k, e in prof.items()}
    checks = {
        "block_errors_cover_replica_difference": bool(d_seed <= 2.0 * sig),
        "correct_scaling_collapses": bool(collapse_metric <= noise),
        "naive16_more_dilute": sig_dir(n16, "bulk_solid_fraction", -1),
        "naive16_thicker": sig_dir(n16, "h95", +1) or sig_dir(n16, "centre_of_mass", +1),
        "naive1_16_denser_bulk": sig_dir(n1_16, "bulk_solid_fraction", +1),
        "naive1_16_thinner": sig_dir(n1_16, "h95", -1) or sig_dir(n1_16, "centre_of_mass", -1),
        "naive16_beyond_noise": bool(n16["D"] > noise),
        "naive1_16_beyond_noise": bool(n1_16["D"] > noise),
        # at the same (original) time, the last one both runs hold
        "naive49_dilates_faster_than_naive16": bool(_height_at(prof, "naive_alpha49", t_common)
                                                    > _height_at(prof, "naive_alpha16", t_common)),
        "original_steady": all(steady[k]["verdict"] for k in seeds),
        "correct_runs_steady": all(steady[k]["verdict"]
                                   for k in ("correct_alpha1_16", "correct_alpha16")),
        "naive16_steady": bool(steady["naive_alpha16"]["verdict"]),
        "naive1_16_steady": bool(steady["naive_alpha1_16"]["verdict"]),
        "naive49_not_steady": not steady["naive_alpha49"]["verdict"],
    }
    return {
        "size": size, "geometry": geometry,
        "metric": "D = RMS over height bins (phi > 0.01 in either) of the solid-fraction "
                  "difference; heights / alpha",
        "noise": {"definition": "max(2 sigma, D(original, replica)); sigma = RMS over bins "
                                "of the combined block standard error "
                                f"({N_BLOCKS} time blocks of the averaging window) of two "
                                "realizations; the replica is the original with its initial "
                                f"positions moved by <= {_chute.REPLICA_JITTER} d",
                  "level": noise, "sigma": sig, "seed_to_seed_D": d_seed,
                  "seed_to_seed_D_over_noise": d_seed / noise, "pairs": noise_pairs},
        "collapse_metric": collapse_metric, "collapse_over_noise": collapse_metric / noise,
        "comparisons": comp, "steady_state": steady,
        "steady_state_details": {k: e["steady"] for k, e in prof.items()},
        "original_scalars": ref["scalars"], "original_scalars_se": ref["scalars_se"],
        "checks": checks,
        "mean_height_at_common_time": {
            "t": t_common, **{k: _height_at(prof, k, t_common)
                              for k in ("original_seed0", "naive_alpha16", "naive_alpha49")}},
        "stopped_at_original_time_s": {k: e["stopped_at"] for k, e in prof.items()
                                       if e.get("stopped_at") is not None},
        "profile_windows_original_time_s": {k: e["window"] for k, e in prof.items()},
        "runs": {k: r for k, r in records.items()},
    }


def plot(prof, summary, out, size):
    plt = _common.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.0), gridspec_kw={"width_ratios": [1.4, 1, 1]})
    ax = axes[0]
    style = {
        "original_seed0": dict(color="k", lw=3.0, ls="-"),
        "original_seed1": dict(color="0.55", lw=1.2, ls="-"),
        "original_seed2": dict(color="0.75", lw=1.0, ls="-"),
        "correct_alpha1_16": dict(color="tab:cyan", lw=1.2, ls=(0, (4, 2))),
        "correct_alpha16": dict(color="tab:olive", lw=1.2, ls=(0, (1, 1.5))),
        "naive_alpha1_16": dict(color="tab:blue", lw=1.5, ls="--"),
        "naive_alpha16": dict(color="tab:red", lw=1.5, ls="-."),
        "naive_alpha49": dict(color="tab:purple", lw=0.9, ls="-"),
    }
    for key, e in prof.items():
        lab = e["case"].label + (" (instantaneous)" if e.get("instantaneous") else "")
        if e.get("stopped_at") is not None:
            lab += f", stopped at t = {e['stopped_at']:.1f} s"
            if e.get("late_window_of_stopped_run"):
                lab += f" (mean over {e['window'][0]:.1f}–{e['window'][1]:.1f} s)"
        ax.plot(e["z"], e["phi"], label=lab, **style.get(key, {}))
    o = prof["original_seed0"]
    ax.fill_between(o["z"], o["phi"] - summary["noise"]["level"],
                    o["phi"] + summary["noise"]["level"], color="0.85", lw=0,
                    label="original ± noise level (2σ)", zorder=0)
    ax.set_xlim(0, 4.0 * o["scalars"]["h95"])
    # inset: the free surface, where the collapse and the naive alpha = 1/16 shift show
    ins = ax.inset_axes([0.45, 0.27, 0.30, 0.28])
    h = o["scalars"]["h95"]
    for key in ("original_seed0", "original_seed1", "correct_alpha1_16", "correct_alpha16",
                "naive_alpha1_16"):
        if key in prof:
            ins.plot(prof[key]["z"], prof[key]["phi"], **style.get(key, {}))
    ins.fill_between(o["z"], o["phi"] - summary["noise"]["level"],
                     o["phi"] + summary["noise"]["level"], color="0.85", lw=0, zorder=0)
    ins.set_xlim(0.8 * h, 1.1 * h)
    ins.set_ylim(0.0, 0.85)
    ins.tick_params(labelsize=6)
    ins.set_title("free surface", fontsize=6)
    ax.set_xlabel("height above the base / α  [m]")
    ax.set_ylabel("2D solid fraction")
    ax.set_title(f"Fig. 2: density profiles ({size} size)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper right")
    for ax, (q, ylab) in zip(axes[1:], [("ke_per_mass", "kinetic energy per mass / α  [m²/s²]"),
                                        ("mean_height", "mean height / α  [m]")]):
        for key, e in prof.items():
            st = dict(style.get(key, {}))
            st["lw"] = min(st.get("lw", 1.0), 1.2)
            ax.plot(e["series"]["t"], e["series"][q], **st)
        ax.set_xlabel("time / √α  [s]")
        ax.set_ylabel(ylab)
        w = prof["original_seed0"]["window"]
        ax.axvspan(w[0], w[1], color="0.92", zorder=0)
    axes[1].set_title("relaxation (grey: averaging window)", fontsize=9)
    lines = []
    for k, v in summary["steady_state"].items():
        lines.append(f"{prof[k]['case'].label}: {'steady' if v['verdict'] else 'NOT steady'}"
                     f" (KE test: {'pass' if v['kinetic_energy'] else 'fail'})")
    axes[2].text(0.30, 0.80, "steady-state test on the mean height,\nsecond half of each run:\n"
                 + "\n".join(lines), transform=axes[2].transAxes, va="top", fontsize=6,
                 bbox=dict(facecolor="white", alpha=0.8, lw=0))
    axes[2].set_yscale("log")
    axes[1].set_yscale("log")
    fig.tight_layout()
    _common.save_figure(fig, out, "fig2_density_profile" + ("" if size == "default"
                                                            else f"_{size}"))


def start(out_dir=None, quick=False, full=False, progress=True, jobs=None):
    """Submit the Fig. 2 runs to ``jobs`` processes now (a :class:`_jobs.Batch`, for
    :func:`main`'s ``started``); the caller may work while they go."""
    import _jobs

    out = _common.out_dir(out_dir)
    size = _chute.size_of(quick, full)
    jobs = _jobs.default_jobs() if jobs is None else jobs
    case_list = _chute.cases(size)
    # longest first (sphere-steps; the naive alpha = 1/16 run is 40 % of the work), so
    # that the processes finish together; per-run progress bars only when the runs go
    # one at a time (else they interleave)
    first = sorted(range(len(case_list)), key=lambda i: -_chute.cost(case_list[i], size))
    tasks = [(case_list[i], size, out, progress and jobs == 1) for i in first]
    batch = _jobs.Batch(_chute.run_case, tasks, jobs)
    batch.order, batch.size, batch.t0 = first, size, time.perf_counter()
    return batch


def main(out_dir=None, quick=False, full=False, progress=True, jobs=None,
         started=None) -> dict:
    """Run (or resume) the Fig. 2 runs, measure, plot and write fig2_summary.json.

    ``jobs``: runs at once, in separate processes (default: the number of cores;
    1: one after the other in this process). Each run keeps its own resumable
    results folder, so the result does not depend on ``jobs``. ``started``: the
    batch of :func:`start` (same arguments), if the runs were submitted earlier."""
    from tqdm.auto import tqdm

    out = _common.out_dir(out_dir)
    batch = started if started is not None else start(out_dir, quick, full, progress, jobs)
    size, first, t0 = batch.size, batch.order, batch.t0
    runs, records = {}, {}
    case_list = _chute.cases(size)
    bar = tqdm(total=len(case_list), desc=f"fig2 runs ({size}, {batch.jobs} at once)",
               unit="run", disable=not progress)

    def done(i, r):
        bar.set_postfix_str(case_list[first[i]].key)
        bar.update()

    done_runs = batch.results(on_done=done)
    results = [None] * len(case_list)
    for i, r in zip(first, done_runs):
        results[i] = r
    bar.close()
    for case, r in zip(case_list, results):
        r["case"] = case
        runs[case.key] = r
        records[case.key] = r["record"]
    run_wall = time.perf_counter() - t0
    prof, geometry = analyse(runs, size)
    summary = summarise(prof, geometry, records, size)
    summary["wall_time_this_call_s"] = time.perf_counter() - t0
    summary["run_wall_time_this_call_s"] = run_wall
    summary["run_wall_time_total_s"] = sum(r["wall_time_s"] for r in records.values())
    params = {"size": size, **{k: list(v) if isinstance(v, tuple) else v
                               for k, v in _chute.SIZES[size].items()},
              "steps_per_collision": _chute.STEPS_PER_COLLISION, "n_blocks": N_BLOCKS,
              "bin_width_diameters": BIN_DIAMETERS, "mask": MASK,
              "cases": [c.__dict__ for c in _chute.cases(size)]}
    stem = "fig2_summary" if size == "default" else f"fig2_summary_{size}"
    _common.save_json(out, stem, summary, params)
    profiles = {k: {"z": e["z"], "phi": e["phi"], "se": e["se"], "window": e["window"],
                    "scalars": e["scalars"]} for k, e in prof.items()}
    _common.save_json(out, "fig2_density_profile" + ("" if size == "default" else f"_{size}"),
                      profiles, params)
    keys = list(prof)
    _common.save_csv(out, "fig2_density_profile" + ("" if size == "default" else f"_{size}"),
                     ["z_over_alpha_m"] + keys,
                     zip(prof[keys[0]]["z"], *[prof[k]["phi"] for k in keys]), params)
    plot(prof, summary, out, size)
    _common.save_text(out, stem + ".md", markdown(summary))
    _print(summary)
    return {"summary": summary, "profiles": prof}


def _verdict(v) -> str:
    ke = "pass" if v["kinetic_energy"] else "fail"
    return (f"{'steady' if v['verdict'] else 'NOT steady'} ({ke}"
            f", {v['kinetic_energy_relative_drift']:+.0%})")


def markdown(s) -> str:
    """The summary as a Markdown table (for the README)."""
    n = s["noise"]
    lines = [f"Fig. 2, {s['size']} size: noise level {n['level']:.4f} in solid fraction "
             f"(max of 2σ from block errors, {2 * n['sigma']:.4f}, and the original-replica "
             f"difference, {n['seed_to_seed_D']:.4f}); collapse metric "
             f"{s['collapse_metric']:.4f} = {s['collapse_over_noise']:.2f} × noise.", "",
             "| run | D (RMS Δφ) | D / noise | bulk φ (Δ, z) | h95 [m] (Δ, z) "
             "| steady: height test (KE test, KE drift) |",
             "|---|---|---|---|---|---|"]
    o = s["original_scalars"]
    st = s["steady_state"]
    lines.append(f"| original | — | — | {o['bulk_solid_fraction']:.4f} | {o['h95']:.3f} | "
                 f"{_verdict(st['original_seed0'])} |")
    for k, c in s["comparisons"].items():
        b, h = c["scalars"]["bulk_solid_fraction"], c["scalars"]["h95"]
        lines.append(f"| {k} | {c['D']:.4f} | {c['D_over_noise']:.2f} | {b['value']:.4f} "
                     f"({b['difference']:+.4f}, {b['z']:+.1f}) | {h['value']:.3f} "
                     f"({h['difference']:+.3f}, {h['z']:+.1f}) | "
                     f"{_verdict(st[k])} |")
    stopped = {k: r["stopped"] for k, r in s["runs"].items() if r.get("stopped")}
    for k, msg in stopped.items():
        lines.append(f"\n{k} stopped at t = {s['stopped_at_original_time_s'][k]:.1f} s "
                     "(original units; profile from "
                     + "–".join(f"{x:.1f}" for x in s["profile_windows_original_time_s"][k])
                     + f" s): {msg}")
    lines.append("")
    lines.append("checks: " + ", ".join(f"{k} = {v}" for k, v in s["checks"].items()))
    return "\n".join(lines) + "\n"


def _print(s):
    n = s["noise"]
    print(f"Fig. 2 ({s['size']}): noise level {n['level']:.4f} (2 sigma), seed-to-seed D "
          f"{n['seed_to_seed_D']:.4f}; collapse metric {s['collapse_metric']:.4f} "
          f"({s['collapse_over_noise']:.2f} x noise)")
    for k, c in s["comparisons"].items():
        b, h = c["scalars"]["bulk_solid_fraction"], c["scalars"]["h95"]
        print(f"  {k:<20} D={c['D']:.4f} ({c['D_over_noise']:.1f} x noise)  "
              f"bulk phi {b['value']:.4f} ({b['difference']:+.4f}, z={b['z']:+.1f})  "
              f"h95 {h['value']:.3f} m ({h['difference']:+.3f}, z={h['z']:+.1f})")
    print("  steady (verdict = mean-height test; KE test): " + ", ".join(
        f"{k}: {v['verdict']}/{v['kinetic_energy']}" for k, v in s["steady_state"].items()))
    print("  checks: " + ", ".join(f"{k}={v}" for k, v in s["checks"].items()))


def _extra(p):
    p.add_argument("--full", action="store_true", help="the paper's size (long runs)")
    p.add_argument("--jobs", type=int, default=None,
                   help="runs at once in separate processes (default: the number of cores)")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
