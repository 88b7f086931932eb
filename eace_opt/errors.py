"""Exception types shared by the whole toolkit.

Bad input (a malformed file, an out-of-range field) is an error the user can fix and carries
where it happened; an infeasible problem is *not* an exception for solvers, which return a
result with status ``infeasible`` instead.
"""

from __future__ import annotations

import os

__all__ = [
    "EaceError",
    "InfeasibleInstanceError",
    "InstanceFormatError",
    "InvalidInstanceError",
    "InvalidParameterError",
    "OutputExistsError",
    "UnknownSolverError",
]


class EaceError(Exception):
    """Base class of every error raised on purpose by eace-opt."""


class _FieldError(EaceError, ValueError):
    """A value out of range; ``field``, when given, names it and prefixes the message."""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        self.field = field
        super().__init__(f"{field}: {message}" if field else message)


class InvalidInstanceError(_FieldError):
    """An instance's data breaks a rule (shape, sign, index range); ``field`` names the culprit."""


class InstanceFormatError(EaceError, ValueError):
    """A file could not be read; the message names the file and, when known, the line."""

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None) -> None:
        self.path = path
        self.line = line
        where = path or "<input>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {message}")


class InfeasibleInstanceError(EaceError):
    """Raised only where no result object can carry the answer (e.g. a required path is absent)."""


class InvalidParameterError(_FieldError):
    """A robot, sensor or solver parameter is out of range; ``field`` names it."""


class OutputExistsError(EaceError, FileExistsError):
    """A writer refused to overwrite an existing file (pass ``force=True`` / ``--force``)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = str(path)
        super().__init__(f"{path}: file exists (use force=True / --force to overwrite)")


class UnknownSolverError(EaceError, KeyError):
    """No solver (or MILP backend) is registered under the requested name."""

    def __init__(self, message: str, *, name: str | None = None) -> None:
        self.name = name
        super().__init__(message)

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""
