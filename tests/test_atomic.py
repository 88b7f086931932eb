"""Atomic writes: a failed write keeps the previous file and leaves no temporary file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from eace_opt.atomic import atomic_call, atomic_open, atomic_write_text
from eace_opt.errors import OutputExistsError
from eace_opt.io.common import write_text


def test_write_replaces_the_file_with_normal_permissions(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "a.json"
    atomic_write_text(path, "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two" and list(path.parent.iterdir()) == [path]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_failing_write_keeps_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    path.write_text("good")
    with pytest.raises(OSError, match="disk full"), atomic_open(path) as fh:
        fh.write("half")
        raise OSError("disk full")
    assert path.read_text() == "good" and list(tmp_path.iterdir()) == [path]


def test_interrupt_keeps_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "a.png"
    path.write_bytes(b"good")

    def write(tmp: Path) -> None:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"ha")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_call(path, write)
    assert path.read_bytes() == b"good" and list(tmp_path.iterdir()) == [path]


def test_write_text_refuses_an_existing_file_without_force(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    write_text(path, "one")
    with pytest.raises(OutputExistsError):
        write_text(path, "two")
    write_text(path, "two", force=True)
    assert path.read_text() == "two"


def test_write_text_over_a_file_size_limit_keeps_the_old_file(tmp_path: Path) -> None:
    resource = pytest.importorskip("resource")
    import signal

    path = tmp_path / "a.txt"
    path.write_text("good")
    old = resource.getrlimit(resource.RLIMIT_FSIZE)
    handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (100, old[1]))
    try:
        with pytest.raises(OSError):
            write_text(path, "x" * 10_000, force=True)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, old)
        signal.signal(signal.SIGXFSZ, handler)
    assert path.read_text() == "good" and list(tmp_path.iterdir()) == [path]


def test_a_write_over_a_file_size_limit_names_the_target(tmp_path: Path) -> None:
    resource = pytest.importorskip("resource")
    import errno
    import signal

    path = tmp_path / "big.txt"
    old = resource.getrlimit(resource.RLIMIT_FSIZE)
    handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (100, old[1]))
    try:
        with pytest.raises(OSError) as err:
            atomic_write_text(path, "x" * 10_000)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, old)
        signal.signal(signal.SIGXFSZ, handler)
    assert (err.value.errno, err.value.filename) == (errno.EFBIG, str(path))
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_names_the_target(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    path = tmp_path / "a.csv"
    with pytest.raises(OSError, match="No space left") as err:
        atomic_write_text(path, "a,b\n")
    assert err.value.filename == str(path) and list(tmp_path.iterdir()) == []
