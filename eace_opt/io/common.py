"""Helpers shared by the readers and writers: text loading, number parsing, safe writing."""

from __future__ import annotations

import math
import os
from pathlib import Path

from eace_opt.errors import InstanceFormatError, OutputExistsError

__all__ = [
    "PathLike",
    "format_number",
    "is_number",
    "parse_float",
    "parse_int",
    "parse_score",
    "read_lines",
    "write_text",
]

PathLike = str | os.PathLike[str]


def read_lines(path: PathLike) -> list[str]:
    """The lines of a text file without line endings (LF, CRLF and CR accepted).

    Raises :class:`InstanceFormatError` when the file is missing, unreadable, not UTF-8
    text or empty (only blank lines).
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InstanceFormatError("no such file", path=str(path)) from None
    except IsADirectoryError:
        raise InstanceFormatError("is a directory, not a file", path=str(path)) from None
    except OSError as exc:
        raise InstanceFormatError(f"cannot read: {exc.strerror}", path=str(path)) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InstanceFormatError("not UTF-8 text", path=str(path), line=line) from None
    lines = text.splitlines()
    if not any(s.strip() for s in lines):
        raise InstanceFormatError("empty file", path=str(path))
    return lines


def _number(token: str, *, path: PathLike, line: int, what: str) -> float:
    """``float(token)``, or an :class:`InstanceFormatError` when it is not a number at all."""
    try:
        return float(token)
    except ValueError:
        raise InstanceFormatError(
            f"{what}: {token!r} is not a number", path=str(path), line=line
        ) from None


def parse_float(token: str, *, path: PathLike, line: int, what: str) -> float:
    """``float(token)`` or an :class:`InstanceFormatError` naming ``what``, file and line."""
    value = _number(token, path=path, line=line, what=what)
    if not math.isfinite(value):
        raise InstanceFormatError(
            f"{what}: {token!r} is not a finite number", path=str(path), line=line
        )
    return value


def is_number(token: str) -> bool:
    """Whether ``float(token)`` succeeds (used to tell a header word from a data row)."""
    try:
        float(token)
    except ValueError:
        return False
    return True


def parse_score(token: str, *, path: PathLike, line: int, node: int | None = None) -> float:
    """A node score: a finite number ``>= 0``, else an :class:`InstanceFormatError`."""
    value = _number(token, path=path, line=line, what="score")
    if not math.isfinite(value) or value < 0:
        of = "" if node is None else f" of node {node}"
        raise InstanceFormatError(
            f"score: {token}{of} must be a finite number >= 0", path=str(path), line=line
        )
    return value


def parse_int(token: str, *, path: PathLike, line: int, what: str) -> int:
    """``int(token)`` (``"3.0"`` accepted) or an :class:`InstanceFormatError`."""
    try:
        return int(token)
    except ValueError:
        pass
    value = parse_float(token, path=path, line=line, what=what)
    if not value.is_integer():
        raise InstanceFormatError(f"{what}: {token!r} is not an integer", path=str(path), line=line)
    return int(value)


def format_number(x: float) -> str:
    """Shortest text that reads back to exactly ``x`` (integers without a decimal point)."""
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def write_text(path: PathLike, text: str, *, force: bool = False) -> Path:
    """Write ``text`` to ``path`` (parents created); refuse to overwrite unless ``force``."""
    p = Path(path)
    if p.exists() and not force:
        raise OutputExistsError(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")
    return p
