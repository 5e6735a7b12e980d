"""Correct scaling at non-power-of-two alpha against an ensemble of the original chute.

Fig. 2's correct scalings (alpha = 16, 1/16) repeat the original's arithmetic bit for bit;
they cannot fail. Here alpha in {0.1, 1/3, 3, 10} (rounding differs from the original's
from the first step, so each scaled run is another realisation of the flow) are compared
with an ensemble of the original that separates the two noise sources (see
``_ensemble.py``): on each of >= 4 bases the original and a replica with perturbed
mobile spheres. Each scaled run is compared *paired* with the original of its base;
the null distribution of the paired difference is replica - original over the bases.

Observables (heights / alpha, velocities / sqrt(alpha), temperatures / alpha, averaged
over [t_avg, T] of the original's time): bulk solid fraction, h95, centre of mass, mean
flow velocity, granular temperature, and the profile distance D. Tests:
``_ensemble.paired_test`` (Student t with n_bases dof) per observable; D against the
within-base D of the replicas (:func:`_ensemble.distance_rank`). A group is called
distinguishable when the smallest of its five paired p-values is below 0.01
(Bonferroni over five observables at 5 %). Steadiness: a linear trend of the kinetic
energy, mean height and mean velocity over [t_steady, T] within 2x the residual noise.

Outputs: ``scaling_validation{_size}.{json,md,png,pdf}``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402
import _ensemble as E  # noqa: E402

CORRECT_ALPHAS = (0.1, 1.0 / 3.0, 3.0, 10.0)
NAIVE_ALPHAS = (1.0 / 16.0, 16.0, 49.0)
P_DISTINGUISHABLE = 0.01  # Bonferroni: 0.05 over five observables


def specs(size: str) -> list[E.Spec]:
    """All runs, most important first: the ensemble, correct alphas, naive alphas."""
    bases = E.SIZES[size]["bases"]
    out = [E.Spec(base=b) for b in bases] + [E.Spec(base=b, replica=1) for b in bases]
    for b in bases[:2]:
        out += [E.Spec("correct", a, b) for a in CORRECT_ALPHAS]
    for b in bases[:2]:
        out += [E.Spec("naive", a, b) for a in (16.0, 49.0)]
    out += [E.Spec("naive", 1.0 / 16.0, b) for b in bases[:1 if size == "default" else 2]]
    return out


def label(alpha: float) -> str:
    for num, txt in ((1 / 3, "1/3"), (1 / 16, "1/16")):
        if abs(alpha - num) < 1e-12:
            return txt
    return f"{alpha:g}"


def analyse(recs: dict, size: str) -> dict:
    bases = E.SIZES[size]["bases"]
    originals = [E.Spec(base=b) for b in bases]
    band = E.bulk_band([recs[s.key] for s in originals])
    noise = E.ensemble_noise(recs, originals, band)
    groups = {}
    for kind, alphas in (("correct", CORRECT_ALPHAS), ("naive", NAIVE_ALPHAS)):
        for a in alphas:
            grp = [s for s in specs(size) if s.kind == kind and s.alpha == a and s.key in recs]
            if not grp:
                continue
            c = E.compare(recs, grp, noise, band)
            ps = [v["paired"]["p"] for v in c["observables"].values()]
            c.update(kind=kind, alpha=a, label=f"{kind} α = {label(a)}",
                     bases=[s.base for s in grp],
                     distinguishable=bool(min(ps) < P_DISTINGUISHABLE))
            groups[f"{kind}_{label(a)}"] = c
    steady = {k: r["steady"] for k, r in recs.items()}
    return {"size": size, "parameters": E.SIZES[size], "bulk_band": band, "noise": noise,
            "groups": groups, "steady": steady,
            "runs": {k: {x: r[x] for x in ("dt", "n_particles", "stopped", "t_end", "window",
                                            "wall_time_s", "cpu_time_s", "gamma_t",
                                            "mean_velocity_halves")}
                     for k, r in recs.items()},
            "test": "paired Student t per observable (null: replica - original over bases, "
                    "n_bases dof); D against within-base replica D; distinguishable when "
                    f"min p < {P_DISTINGUISHABLE} (Bonferroni 5 % over five observables)"}


def markdown(s: dict) -> str:
    n = s["noise"]
    o = n["observables"]
    p = s["parameters"]
    lines = [f"Scaling validation, {s['size']} size ({p['n_particles']} spheres, "
             f"{p['length']:g} m, runs of {p['duration']:g} s, averages over "
             f"{p['t_avg']:g}–{p['duration']:g} s, bases {n['bases']}).", "",
             "Ensemble of the original (per base: original + replica with mobile spheres moved "
             f"by ≤ {E.REPLICA_JITTER:g} d):", "",
             "| observable | mean of members | initial-state σ (replica−original)/√2 "
             "| between-base σ | all members σ |", "|---|---|---|---|---|"]
    for q, v in o.items():
        lines.append(f"| {q} | {v['all_members_mean']:.4g} | {v['initial_state_sd']:.3g} | "
                     f"{v['between_base_sd']:.3g} | {v['all_members_sd']:.3g} |")
    lines += ["", "Profile distance D: replica vs original (same base) "
              + ", ".join(f"{x:.4f}" for x in n["D_within_base"])
              + "; between the originals of different bases "
              + ", ".join(f"{x:.4f}" for x in n["D_between_bases"]) + ".", "",
              "Scaled runs, paired with the original of the same base (z = mean paired "
              "difference / σ of replica−original; p two-sided, Student t):", "",
              "| run | bases | D paired (/ replica RMS D) | bulk φ z (p) | h95 z (p) "
              "| z_cm z (p) | ⟨v⟩/√α z (p) | T/α z (p) | distinguishable |",
              "|---|---|---|---|---|---|---|---|---|"]
    for g in s["groups"].values():
        cells = [f"{g['observables'][q]['paired']['z']:+.1f} ({g['observables'][q]['paired']['p']:.2g})"
                 for q in E.OBSERVABLES]
        dp = g["D_paired"]
        stop = f"; stopped at {', '.join(f'{t:.1f}' for t in g['stopped'])} s" \
            if g["stopped"] else ""
        lines.append(f"| {g['label']} | {g['bases']} | "
                     + ", ".join(f"{x:.4f}" for x in dp["D"]) + f" ({dp['ratio']:.1f}×) | "
                     + " | ".join(cells) + f" | {'**yes**' if g['distinguishable'] else 'no'}"
                     f"{stop} |")
    lines += ["", "The same runs against the whole ensemble (unpaired: all members, bases and "
              "replicas; z = (mean − ensemble mean) / ensemble σ, p from a Student-t prediction "
              "test with n_members − 1 dof) and D against the originals of the other bases "
              "(ratio to the RMS D between bases):", "",
              "| run | bulk φ z (p) | h95 z (p) | z_cm z (p) | ⟨v⟩/√α z (p) | T/α z (p) "
              "| D other bases (/ between-base RMS) |", "|---|---|---|---|---|---|---|"]
    for g in s["groups"].values():
        cells = [f"{g['observables'][q]['ensemble']['z']:+.1f} "
                 f"({g['observables'][q]['ensemble']['p']:.2g})" for q in E.OBSERVABLES]
        dc = g.get("D_other_bases")
        lines.append(f"| {g['label']} | " + " | ".join(cells) + " | "
                     + (f"{dc['D_mean']:.4f} ({dc['ratio']:.1f}×)" if dc else "—") + " |")
    lines += ["", "Steadiness over [t_steady, T] (trend within 2× residual noise; "
              "KE / mean height / mean velocity):", ""]
    for k, v in s["steady"].items():
        lines.append(f"- {k}: " + " / ".join(
            f"{'steady' if x['steady'] else 'NOT'} ({x['relative_trend']:+.0%})"
            if x["relative_trend"] is not None else "—" for x in v.values()))
    lines += ["", "Test: " + s["test"] + "."]
    return "\n".join(lines) + "\n"


def plot(recs, s, out, stem):
    plt = _common.pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2))
    n = s["noise"]
    z = np.asarray(n["z"])
    bases = n["bases"]
    phis = np.array([recs[E.Spec(base=b, replica=r).key]["phi"] for b in bases for r in (0, 1)])
    ax[0].fill_between(z, phis.min(0), phis.max(0), color="0.8", label="original ensemble (range)")
    ax[0].plot(z, phis.mean(0), "k", lw=1.2, label="ensemble mean")
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(E.SIZES[s["size"]]["bases"][:2]) * 4))
    i = 0
    for g in s["groups"].values():
        for key in g["runs"]:
            r = recs[key]
            if g["kind"] == "correct":
                ax[0].plot(r["z"], r["phi"], lw=0.8, color=colors[i % len(colors)],
                           label=g["label"] if key == g["runs"][0] else None)
                i += 1
            elif key == g["runs"][0]:
                ax[0].plot(r["z"], r["phi"], "--", lw=1.0, label=g["label"])
    d = n["z"][1] - n["z"][0]
    top = max(3.0 * s["bulk_band"][1], 1.5)
    ax[0].set(xlim=(0, top), xlabel="z / α [m]", ylabel="solid fraction",
              title="density profiles (heights / α)")
    ax[0].legend(fontsize=6)
    del d
    names = ["bulk φ", "h95", "z_cm", "⟨v⟩/√α", "T/α"]
    groups = list(s["groups"].values())
    for j, g in enumerate(groups):
        zz = [np.clip(g["observables"][q]["paired"]["z"], -12, 12) for q in E.OBSERVABLES]
        ax[1].plot(np.arange(5) + 0.08 * (j - len(groups) / 2), zz,
                   "o" if g["kind"] == "correct" else "x", label=g["label"])
    ax[1].axhspan(-2, 2, color="0.9")
    ax[1].set(xticks=range(5), xticklabels=names, ylabel="paired z (clipped at ±12)",
              title="paired difference / replica σ")
    ax[1].legend(fontsize=6)
    ax[2].plot(np.zeros(len(n["D_within_base"])), n["D_within_base"], "ks",
               label="replica vs original (same base)")
    ax[2].plot(np.ones(len(n["D_between_bases"])), n["D_between_bases"], "k^",
               label="between bases")
    for j, g in enumerate(groups):
        ax[2].plot(np.full(len(g["D_paired"]["D"]), 2 + j), g["D_paired"]["D"],
                   "o" if g["kind"] == "correct" else "x")
    ax[2].set(xticks=range(2 + len(groups)),
              xticklabels=["replica", "bases"] + [g["label"].replace(" α = ", "\n")
                                                  for g in groups],
              yscale="log", ylabel="profile distance D", title="D, paired with own base")
    ax[2].tick_params(axis="x", labelsize=6)
    ax[2].legend(fontsize=6)
    fig.tight_layout()
    return _common.save_figure(fig, out, stem)


def main(out_dir=None, quick=False, full=False, jobs=None, size=None, only_finished=False):
    """Run (or read back) every run and write the summary; returns it."""
    size = E.resolve_size(size, quick, "default")
    out = _common.out_dir(out_dir)
    s, recs, stem = E.run_and_summarise("scaling_validation", "default", size, specs(size),
                                        lambda r: analyse(r, size), markdown, out, jobs,
                                        only_finished)
    plot(recs, s, out, stem)
    print(markdown(s))
    return s


def _extra(p):
    E.add_arguments(p, "the default size (as in reproduce --full)")


if __name__ == "__main__":
    sys.exit(_common.cli(main, __doc__, _extra))
