"""``collide reproduce``: regenerate every figure and table of the paper.

Runs the scripts of ``paper_figures/`` (one per artifact) in-process, in order,
into ``paper_figures/out/`` (or ``--out``). ``--quick`` runs each at small size
(100 spheres, under a minute); the default is the paper's chute (1000 spheres,
50 s runs; its seven independent chute runs go ``--jobs`` at a time, default one per
core); ``--full`` runs 200 s with three
realizations (about 4x the default). DEM runs resume from their results folders,
so a rerun only recomputes what is missing. The scripts live in the repository, not
in the installed package: run from a clone (``pip install -e .``).
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
import time
from pathlib import Path

from ..errors import InputError

#: the scripts, in the order they run (cheap first; fig2 before fig1, which reuses its run)
SCRIPTS = ["table1_materials", "table2_scaling", "plexiglass_example", "restitution_vs_alpha",
           "work_precision", "calibration_example", "fig2_density_profile", "fig1_snapshot"]
#: run by ``--full`` only (or named in ``--only``): ensembles of DEM runs (issue 12)
FULL_SCRIPTS = ["scaling_validation", "analogue_tolerance", "naive_steady"]


def figures_dir() -> Path:
    """``paper_figures/`` of the clone collide is installed from."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "paper_figures"
        if (cand / "_common.py").is_file():
            return cand
    raise InputError("paper_figures/ is not found: `collide reproduce` needs a clone of the "
                     "repository installed with `pip install -e .`")


def load(name: str, directory: Path | None = None):
    """Import ``paper_figures/<name>.py`` as a module."""
    directory = figures_dir() if directory is None else directory
    path = directory / f"{name}.py"
    if not path.is_file():
        raise InputError(f"script = {name!r} is unknown: no {path}")
    if str(directory) not in sys.path:
        sys.path.insert(0, str(directory))
    spec = importlib.util.spec_from_file_location(f"paper_figures_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def reproduce(names=None, out_dir=None, quick=False, full=False, progress=True,
              jobs=None) -> dict:
    """Run the scripts ``names`` (all by default); returns ``{name: seconds}``.

    ``jobs``: independent DEM runs at once, in separate processes (default: the
    number of cores; 1: one after the other), for the scripts that have them."""
    if jobs is not None and (isinstance(jobs, bool) or int(jobs) != jobs or jobs < 1):
        raise InputError(f"jobs = {jobs!r} is invalid: must be an integer >= 1")
    if quick and full:
        raise InputError("quick and full are exclusive: pick one size")
    names = list(SCRIPTS) + (FULL_SCRIPTS if full else []) if not names else list(names)
    unknown = [n for n in names if n not in SCRIPTS + FULL_SCRIPTS]
    if unknown:
        raise InputError(f"script = {unknown[0]!r} is unknown: must be one of "
                         f"{SCRIPTS + FULL_SCRIPTS}")
    directory = figures_dir()
    times = {}
    started = {}
    if jobs != 1 and "fig2_density_profile" in names and len(names) > 1:
        # the Fig. 2 runs (most of the work) go first, in their own processes, while
        # the cheap scripts run here
        fig2 = load("fig2_density_profile", directory)
        started["fig2_density_profile"] = fig2.start(out_dir=out_dir, quick=quick, full=full,
                                                     progress=progress, jobs=jobs)
    try:
        _run_scripts(names, directory, out_dir, quick, full, progress, jobs, started, times)
    except BaseException:
        for batch in started.values():  # (an error or Ctrl-C here: the runs stop too)
            batch.close(kill=True)
        raise
    return times


def _run_scripts(names, directory, out_dir, quick, full, progress, jobs, started, times):
    from tqdm.auto import tqdm

    bar = tqdm(names, desc="reproduce", unit="script", disable=not progress)
    for name in bar:
        bar.set_postfix_str(name)
        module = load(name, directory)
        # what the script's main takes (a size-independent one has no ``full``)
        offer = {"full": full, "jobs": jobs, "progress": progress, "started": started.get(name)}
        takes = inspect.signature(module.main).parameters
        kwargs = {"out_dir": out_dir, "quick": quick,
                  **{k: v for k, v in offer.items() if k in takes and v is not None}}
        t0 = time.perf_counter()
        module.main(**kwargs)
        times[name] = time.perf_counter() - t0
        if progress:  # (--json: stdout holds the JSON only)
            tqdm.write(f"[reproduce] {name}: {times[name]:.1f} s"
                       + (" (its runs started first, beside the scripts before it)"
                          if name in started else ""))


def register(sub):
    p = sub.add_parser("reproduce", help="regenerate every figure and table of the paper",
                       description=__doc__.split("\n\n")[1])
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small size, under a minute")
    size.add_argument("--full", action="store_true",
                      help="longer runs: 200 s, three replicas (about 4x the default), "
                           f"and the ensembles of {', '.join(FULL_SCRIPTS)}")
    p.add_argument("--out", default=None, help="output folder (default paper_figures/out)")
    p.add_argument("--only", default=None,
                   help=f"comma-separated subset of: {', '.join(SCRIPTS + FULL_SCRIPTS)}")
    p.add_argument("--jobs", type=int, default=None,
                   help="independent DEM runs at once, in separate processes (default: the "
                        "number of cores; 1: one after the other)")
    p.add_argument("--list", action="store_true", help="list the scripts and exit")
    p.add_argument("--json", action="store_true",
                   help="machine-readable summary (scripts, seconds, output folder)")
    p.set_defaults(func=run)


def run(args):
    from . import print_json

    if args.list:
        if args.json:
            print_json(SCRIPTS + FULL_SCRIPTS)
        else:
            print("\n".join(SCRIPTS + FULL_SCRIPTS))
        return 0
    names = None
    if args.only is not None:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        if not names:
            raise InputError(f"only = {args.only!r} is invalid: must name at least one script "
                             f"of {', '.join(SCRIPTS)}")
    t0 = time.perf_counter()
    times = reproduce(names, out_dir=args.out, quick=args.quick, full=args.full,
                      progress=not args.json, jobs=args.jobs)
    total = time.perf_counter() - t0
    size = "quick" if args.quick else ("full" if args.full else "default")
    out = args.out or str(figures_dir() / "out")
    if args.json:
        print_json({"size": size, "out": out, "seconds": times, "total_seconds": total})
    else:
        print(f"collide reproduce ({size}): {len(times)} scripts in {total:.0f} s, into {out}")
    return 0
