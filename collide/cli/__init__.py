"""The ``collide`` command. Each subcommand lives in its own module of this
package with ``register(subparsers)``; the faces hold no physics.

Bad input prints one line ``collide: error: ...`` and exits 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys

import numpy as np

__all__ = ["main", "print_json"]

#: subcommand modules, in the order ``collide --help`` lists them
_COMMANDS = ["materials", "scale", "restitution", "chute", "export", "reproduce", "fit", "design"]


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def print_json(data) -> None:
    """Print ``data`` as JSON (NumPy scalars and arrays allowed)."""
    print(json.dumps(data, indent=2, default=_default, allow_nan=False))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="collide", description="Colliding viscoelastic spheres and similarity scaling.")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMANDS:
        modname = f"{__name__}.{name}"
        if importlib.util.find_spec(modname) is not None:
            importlib.import_module(modname).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # the library's clear input errors
        print(f"collide: error: {exc}", file=sys.stderr)
        return 2
