"""Shared plumbing of the paper_figures scripts: output folder, writers, the CLI.

Every script exposes ``main(out_dir=None, quick=False, **options) -> dict`` and
runs standalone through :func:`cli`. Results are written with the parameters
that made them (``{"parameters": ..., "data": ...}``), figures as PNG and PDF.
The faces hold no physics: everything computed here comes from ``collide``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

#: default output folder (git-ignored)
OUT = Path(__file__).resolve().parent / "out"


def out_dir(path=None) -> Path:
    """The output folder, created; ``None`` means ``paper_figures/out``."""
    p = OUT if path is None else Path(path)
    p.mkdir(parents=True, exist_ok=True)
    return p


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def _clean(obj):
    """NaN/inf -> None so that the JSON is strict."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    return obj


def provenance() -> dict:
    """Who made a file: code version, Python, time."""
    try:
        from collide import __version__
    except Exception:  # pragma: no cover
        __version__ = "unknown"
    return {"collide": __version__, "python": platform.python_version(),
            "written": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def save_json(directory, stem, data, parameters) -> Path:
    """Write ``{"parameters", "provenance", "data"}`` to ``directory/stem.json``."""
    path = Path(directory) / f"{stem}.json"
    doc = {"parameters": parameters, "provenance": provenance(), "data": data}
    path.write_text(json.dumps(_clean(json.loads(json.dumps(doc, default=_default))),
                               indent=2, allow_nan=False) + "\n")
    return path


def save_csv(directory, stem, header, rows, parameters=None) -> Path:
    """Write a CSV; the parameters go in ``#`` comment lines at the top."""
    path = Path(directory) / f"{stem}.csv"
    with path.open("w", newline="") as fh:
        if parameters:
            for k, v in parameters.items():
                fh.write(f"# {k}: {json.dumps(_clean(v), default=_default)}\n")
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else x
                        for x in row])
    return path


def save_text(directory, name, text) -> Path:
    path = Path(directory) / name
    path.write_text(text)
    return path


def pyplot():
    """matplotlib.pyplot with a non-interactive backend."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "savefig.dpi": 150, "font.size": 9,
                         "axes.grid": True, "grid.alpha": 0.3})
    return plt


def save_figure(fig, directory, stem) -> list[Path]:
    """Save ``fig`` as PNG and PDF and close it."""
    plt = pyplot()
    paths = []
    for ext in ("png", "pdf"):
        p = Path(directory) / f"{stem}.{ext}"
        fig.savefig(p, bbox_inches="tight")
        paths.append(p)
    plt.close(fig)
    return paths


def cli(main, doc: str, extra=None):
    """Standalone entry point: ``--quick``, ``--out DIR`` and script options."""
    parser = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small size (seconds to minutes)")
    parser.add_argument("--out", default=None, help="output folder (default paper_figures/out)")
    if extra is not None:
        extra(parser)
    args = vars(parser.parse_args())
    quick, out = args.pop("quick"), args.pop("out")
    t0 = time.perf_counter()
    try:
        main(out_dir=out, quick=quick, **args)
    except ValueError as exc:
        print(f"{Path(sys.argv[0]).name}: error: {exc}", file=sys.stderr)
        return 2
    print(f"done in {time.perf_counter() - t0:.1f} s -> {out_dir(out)}")
    return 0


def env_flag(name: str) -> bool:
    return os.environ.get(name, "").strip().lower() in ("1", "true", "yes")
