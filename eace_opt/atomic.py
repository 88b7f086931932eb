"""Atomic file writes: every writer of the package goes through this module.

The data goes to a temporary file in the target's folder, which is moved over the target
(:func:`os.replace`) only once it is complete. A write that fails midway (disk full, file-size
limit, Ctrl-C) leaves the previous file as it was and no temporary file behind, and the
:class:`OSError` it raises names the target file (a failed ``write`` names no file by itself).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from eace_opt.errors import OutputExistsError

__all__ = ["atomic_call", "atomic_open", "atomic_path", "atomic_write_text", "check_writable"]

PathLike = str | os.PathLike[str]

_UMASK = os.umask(0)
os.umask(_UMASK)


def check_writable(path: PathLike, *, force: bool = False) -> Path:
    """Raise :class:`OutputExistsError` when ``path`` exists and not ``force``; else the path."""
    p = Path(path)
    if p.exists() and not force:
        raise OutputExistsError(p)
    return p


@contextmanager
def atomic_path(path: PathLike, *, force: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write to; moved onto ``path`` on success.

    For writers that take a file name (``np.savez``, ``savefig``). Parents are created. With
    ``force=False`` an existing ``path`` raises :class:`OutputExistsError` first.
    """
    target = check_writable(path, force=force)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent
        )
    except OSError as exc:
        raise _naming(exc, target, None) from exc
    tmp = Path(name)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)
        os.close(fd)
        yield tmp
        os.replace(tmp, target)
    except OSError as exc:
        raise _naming(exc, target, tmp) from exc
    finally:
        tmp.unlink(missing_ok=True)


def _naming(exc: OSError, target: Path, tmp: Path | None) -> OSError:
    """``exc`` naming ``target``, unless it names a file other than the temporary one
    (``tmp=None``: the temporary file was being created, whatever it names)."""
    other = tmp is not None and exc.filename not in (None, str(tmp), tmp)
    if exc.errno is None or other:
        return exc
    return OSError(exc.errno, exc.strerror or str(exc), str(target))


@contextmanager
def atomic_open(
    path: PathLike, mode: str = "w", *, force: bool = True, **kwargs: Any
) -> Iterator[IO[Any]]:
    """``open(path, mode)`` on a temporary file that replaces ``path`` when the block succeeds.

    ``mode`` is ``"w"`` or ``"wb"``; ``kwargs`` go to :func:`open` (``encoding``, ``newline``).
    The data is flushed to disk before the move.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', got {mode!r}")
    if mode == "w":
        kwargs.setdefault("encoding", "utf-8")
    with atomic_path(path, force=force) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: PathLike, text: str, *, force: bool = True) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; refuse an existing file unless ``force``."""
    with atomic_open(path, "w", force=force) as fh:
        fh.write(text)
    return Path(path)


def atomic_call(path: PathLike, write: Callable[[Path], object], *, force: bool = True) -> Path:
    """Run ``write(tmp)`` on a temporary path and move the result onto ``path``."""
    with atomic_path(path, force=force) as tmp:
        write(tmp)
    return Path(path)
