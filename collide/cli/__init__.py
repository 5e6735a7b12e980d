"""The ``collide`` command. Each subcommand lives in its own module of this
package with ``register(subparsers)``; the faces hold no physics.

Errors print ONE line on stderr, ``collide: <kind>: <message>``, and exit with the
code of their class (:data:`collide.errors.EXIT_CODES`):

====  =====================================================================
exit  meaning
====  =====================================================================
0     success
1     an unexpected error (a bug): one line, and a hint to rerun with
      ``--debug`` (or ``COLLIDE_DEBUG=1``) for the traceback
2     bad input (:class:`~collide.errors.InputError`, a bad flag, a file or
      folder that cannot be read or written) or a results folder that cannot
      be used (:class:`~collide.errors.ResultsFolderError`: corrupt, locked,
      another scene's); the line names the parameter or the file
3     a run stopped by a failure check (:class:`~collide.errors.SimulationError`,
      or a solver that did not reach its end); the line names ``failure.json``,
      the last good checkpoint is kept
4     an external tool (LAMMPS, mpirun) is missing or failed
      (:class:`~collide.errors.ExternalToolError`)
130   interrupted (Ctrl-C): the line says where the run stopped and how to resume
====  =====================================================================

``--debug`` anywhere on the command line (or ``COLLIDE_DEBUG=1``) also prints the
traceback of any error.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import sys
import traceback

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


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), naming the subcommand's help."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} "
                     f"(see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="collide", description="Colliding viscoelastic spheres and similarity scaling. "
        "Exit codes: 0 ok, 1 unexpected error, 2 bad input or results folder, 3 run stopped "
        "by a failure check, 4 external tool, 130 interrupted; --debug (or COLLIDE_DEBUG=1) "
        "shows tracebacks.")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMANDS:
        modname = f"{__name__}.{name}"
        if importlib.util.find_spec(modname) is not None:
            importlib.import_module(modname).register(sub)
    return parser


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def report(exc: BaseException) -> tuple[int, str]:
    """The exit code and the one stderr line for an error that reached the command line."""
    from ..errors import exit_code

    code = exit_code(exc)
    if code is None and isinstance(exc, SystemError) \
            and isinstance(exc.__context__, KeyboardInterrupt):
        code, exc = 130, exc.__context__  # Ctrl-C inside compiled code
    if code == 130:
        return 130, "collide: interrupted" + (f": {_one_line(exc)}" if str(exc) else "")
    if code == 3:
        return 3, f"collide: run stopped: {_one_line(exc)}"
    if code == 4:
        return 4, f"collide: external tool failed: {_one_line(exc)}"
    if code is not None:
        return code, f"collide: error: {_one_line(exc)}"
    if isinstance(exc, OSError):  # a path that cannot be read or written
        where = f" {exc.filename!s}" if exc.filename else ""
        return 2, f"collide: error: cannot use{where}: {exc.strerror or _one_line(exc)}"
    if isinstance(exc, ValueError):  # a library ValueError not yet an InputError
        return 2, f"collide: error: {_one_line(exc)}"
    return 1, (f"collide: unexpected error: {type(exc).__name__}: {_one_line(exc)} (a bug; "
               "rerun with --debug or COLLIDE_DEBUG=1 for the traceback)")


def main(argv=None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("COLLIDE_DEBUG", "") not in ("", "0")
    argv = [a for a in argv if a != "--debug"]
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except SystemExit as exc:  # argparse: --help (0) or a bad flag (2, one line printed)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except BaseException as exc:  # noqa: BLE001 - every error ends as one line and a code
        code, line = report(exc)
        if debug:
            traceback.print_exc()
        sys.stdout.flush()
        print(line, file=sys.stderr, flush=True)
        return code
