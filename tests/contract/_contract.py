"""Shared helpers of the contract suite (issue 9): run the command line in-process and check
that an error is one line, with its documented exit code, naming what the user gave."""

import math
import re
import subprocess
import sys
from pathlib import Path

from collide.cli import main

#: a token that means a non-finite number in printed output
NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.I)
ROOT = Path(__file__).resolve().parents[2]


def cli(argv, capsys):
    """``collide argv`` in-process: (exit code, stdout, stderr)."""
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except BaseException as exc:  # noqa: BLE001 - main must return its code, never raise
        code = f"raised {type(exc).__name__}"
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def assert_one_line(code, out, err, *, expect, names=()):
    """The contract of a refused command: ``expect`` exit code, exactly one stderr line naming
    one of ``names`` (a parameter, flag or file), no traceback, no non-finite number printed."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == expect, (code, err)
    assert len(lines) == 1, err
    assert "Traceback" not in err
    line = lines[0]
    if names:
        assert any(n.lower() in line.lower() for n in names), (names, line)
    assert not NONFINITE.search(out), out


def assert_finite_output(out):
    assert not NONFINITE.search(out), out


def names_of(flag):
    """What an error about ``--some-flag`` may call it: the flag or its parameter name."""
    bare = flag.lstrip("-")
    return (flag, bare, bare.replace("-", "_"))


def run_cli_subprocess(argv, **kw):
    """``python -m collide argv`` in a subprocess (for kills and concurrency)."""
    return subprocess.Popen([sys.executable, "-m", "collide", *map(str, argv)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT, **kw)


def finite(x):
    return isinstance(x, float) and math.isfinite(x)
