"""The error types of collide, one hierarchy for the whole package.

Every error collide raises on purpose is a :class:`CollideError`. Each class also
subclasses the built-in that a caller would expect (diffrax's pattern:
``TermAndSolverIncompatible(ValueError)``), so ``except ValueError`` keeps catching
bad input. The command line maps each class to one line and one exit code
(:data:`EXIT_CODES`, used by :func:`collide.cli.main`).

===========================  ==================  =====  ====================================
class                        built-in base       exit   meaning
===========================  ==================  =====  ====================================
:class:`InputError`          ``ValueError``      2      bad input: names the parameter, its
                                                        value and the valid range
:class:`ResultsFolderError`  ``ValueError``      2      a results folder that cannot be used
                                                        (corrupt, locked, another run's)
:class:`SolverError`         ``RuntimeError``    3      a numerical solve did not reach its
                                                        end (carries diffrax's message)
:class:`SimulationError`     ``RuntimeError``    3      a run stopped by a failure check; its
                                                        last good checkpoint is kept
:class:`ExternalToolError`   ``RuntimeError``    4      LAMMPS (or another program) is
                                                        missing or failed
===========================  ==================  =====  ====================================

Ctrl-C exits 130 (128 + SIGINT).
"""

from __future__ import annotations

__all__ = ["CollideError", "InputError", "ResultsFolderError", "SolverError",
           "SimulationError", "ExternalToolError", "EXIT_CODES", "exit_code"]


class CollideError(Exception):
    """Base of every error collide raises on purpose."""


class InputError(CollideError, ValueError):
    """Bad input: the message names the parameter, its value and the valid range."""


class ResultsFolderError(CollideError, ValueError):
    """A results folder that cannot be used as it is; the message names the file."""


class SolverError(CollideError, RuntimeError):
    """A numerical solve that did not reach its end; the message says why."""


class SimulationError(CollideError, RuntimeError):
    """A run stopped by a failure check (overlap, tunnelling, non-finite state).

    Attributes
    ----------
    state : object or None
        The last good state before the failure, when known.
    failure : dict
        What failed, where and when (written to ``failure.json`` by the runner).
    """

    def __init__(self, message: str, *, state=None, failure: dict | None = None):
        super().__init__(message)
        self.state = state
        self.failure = dict(failure or {})


class ExternalToolError(CollideError, RuntimeError):
    """An external program (LAMMPS, mpirun) is missing or failed."""


#: exit code of the ``collide`` command for each error class (most specific first)
EXIT_CODES: tuple[tuple[type[BaseException], int], ...] = (
    (InputError, 2),
    (ResultsFolderError, 2),
    (SimulationError, 3),
    (SolverError, 3),
    (ExternalToolError, 4),
    (KeyboardInterrupt, 130),
)


def exit_code(exc: BaseException) -> int | None:
    """The CLI exit code for ``exc``, or None if it is not one of collide's errors."""
    for cls, code in EXIT_CODES:
        if isinstance(exc, cls):
            return code
    return None
