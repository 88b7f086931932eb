"""Helpers shared by the readers and writers: text loading, number parsing, safe writing."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

from eace_opt.atomic import atomic_write_text
from eace_opt.errors import InstanceFormatError

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "PathLike",
    "check_node_count",
    "format_number",
    "is_number",
    "parse_float",
    "parse_int",
    "parse_score",
    "read_bytes",
    "read_lines",
    "read_text",
    "write_text",
]

PathLike = str | os.PathLike[str]

MAX_FILE_BYTES = 512 * 2**20
"""Largest instance or solution file the readers load (512 MiB)."""

MAX_NODES = 16_384
"""Most nodes an instance may have: its ``n × n`` float64 distance matrix stays within 2 GiB."""

_NUMBER = re.compile(
    r"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|nan|inf|infinity)",
    re.IGNORECASE,
)
_INTEGER = re.compile(r"[+-]?[0-9]{1,18}")


def read_bytes(path: PathLike) -> bytes:
    """The bytes of a regular file of at most :data:`MAX_FILE_BYTES`.

    Devices, FIFOs and sockets are refused before they are opened (reading them may never
    end); every failure is an :class:`InstanceFormatError` naming the file.
    """
    where = str(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InstanceFormatError("no such file", path=where) from None
    except (OSError, ValueError) as exc:
        raise InstanceFormatError(f"cannot read: {_reason(exc)}", path=where) from None
    if stat.S_ISDIR(info.st_mode):
        raise InstanceFormatError("is a directory, not a file", path=where)
    if not stat.S_ISREG(info.st_mode):
        raise InstanceFormatError("not a regular file (device, FIFO or socket)", path=where)
    if info.st_size > MAX_FILE_BYTES:
        raise InstanceFormatError(_too_large(info.st_size), path=where)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise InstanceFormatError(f"cannot read: {_reason(exc)}", path=where) from None
    if len(data) > MAX_FILE_BYTES:
        raise InstanceFormatError(_too_large(len(data)), path=where)
    return data


def _reason(exc: BaseException) -> str:
    return (exc.strerror if isinstance(exc, OSError) else None) or str(exc)


def _too_large(size: int) -> str:
    return f"file too large ({size / 2**20:.0f} MiB; the limit is {MAX_FILE_BYTES // 2**20} MiB)"


def check_node_count(n: int, *, path: PathLike | None, line: int | None = None) -> None:
    """Refuse an instance of more than :data:`MAX_NODES` nodes before its matrix is allocated."""
    if n > MAX_NODES:
        gib = n * n * 8 / 2**30
        raise InstanceFormatError(
            f"{n} nodes is too many: the {n}x{n} distance matrix would take {gib:.0f} GiB "
            f"(at most {MAX_NODES} nodes, 2 GiB)",
            path=None if path is None else str(path),
            line=line,
        )


def read_text(path: PathLike) -> str:
    """The text of a UTF-8 file (a BOM accepted).

    Raises :class:`InstanceFormatError` when the file is missing, unreadable, not a regular
    file, too large, not UTF-8 text or empty (only whitespace).
    """
    data = read_bytes(path)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InstanceFormatError("not UTF-8 text", path=str(path), line=line) from None
    if not text.strip():
        raise InstanceFormatError("empty file", path=str(path))
    return text


def read_lines(path: PathLike) -> list[str]:
    """The lines of a text file without line endings (LF, CRLF and CR accepted).

    Raises :class:`InstanceFormatError` as :func:`read_text` does.
    """
    return read_text(path).splitlines()


def _number(token: str, *, path: PathLike, line: int, what: str) -> float:
    """The value of an ASCII decimal number, or an :class:`InstanceFormatError`.

    Stricter than ``float``: ``1_000``, full-width digits and surrounding spaces are refused.
    """
    if not _NUMBER.fullmatch(token):
        raise InstanceFormatError(f"{what}: {token!r} is not a number", path=str(path), line=line)
    return float(token)


def parse_float(token: str, *, path: PathLike, line: int, what: str) -> float:
    """``float(token)`` or an :class:`InstanceFormatError` naming ``what``, file and line."""
    value = _number(token, path=path, line=line, what=what)
    if not math.isfinite(value):
        raise InstanceFormatError(
            f"{what}: {token!r} is not a finite number", path=str(path), line=line
        )
    return value


def is_number(token: str) -> bool:
    """Whether ``token`` is an ASCII decimal number (tells a header word from a data row)."""
    return _NUMBER.fullmatch(token) is not None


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
    """An ASCII integer (``"3.0"`` accepted) or an :class:`InstanceFormatError`."""
    if _INTEGER.fullmatch(token):
        return int(token)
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
    """Write ``text`` to ``path`` atomically (parents created); refuse to overwrite unless
    ``force``. A failed write keeps the previous file (see :mod:`eace_opt.atomic`)."""
    return atomic_write_text(path, text, force=force)
