"""Run a LAMMPS deck and read its log.

Debian's ``lammps`` package ("29 Sep 2021 - Update 2") installs ``lmp``; this
version prints no SI ``Performance:`` line, so :func:`loop_time` reads the
``Loop time of T on P procs for N steps with M atoms`` lines.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .. import _validate as _check
from ..errors import ExternalToolError, InputError

__all__ = ["LammpsRun", "find_lmp", "lammps_command", "run_lammps", "loop_time", "log_prints",
           "LAMMPS_PACKAGE"]

#: what to install where ``lmp`` is missing
LAMMPS_PACKAGE = "Debian's `lammps` package (apt-get install lammps)"

_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)


@dataclass(frozen=True)
class LammpsRun:
    """The outcome of one LAMMPS run."""

    folder: Path
    command: tuple[str, ...]
    returncode: int
    log: str  #: text of log.lammps

    @property
    def loop_time(self) -> float:
        """Wall-clock seconds LAMMPS spent in its ``run`` loops (summed)."""
        return loop_time(self.log)

    @property
    def steps(self) -> int:
        return sum(int(m.group(3)) for m in _LOOP.finditer(self.log))


def find_lmp(lmp: str | None = None) -> str | None:
    """Path of the LAMMPS executable (``lmp``, or ``$COLLIDE_LMP``), or None."""
    name = lmp or os.environ.get("COLLIDE_LMP") or "lmp"
    return shutil.which(name)


def lammps_command(deck: str = "in.lammps", np: int = 1, lmp: str | None = None) -> list[str]:
    """The command line that runs ``deck`` with ``np`` MPI ranks.

    Raises
    ------
    InputError
        If ``np`` is not an integer in [1, 4096].
    ExternalToolError
        If ``lmp`` (or ``mpirun`` for np > 1) is not installed.
    """
    np = _check.integer("np", np, 1, 4096)
    if lmp is not None and (not isinstance(lmp, str) or not lmp.strip()):
        raise InputError(f"lmp = {lmp!r} is invalid: must be the name or path of the LAMMPS "
                         "executable")
    exe = find_lmp(lmp)
    if exe is None:
        name = lmp or os.environ.get("COLLIDE_LMP") or "lmp"
        raise ExternalToolError(f"LAMMPS ({name!r}, from --lmp, $COLLIDE_LMP or the default "
                                f"lmp) is not installed: install {LAMMPS_PACKAGE}")
    cmd = [exe, "-in", deck, "-log", "log.lammps", "-screen", "none", "-nocite"]
    if np > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            raise ExternalToolError(f"np = {np} needs mpirun, which is not installed (use np = 1 or "
                             "install openmpi-bin)")
        extra = ["--allow-run-as-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []
        cmd = [mpirun, *extra, "-np", str(np), *cmd]
    return cmd


def run_lammps(folder, deck: str = "in.lammps", np: int = 1, lmp: str | None = None,
               timeout: float | None = None, check: bool = True) -> LammpsRun:
    """Run ``folder/deck`` with LAMMPS in ``folder``; the log is ``folder/log.lammps``.

    Parameters
    ----------
    folder : path
        Folder holding the deck and its data file (as written by :func:`collide.export.lammps`).
    deck : str
        Input file name inside ``folder``.
    np : int
        MPI ranks; > 1 runs ``mpirun -np np lmp``.
    lmp : str, optional
        LAMMPS executable; default ``$COLLIDE_LMP`` or ``lmp``.
    timeout : float, optional
        Seconds before the run is killed (then :class:`~collide.errors.ExternalToolError`).
    check : bool
        Raise :class:`~collide.errors.ExternalToolError` with the log's last ERROR line
        if LAMMPS fails.

    Returns
    -------
    LammpsRun
    """
    folder = Path(folder)
    if not (folder / deck).is_file():
        raise InputError(f"deck = {str(folder / deck)!r} is invalid: no such file")
    if timeout is not None:
        timeout = _check.positive("timeout", timeout)
    cmd = lammps_command(deck, np=np, lmp=lmp)
    try:
        proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise ExternalToolError(f"LAMMPS did not finish in {timeout:g} s in {folder} (killed; "
                                f"see {folder / 'log.lammps'})") from None
    except OSError as exc:
        raise ExternalToolError(f"LAMMPS ({cmd[0]}) could not be started in {folder}: "
                                f"{exc.strerror or exc}") from None
    log_path = folder / "log.lammps"
    log = log_path.read_text(errors="replace") if log_path.exists() else ""
    if check and (proc.returncode != 0 or "\nERROR" in log or log.startswith("ERROR")):
        errors = [ln for ln in (log + proc.stdout + proc.stderr).splitlines() if "ERROR" in ln]
        raise ExternalToolError(f"LAMMPS failed in {folder} (exit {proc.returncode}): "
                                + (errors[-1] if errors else proc.stderr.strip()[-500:])
                                + f"; see {log_path}")
    return LammpsRun(folder=folder, command=tuple(cmd), returncode=proc.returncode, log=log)


def loop_time(log: str) -> float:
    """Sum of the ``Loop time of T ...`` values [s] in a LAMMPS log text."""
    times = [float(m.group(1)) for m in _LOOP.finditer(log)]
    if not times:
        raise InputError("log is invalid: it holds no 'Loop time of' line (did the run start?)")
    return float(sum(times))


def log_prints(log: str, tag: str) -> list[list[str]]:
    """Fields of every log line that starts with ``tag`` (our decks ``print`` results so)."""
    return [ln.split()[1:] for ln in log.splitlines() if ln.startswith(tag + " ")]
