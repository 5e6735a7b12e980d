"""Speed against error for the DEM: collide and LAMMPS, two-sphere restitution and chute.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/dem_work_precision.py [--out DIR]
        [--steps-per-collision 10 14 20 28 40 57 80 113 160] [--speeds 0.1 1 10]
        [--chute [--chute-only] [--chute-k 10 14 20 28 40 80] [--members 32]
         [--chute-n 250] [--chute-length 2.5] [--transient 0.3] [--window 1.0]]
        [--throughput benchmarks/out/dem_throughput.json]

Two-sphere collision (the chute's material and size, head-on, no friction): the error
of the coefficient of restitution against ``collide.restitution(b, end="force")``
(accurate to 1e-12) for time steps dt = tau_c / k. collide: the worst over three onset
phases (the contact starts 0, 0.37 and 0.81 of a step after a step). LAMMPS:
``collide.export.two_sphere_restitution`` (the same pair, ``fix nve/sphere``,
``limit_damping``; the onset phase its deck fixes).

Cost. Both engines step a pair in microseconds, so the cost axis is the cost of the
1000-sphere dense chute per simulated second at that dt: ``N / (dt * rate)``, with
each engine's CPU-time rate measured side by side by ``dem_throughput.py`` (read
from its ``--throughput`` JSON; without one the x axis is steps per collision).
At equal dt the cost ratio is the rate ratio; at equal error (e error 1e-4) it
is the rate ratio times k_LAMMPS(1e-4) / k_collide(1e-4), each k interpolated
log-log in the sweep. This is also the measurement behind
``collide.dem.suggest_timestep`` (target error in e -> steps per collision).

``--chute`` adds the chute (``chute_scene``, 250 spheres on 2.5 m at 15 degrees,
friction and rotation on, 32 members), both engines: released from its lattice and
settled once by collide (0.6 s, kept in ``<out>/chute_settled.npz``), that flowing
state is the start of every member, its positions jittered by 1e-6 d (normal, one seed
per member) so that the chaotic members decorrelate. Each member runs 0.3 s, then 1 s
in which two observables are sampled every 0.01 s and time-averaged: the mean flow
velocity (mass-weighted mean v_x of the mobile spheres) and the bulk solid fraction
(area of the spheres' central sections between 20 % and 80 % of the start's flow
height, over the band's area). Both are sums over all spheres and many collision times,
averaged over members that have forgotten their common start: what chaos randomises is
averaged out (the standard error over members is the noise level), what dt changes (the
effective restitution and friction of every collision) stays. collide steps with
``collide.dem.advance`` (no tau_c/20 bound), LAMMPS runs the deck of
``collide.export.lammps`` at the same dt (dt = tau_c/k rounded down to divide 0.01 s;
the export's tau_c/20 bound is lifted). A run that fails (a SimulationError, a LAMMPS
error) is recorded, not fatal. Each engine's error is against its own dt -> 0 reference
(the engines' tangential laws differ: ``collide.export.scene_deck``): the smallest dt's
mean where the two smallest dt agree within twice their standard error, else Richardson
(order 2 collide, 1 LAMMPS). Cost: CPU s per simulated s of that chute, collide's
``time.process_time`` of its ``advance`` calls and LAMMPS's ``Loop time`` x "% CPU
use", member by member side by side. Cost ratio LAMMPS/collide at equal dt, and at
equal error: each engine's largest dt whose error (and every smaller dt's) is within
twice the larger noise level (an error below two standard errors is not resolved). Writes ``<out>/dem_work_precision_chute.json`` and ``.png``;
``--chute-only`` skips the two-sphere part.

Writes ``<out>/dem_work_precision.json`` and ``.png``; the machine's load is in the JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def loadavg() -> str:
    try:
        return Path("/proc/loadavg").read_text().strip()
    except OSError:
        return "unknown"


def collide_e_errors(speeds, ks, phases=(0.0, 0.37, 0.81)):
    """{v: [worst |e - e_ref| over phases for each k]} and the reference e(v)."""
    from collide import contact
    from collide.collision import restitution
    from collide.dem import Scene, advance, collision_time, initial_state
    from collide.materials import material

    mat = material("chute")
    R = 0.05

    def scene(v, gap):
        return Scene(positions=[[0.5, 0.3], [0.5, 0.3 + 2 * R + gap]], radii=(R, R),
                     base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=mat,
                     mu=0.0, gravity=0.0, velocities=[[0.0, v / 2], [0.0, -v / 2]],
                     impact_speed=v, friction=False, rotation=False)

    out, ref = {}, {}
    m = contact.sphere_mass(mat.rho, R)
    kappa = contact.hertz_kappa(mat.Y, mat.nu, mat.Y, mat.nu, contact.effective_radius(R, R))
    for v in speeds:
        b = contact.damping_b(mat.A, kappa, contact.effective_mass(m, m), v)
        ref[v] = e_ref = float(restitution(b, end="force"))
        tau = collision_time(scene(v, 0.0))
        errs = []
        for k in ks:
            dt = tau / k
            worst = 0.0
            for ph in phases:
                s = scene(v, ph * v * dt)
                nsteps = int(1.6 * k) + 5 + math.ceil(ph)
                st = advance(s, initial_state(s), nsteps, dt)
                e = (st.velocities[1, 1] - st.velocities[0, 1]) / v
                worst = max(worst, abs(e - e_ref))
            errs.append(worst)
        out[v] = errs
    return out, ref


def lammps_e_errors(speeds, ks, ref):
    from collide.dem import Scene, collision_time
    from collide.materials import material

    mat = material("chute")
    R = 0.05
    out = {v: [] for v in speeds}
    for k in ks:
        for v in speeds:
            s = Scene(positions=[[0.5, 0.3], [0.5, 0.4]], radii=(R, R),
                      base_positions=np.zeros((0, 2)), base_radii=[], length=1.0, material=mat,
                      mu=0.0, gravity=0.0, impact_speed=v, friction=False, rotation=False)
            dt = collision_time(s) / k
            out[v].append(abs(_lammps_e(v, mat, R, dt) - ref[v]))
    return out


def _lammps_e(v, mat, R, dt):
    """e of one head-on pair in LAMMPS: the deck of collide.export.two_sphere_deck
    without its contact-duration variable (the installed LAMMPS rejects that
    ``f_contact`` reference: "Mismatched fix in variable formula")."""
    import re
    import tempfile

    from collide.export import run_lammps, two_sphere_deck
    from collide.export.run import log_prints

    with tempfile.TemporaryDirectory(prefix="collide-wp-") as tmp:
        deck = two_sphere_deck(tmp, [v], mat, R, dt=dt)
        text = re.sub(r"^variable\s+d0 equal .*$", "variable        d0 equal 0", deck.read_text(),
                      flags=re.MULTILINE)
        deck.write_text(text)
        run_lammps(Path(tmp))
        row = log_prints((Path(tmp) / "log.lammps").read_text(), "COLLIDE_PAIR")[0]
    va, vb = float(row[1]), float(row[2])
    return (vb - va) / v


def k_at_error(ks, errs, target):
    """Steps per collision at which the error falls to ``target`` (log-log interpolation
    between the first pair of sweep points that brackets it), or None."""
    ks, errs = np.asarray(ks, float), np.asarray(errs, float)
    for i in range(len(ks) - 1):
        a, b = errs[i], errs[i + 1]
        if a >= target >= b and a > 0 and b > 0:
            t = (math.log(a) - math.log(target)) / (math.log(a) - math.log(b))
            return float(math.exp(math.log(ks[i]) + t * (math.log(ks[i + 1]) - math.log(ks[i]))))
    if errs[0] <= target:
        return float(ks[0])
    return None


# --- the chute: an ensemble observable against cost, both engines ----------------------
#: chute defaults: small enough for one shared core (the whole sweep about 9 CPU minutes)
CHUTE_KS = [10, 14, 20, 28, 40, 80]
CHUTE = {"n": 250, "length": 2.5, "seed": 1, "settle": 0.6, "transient": 0.3,
         "window": 1.0, "interval": 0.01, "band": (0.2, 0.8), "members": 32}


def settled_chute(path, n=250, length=2.5, seed=1, settle=0.6):
    """The chute released from its lattice and settled by collide for ``settle`` s.

    Computed once (dt = ``suggest_timestep``) and kept in ``path`` (.npz); a file made
    with other parameters is recomputed. Returns the scene with the settled (already
    flowing) positions, velocities and spins as its start.
    """
    from collide.dem import advance, chute_scene, initial_state, suggest_timestep

    s = chute_scene(n_particles=n, length=length, seed=seed)
    key = np.array([n, length, seed, settle], float)
    path = Path(path)
    if path.is_file():
        z = np.load(path)
        if np.array_equal(z["key"], key):
            return s.replace(positions=z["positions"], velocities=z["velocities"],
                             spins=z["spins"])
    dt = suggest_timestep(s)
    st = advance(s, initial_state(s), round(settle / dt), dt)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, key=key, positions=st.positions, velocities=st.velocities, spins=st.spins)
    return s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins)


def band_of(scene, fractions=(0.2, 0.8)):
    """Heights (y1, y2) [m] of the band between ``fractions`` of the flow height.

    The flow height H is the top of the start's pack (98th percentile of y + R) above
    the base's top (mean y + R of the base spheres); the band is fixed for every member,
    engine and dt.
    """
    floor = float(np.mean(scene.base_positions[:, 1] + scene.base_radii))
    top = float(np.percentile(scene.positions[:, 1] + scene.radii, 98))
    H = top - floor
    return floor + fractions[0] * H, floor + fractions[1] * H


def observables(y, vx, radii, masses, band, length):
    """Mass-weighted mean v_x [m/s] and the area fraction of the spheres in ``band``.

    The area fraction is the exact area of the spheres' central sections (discs of
    radius R) between the band's two heights, over length x band width.
    """
    y1, y2 = band

    def below(u):  # disc area below u (relative to the centre), u clipped to [-R, R]
        u = np.clip(u, -radii, radii)
        return radii**2 * np.arcsin(u / radii) + u * np.sqrt(radii**2 - u**2) \
            + 0.5 * math.pi * radii**2

    area = below(y2 - y) - below(y1 - y)
    return float(np.sum(masses * vx) / np.sum(masses)), float(area.sum() / (length * (y2 - y1)))


def step_for(dt, interval):
    """The largest step <= dt that divides the output interval (as the LAMMPS export)."""
    return interval / max(1, math.ceil(interval / dt * (1 - 1e-12)))


def collide_member(scene, dt, cfg, band):
    """One collide run: time-averaged (v, phi) over the window, CPU s, or the failure."""
    from collide.dem import advance, initial_state
    from collide.errors import SimulationError

    every = round(cfg["interval"] / dt)
    n0 = round(cfg["transient"] / cfg["interval"])
    n1 = round(cfg["window"] / cfg["interval"])
    st, rows, cpu = initial_state(scene), [], 0.0
    try:
        c0 = time.process_time()
        st = advance(scene, st, n0 * every, dt)
        cpu += time.process_time() - c0
        after_transient = st.positions.copy()
        rows.append(observables(st.positions[:, 1], st.velocities[:, 0], scene.radii,
                                scene.masses, band, scene.length))
        for _ in range(n1):
            c0 = time.process_time()
            st = advance(scene, st, every, dt)
            cpu += time.process_time() - c0
            rows.append(observables(st.positions[:, 1], st.velocities[:, 0], scene.radii,
                                    scene.masses, band, scene.length))
    except SimulationError as exc:
        return {"failed": str(exc).split(";")[0]}
    v, phi = np.mean(rows, axis=0)
    return {"v": float(v), "phi": float(phi), "cpu_s": cpu,
            "sim_s": (n0 + n1) * every * dt, "after_transient": after_transient}


def lammps_member(scene, dt, cfg, band, folder):
    """The same run in LAMMPS (the deck of ``collide.export.lammps``), or its failure.

    The export refuses dt > tau_c/20 (``resolve_timestep``); the sweep goes past that
    on purpose, so its step bound is taken as given here. CPU s = ``Loop time`` x its
    "% CPU use".
    """
    import re
    from unittest import mock

    from collide.errors import CollideError
    from collide.export import lammps, read_lammps_dump, run_lammps, scene_deck

    duration = cfg["transient"] + cfg["window"]
    s = scene.replace(output_interval=cfg["interval"], duration=duration)
    with mock.patch.object(scene_deck, "timestep_for", lambda scene, dt=None: float(dt)):
        exp = lammps(s, folder, duration=duration, dt=dt)
    try:
        run = run_lammps(exp.folder, timeout=1200)
        if run.steps != exp.n_steps:
            raise RuntimeError(f"ran {run.steps} of {exp.n_steps} steps")
        d = read_lammps_dump(exp.folder)
    except (CollideError, RuntimeError) as exc:
        return {"failed": str(exc)[:300]}
    use = re.search(r"([\d.]+)% CPU use", run.log)
    cpu = run.loop_time * (float(use.group(1)) / 100 if use else 1.0)
    keep = d.times >= cfg["transient"] - 0.5 * cfg["interval"]
    pos, vel = d.positions[keep], d.velocities[keep]
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
        return {"failed": "non-finite positions or velocities in the dump"}
    rows = [observables(p[:, 1], v[:, 0], scene.radii, scene.masses, band, scene.length)
            for p, v in zip(pos, vel)]
    v, phi = np.mean(rows, axis=0)
    return {"v": float(v), "phi": float(phi), "cpu_s": cpu, "sim_s": exp.n_steps * exp.dt,
            "dt": exp.dt}


def chute_sweep(ks, cfg, settled_path, use_lammps=True, log=print):
    """Run every member at every dt = tau_c/k with both engines (interleaved).

    Returns a dict: the configuration, and per engine and k the ensemble mean and
    standard error of each observable, the CPU s per simulated s (mean over members),
    the load, and the failures.
    """
    import tempfile

    from collide.dem import advance, collision_time, initial_state

    start = settled_chute(settled_path, cfg["n"], cfg["length"], cfg["seed"], cfg["settle"])
    tau = collision_time(start)
    band = band_of(start, cfg["band"])
    d = float(2 * start.radii.mean())
    members = [start.replace(positions=start.positions + np.random.default_rng(i).normal(
        0.0, 1e-6 * d, start.positions.shape)) for i in range(cfg["members"])]
    advance(start, initial_state(start), 1, tau / 40)  # compile outside the timings
    engines = ["collide"] + (["lammps"] if use_lammps else [])
    out = {"config": dict(cfg, band=list(cfg["band"])), "tau_c": tau, "band_m": list(band),
           "n_base": start.n_base, "ks": list(ks), "load_before": loadavg(),
           "cpus": os.cpu_count(),
           **{e: [] for e in engines}}
    with tempfile.TemporaryDirectory(prefix="collide-chute-") as work:
        for k in ks:
            dt = step_for(tau / k, cfg["interval"])
            runs = {e: [] for e in engines}
            for i, s in enumerate(members):
                runs["collide"].append(collide_member(s, dt, cfg, band))
                if use_lammps:
                    runs["lammps"].append(lammps_member(s, dt, cfg, band,
                                                        Path(work) / f"k{k:g}_m{i}"))
            for e in engines:
                ok = [r for r in runs[e] if "failed" not in r]
                row = {"k": k, "dt": dt, "members": len(ok), "load": loadavg(),
                       "failures": [r["failed"] for r in runs[e] if "failed" in r]}
                if e == "collide" and len(ok) >= 2:  # have the members forgotten the start?
                    a, b = ok[0]["after_transient"], ok[1]["after_transient"]
                    dx = np.abs(a - b)
                    dx[:, 0] = np.minimum(dx[:, 0] % start.length,
                                          start.length - dx[:, 0] % start.length)
                    row["member_separation_d"] = float(np.sqrt(np.mean(np.sum(dx**2, 1)))) / d
                row["member_v"] = [r.get("v") for r in runs[e]]  # None: failed
                row["member_phi"] = [r.get("phi") for r in runs[e]]
                if len(ok) >= 2:
                    for q in ("v", "phi"):
                        x = np.array([r[q] for r in ok])
                        row[q] = float(x.mean())
                        row[q + "_se"] = float(x.std(ddof=1) / math.sqrt(len(x)))
                    row["cpu_per_sim_s"] = float(np.mean([r["cpu_s"] / r["sim_s"] for r in ok]))
                out[e].append(row)
                msg = (f"v {row['v']:.5f} +- {row['v_se']:.1e} m/s, phi {row['phi']:.5f} +- "
                       f"{row['phi_se']:.1e}, {row['cpu_per_sim_s']:.3g} CPU s/s"
                       if "v" in row else "no result")
                if "member_separation_d" in row:
                    msg += (f", members 0-1 apart by {row['member_separation_d']:.2g} d "
                            "after the transient")
                log(f"chute k={k:g} {e}: {msg}"
                    + (f"; {len(row['failures'])} failed: {row['failures'][0]}"
                       if row["failures"] else ""), flush=True)
    out["load_after"] = loadavg()
    return out


def chute_errors(res, engine, order):
    """Reference, errors, noise and the cheapest k within the noise, per observable.

    Reference (dt -> 0): the smallest dt's mean if it differs from the next smallest by
    less than twice their combined standard error (the difference is noise), else the
    Richardson extrapolation of those two with the engine's order (collide 2, LAMMPS 1).
    """
    rows = sorted((r for r in res[engine] if "v" in r), key=lambda r: r["k"])
    out = {}
    for q in ("v", "phi"):
        if len(rows) < 2:
            continue
        a, b = rows[-2], rows[-1]
        diff, se_d = b[q] - a[q], math.hypot(a[q + "_se"], b[q + "_se"])
        if abs(diff) <= 2 * se_d:
            ref, ref_se, how = b[q], b[q + "_se"], f"smallest dt (k = {b['k']:g})"
        else:
            c = 1.0 / ((b["k"] / a["k"]) ** order - 1.0)
            ref = b[q] + c * diff
            ref_se = math.hypot((1 + c) * b[q + "_se"], c * a[q + "_se"])
            how = f"Richardson, order {order}, k = {a['k']:g} and {b['k']:g}"
        pts = []
        for r in rows:
            is_ref = how.startswith("smallest") and r is b
            p = {"k": r["k"], "cost": r["cpu_per_sim_s"],
                 "error": None if is_ref else abs(r[q] - ref),
                 "noise": math.hypot(r[q + "_se"], ref_se)}
            pair = [(x, y) for x, y in zip(r.get("member_" + q, []), b.get("member_" + q, []))
                    if x is not None and y is not None]
            if not is_ref and len(pair) >= 2:  # same member at both dt: a paired difference
                p["paired_noise"] = float(np.std(np.subtract(*zip(*pair)), ddof=1)
                                          / math.sqrt(len(pair)))
            pts.append(p)
        out[q] = {"reference": ref, "reference_se": ref_se, "reference_method": how,
                  "points": pts,
                  "noise_level": float(np.median([p["noise"] for p in pts]))}
    return out


def cheapest_within(points, target, ks, failed_ks):
    """The point of the largest dt whose error, and that of every smaller dt, is within
    ``target`` (no failure at a smaller dt either), or None."""
    by_k, best = {p["k"]: p for p in points}, None
    for k in sorted(ks, reverse=True):
        p = by_k.get(k)
        if p is None or k in failed_ks or (p["error"] is not None and p["error"] > target):
            break
        best = p
    return best


def chute_summary(res):
    """Errors per engine and the LAMMPS/collide cost ratios at equal dt and equal error."""
    engines = [e for e in ("collide", "lammps") if e in res]
    summ = {e: chute_errors(res, e, 2 if e == "collide" else 1) for e in engines}
    if "lammps" not in res:
        return summ
    cost = {e: {r["k"]: r.get("cpu_per_sim_s") for r in res[e]} for e in engines}
    summ["cost_ratio_equal_dt"] = {str(k): cost["lammps"][k] / cost["collide"][k]
                                   for k in res["ks"] if cost["lammps"].get(k)
                                   and cost["collide"].get(k)}
    for q in ("v", "phi"):
        if not all(q in summ[e] for e in engines):
            continue
        target = 2 * max(summ[e][q]["noise_level"] for e in engines)
        pick = {e: cheapest_within(summ[e][q]["points"], target, res["ks"],
                                   {r["k"] for r in res[e] if r["failures"]}) for e in engines}
        row = {"target": target, "rule": "largest dt whose error and every smaller dt's are "
               "within the target: twice the larger of the two engines' noise levels "
               "(an error below 2 standard errors is not resolved)"}
        for e in engines:
            row[e + "_k"] = pick[e] and pick[e]["k"]
            row[e + "_cost"] = pick[e] and pick[e]["cost"]
        if pick["collide"] and pick["lammps"]:
            row["cost_ratio"] = pick["lammps"]["cost"] / pick["collide"]["cost"]
        summ["equal_error_" + q] = row
    return summ


def plot_chute(res, summ, path):
    """Error against CPU s per simulated s, both engines and observables, noise shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    labels = {"v": "error of the mean flow velocity [m/s]",
              "phi": "error of the solid fraction (band)"}
    for ax, q in zip(axes, ("v", "phi")):
        for e, colour, mark in (("collide", "C0", "o"), ("lammps", "C3", "s")):
            if e not in summ or q not in summ[e]:
                continue
            s = summ[e][q]
            pts = [p for p in s["points"] if p["error"] is not None]
            x = [p["cost"] for p in pts]
            ax.errorbar(x, [max(p["error"], 1e-3 * p["noise"]) for p in pts],
                        yerr=[p["noise"] for p in pts], fmt=mark + "-", color=colour,
                        capsize=2, label=f"{'LAMMPS' if e == 'lammps' else e}")
            for p, xx in zip(pts, x):
                ax.annotate(f"{p['k']:g}", (xx, max(p["error"], 1e-3 * p["noise"])),
                            fontsize=6, xytext=(3, 3), textcoords="offset points")
            ax.axhspan(1e-12, 2 * s["noise_level"], color=colour, alpha=0.12, lw=0)
            ref = [p for p in s["points"] if p["error"] is None]
            for p in ref:  # the reference's own cost
                ax.axvline(p["cost"], color=colour, lw=0.8, ls=":")
                ax.annotate(f"reference, k = {p['k']:g}", (p["cost"], 0.97), fontsize=6,
                            xycoords=("data", "axes fraction"), color=colour, rotation=90,
                            va="top", ha="right", xytext=(-1, 0), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(bottom=min(summ[e][q]["noise_level"] for e in ("collide", "lammps")
                               if e in summ and q in summ[e]) / 30)
        ax.xaxis.set_minor_locator(matplotlib.ticker.LogLocator(subs=(2.0, 5.0)))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.set_xlabel("CPU s per simulated s (one core)")
        ax.set_ylabel(labels[q])
        ax.legend(fontsize=7, loc="lower right", title="k = tau_c/dt labelled; bars: 1 s.e.; "
                  "shade: 2 s.e. (noise)", title_fontsize=6)
    cfg = res["config"]
    fig.suptitle(f"chute, {cfg['n']} spheres on {cfg['length']:g} m, {cfg['members']} members, "
                 f"window {cfg['window']:g} s after {cfg['transient']:g} s", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--steps-per-collision", type=float, nargs="+",
                    default=[10, 14, 20, 28, 40, 57, 80, 113, 160])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.1, 1.0, 10.0])
    ap.add_argument("--target", type=float, default=1e-4, help="e error for the cost ratio")
    ap.add_argument("--throughput", default=None, help="dem_throughput.py JSON (rates)")
    ap.add_argument("--chute", action="store_true", help="also the chute ensemble (both engines)")
    ap.add_argument("--chute-only", action="store_true", help="the chute only (implies --chute)")
    ap.add_argument("--chute-k", type=float, nargs="+", default=CHUTE_KS,
                    help="steps per collision of the chute sweep")
    ap.add_argument("--members", type=int, default=CHUTE["members"], help="chute ensemble size")
    ap.add_argument("--chute-n", type=int, default=CHUTE["n"], help="mobile spheres")
    ap.add_argument("--chute-length", type=float, default=CHUTE["length"], help="plane [m]")
    ap.add_argument("--transient", type=float, default=CHUTE["transient"],
                    help="seconds after the start before the window (members decorrelate)")
    ap.add_argument("--window", type=float, default=CHUTE["window"],
                    help="averaging window [s] after the transient")
    ap.add_argument("--no-lammps", action="store_true")
    args = ap.parse_args(argv)

    from collide.export import find_lmp

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    use_lammps = not args.no_lammps and find_lmp() is not None
    res = {"load_before": loadavg()}
    if args.chute or args.chute_only:
        cfg = dict(CHUTE, n=args.chute_n, length=args.chute_length, members=args.members,
                   window=args.window, transient=args.transient)
        ch = chute_sweep(args.chute_k, cfg, out / "chute_settled.npz", use_lammps)
        ch["summary"] = summ = chute_summary(ch)
        ch["omp_num_threads"] = os.environ.get("OMP_NUM_THREADS")
        for e in ("collide", "lammps"):
            for q in ("v", "phi"):
                if e in summ and q in summ[e]:
                    s = summ[e][q]
                    print(f"chute {e} {q}: reference {s['reference']:.6g} +- "
                          f"{s['reference_se']:.1e} ({s['reference_method']}); noise "
                          f"{s['noise_level']:.1e}; errors " + ", ".join(
                              f"k={p['k']:g}: " + ("ref" if p["error"] is None
                                                   else f"{p['error']:.1e}")
                              for p in s["points"]))
        for key in ("cost_ratio_equal_dt", "equal_error_v", "equal_error_phi"):
            if key in summ:
                print(f"chute {key}: {summ[key]}")
        res["chute"] = ch
        (out / "dem_work_precision_chute.json").write_text(json.dumps(ch, indent=1))
        try:
            plot_chute(ch, summ, out / "dem_work_precision_chute.png")
        except ImportError:
            pass
        if args.chute_only:
            return res
    ks = list(args.steps_per_collision)
    res.update({"steps_per_collision": ks, "speeds": args.speeds,
                "target_e_error": args.target})
    c_err, ref = collide_e_errors(args.speeds, ks)
    res["e_reference"] = {str(v): e for v, e in ref.items()}
    res["collide_e_error"] = {str(v): e for v, e in c_err.items()}
    if use_lammps:
        l_err = lammps_e_errors(args.speeds, ks, ref)
        res["lammps_e_error"] = {str(v): e for v, e in l_err.items()}
    # worst over speeds: the error a user of the default scene gets
    worst_c = np.max([c_err[v] for v in args.speeds], axis=0)
    res["collide_worst"] = worst_c.tolist()
    res["collide_k_at_target"] = k_at_error(ks, worst_c, args.target)
    # second order: C = err * k^2 over the asymptotic range (k >= 40)
    big = [i for i, k in enumerate(ks) if k >= 40]
    res["collide_error_constant"] = float(max(worst_c[i] * ks[i] ** 2 for i in big)) if big \
        else None
    print("collide: worst e error over v and phase: " + ", ".join(
        f"k={k:g}: {e:.2e}" for k, e in zip(ks, worst_c)))
    print(f"collide: k at e error {args.target:g}: {res['collide_k_at_target']}; "
          f"max err*k^2 (k >= 40) = {res['collide_error_constant']}")
    if use_lammps:
        worst_l = np.max([l_err[v] for v in args.speeds], axis=0)
        res["lammps_worst"] = worst_l.tolist()
        res["lammps_k_at_target"] = k_at_error(ks, worst_l, args.target)
        print("LAMMPS: worst e error over v: " + ", ".join(
            f"k={k:g}: {e:.2e}" for k, e in zip(ks, worst_l)))
        print(f"LAMMPS: k at e error {args.target:g}: {res['lammps_k_at_target']}")
    rates = None
    if args.throughput and Path(args.throughput).exists():
        tp = json.loads(Path(args.throughput).read_text())
        row = next(r for r in tp["sizes"] if r["n"] == 1000)
        if "lammps_rate_cpu" in row:
            rates = {"collide": row["collide_rate_cpu"], "lammps": row["lammps_rate_cpu"],
                     "source": args.throughput, "load": row.get("load")}
    if rates:
        res["rates_cpu_n1000"] = rates
        ratio_dt = rates["collide"] / rates["lammps"]
        res["cost_ratio_equal_dt"] = ratio_dt
        if use_lammps and res["collide_k_at_target"] and res["lammps_k_at_target"]:
            res["cost_ratio_equal_error"] = ratio_dt * res["lammps_k_at_target"] \
                / res["collide_k_at_target"]
        print(f"LAMMPS cost / collide cost: {ratio_dt:.2f} at equal dt, "
              f"{res.get('cost_ratio_equal_error', float('nan')):.2f} at e error {args.target:g}")
    res["load_after"] = loadavg()
    (out / "dem_work_precision.json").write_text(json.dumps(res, indent=1))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.6))
        N = 1000
        from collide.dem import chute_scene, collision_time
        tau = collision_time(chute_scene())
        for name, errs, key in (("collide", worst_c, "collide"),
                                ("LAMMPS", res.get("lammps_worst"), "lammps")):
            if errs is None:
                continue
            x = np.asarray(ks, float)
            if rates:  # CPU s per simulated s of the 1000-sphere chute
                x = N * x / tau / rates[key]
            ax.loglog(x, errs, "o-", label=name)
        ax.axhline(args.target, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel("CPU s per simulated s, 1000-sphere chute" if rates
                      else "steps per collision")
        ax.set_ylabel("|e - e_ref| (worst over v, phase)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "dem_work_precision.png", dpi=150)
    except ImportError:
        pass
    return res


if __name__ == "__main__":
    main()
