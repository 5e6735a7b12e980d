"""When is the paper's naive alpha = 16 chute flow steady? Base, gamma_t and mu swept.

The paper shows naive alpha = 16 as a steady, dilute profile; with ``chute_scene``'s
defaults it accelerates and dilates until a collision exceeds the overlap guard. The
paper gives neither its base, nor its tangential law's parameters, nor its size
distribution, so these are swept for naive alpha = 16 (one base seed):

* the base row: touching (default), spaced with gaps 0.1, 0.3, 0.5 mean diameters, bumpy
  (centres lifted by up to 0.5 d);
* gamma_t: ``gamma_c`` = gamma_t / (m sqrt(G/d)) of the naive system. Naive scaling keeps
  gamma_t [N s/m] while masses grow as alpha^3, so the naive flow's tangential law is
  viscous, not Coulomb: gamma_c = 200 alpha^(-5/2) = 0.2 (the sliding relaxation time
  m/(7 gamma_t) is 0.3 s, longer than a collision). gamma_c = 200 restores the original's
  Coulomb-dominated law (relaxation a tenth of a collision), 2000 goes further;
* mu = 0.1 (default), 0.3, 0.5; and a few combinations.

A run is a *steady dilute flow* when it does not stop (overlap guard), its kinetic
energy and mean height have no trend over [t_steady, T] beyond 2x their residual
noise, and its bulk solid fraction is below the original's by more than 5x the
initial-state noise. The original and the correct alpha = 3 scaling are rerun under
the base, mu and gamma_t choices (original and correct on the same base, paired) to
check that they still collapse: D and paired z against the noise of the default
ensemble (``_ensemble``; the noise under a changed choice is assumed to be alike).

Outputs: ``naive_steady{_size}.{json,md,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
import _ensemble as E  # noqa: E402

ALPHA = 16.0
CORRECT_ALPHA = 3.0
SP = lambda g: dict(base_kind="spaced", base_gap=g)  # noqa: E731
BUMPY = dict(base_kind="bumpy", base_bump=0.5)
NAIVE_CHOICES = [dict(), SP(0.1), SP(0.3), SP(0.5), BUMPY, dict(gamma_c=200.0),
                 dict(gamma_c=2000.0), dict(mu=0.3), dict(mu=0.5),
                 dict(gamma_c=200.0, mu=0.5), dict(gamma_c=200.0, **SP(0.3)),
                 dict(gamma_c=200.0, mu=0.5, **BUMPY), dict(gamma_c=200.0, mu=0.2),
                 dict(gamma_c=200.0, mu=0.3)]
#: choices under which the original and the correct scaling are rerun
#: (gamma_c = 0.2: the tangential law that naive scaling gives alpha = 16)
COLLAPSE_CHOICES = [SP(0.3), dict(mu=0.5), dict(gamma_c=0.2)]
DILUTE_Z = 5.0


def specs(size: str) -> list[E.Spec]:
    bases = E.SIZES[size]["bases"]
    out = [E.Spec(base=b) for b in bases] + [E.Spec(base=b, replica=1) for b in bases]
    out += [E.Spec("naive", ALPHA, 0, **c) for c in NAIVE_CHOICES]
    for c in COLLAPSE_CHOICES:
        out += [E.Spec("original", 1.0, 0, **c), E.Spec("correct", CORRECT_ALPHA, 0, **c)]
    return out


def _label(c: dict) -> str:
    if not c:
        return "default (touching, γ_c as scaled, μ = 0.1)"
    parts = []
    if c.get("base_kind") == "spaced":
        parts.append(f"spaced {c['base_gap']:g} d")
    if c.get("base_kind") == "bumpy":
        parts.append(f"bumpy {c['base_bump']:g} d")
    if "gamma_c" in c:
        parts.append(f"γ_c = {c['gamma_c']:g}")
    if "mu" in c:
        parts.append(f"μ = {c['mu']:g}")
    return ", ".join(parts)


def analyse(recs, size):
    bases = E.SIZES[size]["bases"]
    originals = [E.Spec(base=b) for b in bases]
    band = E.bulk_band([recs[s.key] for s in originals])
    noise = E.ensemble_noise(recs, originals, band)
    o0 = E.scalars(recs[originals[0].key], band)
    sd = noise["observables"]["bulk_solid_fraction"]["initial_state_sd"]
    naive = []
    for c in NAIVE_CHOICES:
        s = E.Spec("naive", ALPHA, 0, **c)
        if s.key not in recs:
            continue
        r = recs[s.key]
        sc = E.scalars(r, band)
        st = r["steady"]
        steady = (not r["stopped"]) and st["kinetic_energy"]["steady"] \
            and st["mean_height"]["steady"]
        dilute = (o0["bulk_solid_fraction"] - sc["bulk_solid_fraction"]) > DILUTE_Z * sd
        naive.append({"choice": c, "label": _label(c), "key": s.key, "gamma_t": r["gamma_t"],
                      "stopped_at": r["t_end"] if r["stopped"] else None,
                      "window": r["window"], "scalars": sc, "steady_tests": st,
                      "steady": bool(steady), "dilute": bool(dilute),
                      "steady_dilute": bool(steady and dilute),
                      "mean_velocity_halves": r["mean_velocity_halves"]})
    collapse = []
    for c in COLLAPSE_CHOICES:
        so, sc_ = E.Spec("original", 1.0, 0, **c), E.Spec("correct", CORRECT_ALPHA, 0, **c)
        if so.key not in recs or sc_.key not in recs:
            continue
        cmp_ = E.compare(recs, [sc_], noise, band)
        ro = recs[so.key]
        collapse.append({
            "choice": c, "label": _label(c), "original": E.scalars(ro, band),
            "original_vs_default_original": {q: E.scalars(ro, band)[q] - o0[q] for q in o0},
            "original_steady": ro["steady"], "original_stopped": ro["stopped"],
            "correct_z": {q: v["paired"]["z"] for q, v in cmp_["observables"].items()},
            "correct_p": {q: v["paired"]["p"] for q, v in cmp_["observables"].items()},
            "D": cmp_["D_paired"]["D"][0], "D_ratio": cmp_["D_paired"]["ratio"],
            "collapses": bool(min(v["paired"]["p"] for v in cmp_["observables"].values())
                              >= 0.01)})
    return {"alpha": ALPHA, "correct_alpha": CORRECT_ALPHA, "size": size,
            "parameters": E.SIZES[size], "original": o0, "bulk_band": band,
            "noise": {q: v["initial_state_sd"] for q, v in noise["observables"].items()},
            "noise_D_within_base": noise["D_within_base"], "naive": naive,
            "collapse": collapse,
            "criterion": f"steady: not stopped and KE, mean-height trends over [t_steady, T] "
                         f"within 2x noise; dilute: bulk φ below the original's by > "
                         f"{DILUTE_Z:g} initial-state σ"}


def markdown(s):
    p = s["parameters"]
    lines = [f"Naive α = {s['alpha']:g} steadiness, {s['size']} size ({p['n_particles']} "
             f"spheres, {p['length']:g} m, runs of {p['duration']:g} s, steadiness over "
             f"{p['t_steady']:g}–{p['duration']:g} s, base seed 0). Original: bulk φ "
             f"{s['original']['bulk_solid_fraction']:.3f}, h95 {s['original']['h95']:.3f} m, "
             f"⟨v⟩ {s['original']['mean_velocity']:.2f} m/s.", "",
             "| choice | γ_t [N s/m] | stopped at [s] | bulk φ | h95/α [m] | ⟨v⟩/√α [m/s] "
             "(1st, 2nd half) | KE trend | height trend | steady dilute? |",
             "|---|---|---|---|---|---|---|---|---|"]
    for n in s["naive"]:
        st = n["steady_tests"]
        h = n["mean_velocity_halves"]
        stop = "—" if n["stopped_at"] is None else "%.1f" % n["stopped_at"]
        lines.append(
            f"| {n['label']} | {n['gamma_t']:.3g} | {stop} | "
            f"{n['scalars']['bulk_solid_fraction']:.3f} | {n['scalars']['h95']:.2f} | "
            f"{n['scalars']['mean_velocity']:.2f} ({h[0]:.2f}, {h[1]:.2f}) | "
            f"{st['kinetic_energy']['relative_trend']:+.0%} | "
            f"{st['mean_height']['relative_trend']:+.0%} | "
            f"{'**yes**' if n['steady_dilute'] else ('steady, not dilute' if n['steady'] else 'no')} |")
    lines += ["", f"Original and correct α = {s['correct_alpha']:g} under the same choices "
              "(paired, base 0; noise of the default ensemble):", "",
              "| choice | original bulk φ (Δ vs default) | original ⟨v⟩ (Δ) | original steady "
              "(KE, height) | correct: D (/replica) | correct paired z: bulk φ, h95, z_cm, ⟨v⟩, T "
              "| collapses |", "|---|---|---|---|---|---|---|"]
    for c in s["collapse"]:
        o, d = c["original"], c["original_vs_default_original"]
        st = c["original_steady"]
        lines.append(
            f"| {c['label']} | {o['bulk_solid_fraction']:.3f} ({d['bulk_solid_fraction']:+.3f})"
            f" | {o['mean_velocity']:.2f} ({d['mean_velocity']:+.2f}) | "
            f"{st['kinetic_energy']['steady']}, {st['mean_height']['steady']} | "
            f"{c['D']:.4f} ({c['D_ratio']:.1f}×) | "
            + ", ".join(f"{c['correct_z'][q]:+.1f}" for q in E.OBSERVABLES)
            + f" | {'yes' if c['collapses'] else '**no**'} |")
    lines += ["", "Criterion: " + s["criterion"] + "."]
    return "\n".join(lines) + "\n"


def plot(recs, s, out, stem):
    plt = _common.pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    o = recs[E.Spec(base=0).key]
    ax[0].plot(o["series_t"], o["series_zc"], "k", lw=1.5, label="original")
    ax[1].plot(o["series_t"], o["series_vx"], "k", lw=1.5, label="original")
    for n in s["naive"]:
        r = recs[n["key"]]
        ls = "-" if n["steady_dilute"] else ("--" if n["stopped_at"] is None else ":")
        ax[0].plot(r["series_t"], r["series_zc"], ls, lw=0.9, label=n["label"])
        ax[1].plot(r["series_t"], r["series_vx"], ls, lw=0.9)
    ax[0].set(yscale="log", xlabel="t / √α [s]", ylabel="mean height / α [m]",
              title=f"naive α = {s['alpha']:g}: solid = steady dilute, dashed = runs "
                    "to the end, dotted = stopped")
    ax[1].set(xlabel="t / √α [s]", ylabel="mean flow velocity / √α [m/s]")
    ax[0].legend(fontsize=5.5)
    fig.tight_layout()
    return _common.save_figure(fig, out, stem)


def main(out_dir=None, quick=False, full=False, jobs=None, size=None, only_finished=False):
    size = E.resolve_size(size, quick, "reduced")
    out = _common.out_dir(out_dir)
    s, recs, stem = E.run_and_summarise("naive_steady", "reduced", size, specs(size),
                                        lambda r: analyse(r, size), markdown, out, jobs,
                                        only_finished)
    plot(recs, s, out, stem)
    print(markdown(s))
    return s


def _extra(p):
    E.add_arguments(p, "same as the default (reduced) size")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
