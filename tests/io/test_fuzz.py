"""Fuzzing the readers: any mutation of a valid file is read or refused with an EaceError.

Each format starts from a valid file (classic, OPLib with coordinates and with an explicit
matrix, eace-op coordinates/matrix/roadmap JSON, a coupled instance, an OP and a coupled
solution). Hypothesis mutates it (tokens, lines and bytes of the text formats; values, keys
and list entries of the JSON objects, replaced by other types, huge, NaN or negative
numbers), then checks:

- the API: ``read_instance`` (or ``read_solution`` + the claim parser) returns a value or
  raises an :class:`~eace_opt.errors.EaceError`, never another exception;
- the CLI: ``eace solve`` (instances) or ``eace validate`` (solutions) exits 0 (1 for a
  solution that reads but breaks a rule) or 2 with exactly one ``eace: error:`` line.

The number of inputs generated per format is written to ``fuzz_counts.json`` in the pytest
temporary folder and printed in the terminal summary (``tests/io/conftest.py``).
"""

from __future__ import annotations

import collections
import copy
import json
import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eace_opt.cli import main
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import EaceError
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance, read_solution, result_from_dict
from eace_opt.io.solution import coupled_result_from_dict

TESTS = Path(__file__).parents[1]
IO = TESTS / "data" / "io"
HOSTILE = TESTS / "hostile" / "files"

TEXT_SEEDS = {
    "classic": IO / "classic_tiny.txt",
    "oplib-coords": IO / "tiny_euc.oplib",
    "oplib-matrix": IO / "tiny_full.oplib",
}
JSON_SEEDS = {
    "json-coordinates": IO / "tiny_coords.json",
    "json-matrix": IO / "tiny_matrix.json",
    "json-roadmap": IO / "tiny_roadmap.json",
    "coupled": HOSTILE / "coupled_tiny.json",
}
SOLUTION_SEEDS = {
    "solution": (HOSTILE / "tiny.json", HOSTILE / "tiny.solution.json"),
    "coupled-solution": (HOSTILE / "coupled_tiny.json", HOSTILE / "coupled_tiny.solution.json"),
}
EXAMPLES = 100
"""Inputs per format (9 formats; the module stays under a minute)."""

COUNTS: collections.Counter[str] = collections.Counter()
COUNTS_FILE = "fuzz_counts.json"

HOSTILE_TOKENS = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "-0",
    "0",
    "1e308",
    "-1e308",
    "1e400",
    "1e-320",
    "9" * 40,
    "1_000",
    "１２",
    "abc",
    ":",
    "EOF",
    "-1",
    "NODE_SCORE_SECTION",
    "DEPOT_SECTION",
    "TYPE : TSP",
    "DIMENSION : 100000",
    "\x00",
]
HOSTILE_VALUES: list[Any] = [
    None,
    True,
    False,
    "x",
    "3",
    "",
    [],
    {},
    [[]],
    [None],
    {"a": 1},
    math.nan,
    math.inf,
    -math.inf,
    -1,
    -1.5,
    0,
    1e308,
    -1e308,
    10**30,
    2**63,
    0.5,
    "eace-op",
    "eace-coupled",
]


@pytest.fixture(scope="module", autouse=True)
def report_counts(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """After the module: save how many inputs each format received (``conftest`` prints it)."""
    COUNTS.clear()
    yield
    out = tmp_path_factory.getbasetemp() / COUNTS_FILE
    out.write_text(json.dumps(dict(sorted(COUNTS.items())), indent=1) + "\n")


# --- mutations ---------------------------------------------------------------------------


@st.composite
def mutated_text(draw: st.DrawFn, text: str) -> bytes:
    """``text`` after one to three token, line or byte mutations."""
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(
            st.sampled_from(["token", "drop-token", "dup-token", "line", "bytes", "truncate"])
        )
        k = draw(st.integers(0, max(len(lines) - 1, 0)))
        if not lines:
            lines = [draw(st.sampled_from(HOSTILE_TOKENS))]
            continue
        tokens = lines[k].split()
        if op in ("token", "drop-token", "dup-token") and tokens:
            j = draw(st.integers(0, len(tokens) - 1))
            if op == "token":
                tokens[j] = draw(st.sampled_from(HOSTILE_TOKENS) | st.text(max_size=4))
            elif op == "drop-token":
                del tokens[j]
            else:
                tokens.insert(j, tokens[j])
            lines[k] = " ".join(tokens)
        elif op == "line":
            how = draw(st.sampled_from(["delete", "duplicate", "swap"]))
            if how == "delete":
                del lines[k]
            elif how == "duplicate":
                lines.insert(k, lines[k])
            else:
                m = draw(st.integers(0, len(lines) - 1))
                lines[k], lines[m] = lines[m], lines[k]
        elif op == "truncate":
            lines = lines[:k]
    data = ("\n".join(lines) + "\n").encode("utf-8")
    if draw(st.booleans()):
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    return data


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices) to a value inside a parsed JSON object."""
    out = [prefix]
    if isinstance(obj, dict):
        for key, value in obj.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            out += _paths(value, (*prefix, i))
    return out


@st.composite
def mutated_json(draw: st.DrawFn, text: str) -> bytes:
    """A parsed JSON object after one to three value, key or entry mutations, re-serialised."""
    obj = json.loads(text)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(obj) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = obj
        for step in path[:-1]:
            parent = parent[step]
        last = path[-1]
        op = draw(st.sampled_from(["replace", "replace", "delete", "duplicate", "unknown-key"]))
        if op == "replace":
            parent[last] = copy.deepcopy(draw(st.sampled_from(HOSTILE_VALUES)))
        elif op == "delete":
            del parent[last]
        elif op == "duplicate" and isinstance(parent, list):
            parent.insert(last, parent[last])
        elif op == "unknown-key" and isinstance(parent, dict):
            parent[f"{last}x"] = parent[last]
    data = json.dumps(obj).encode("utf-8")
    if draw(st.integers(0, 3)) == 0:
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=3)) + data[at:]
    return data


# --- checks ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One folder for the generated inputs (each overwrites the previous one)."""
    return tmp_path_factory.mktemp("fuzz")


def _write(folder: Path, data: bytes, suffix: str) -> Path:
    path = folder / f"input{suffix}"
    path.write_bytes(data)
    return path


def _api_reads_or_refuses(read: Callable[[], Any]) -> Any:
    """The value read, or None when the reader refused with an EaceError (nothing else)."""
    try:
        return read()
    except EaceError:
        return None


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str], ok: tuple[int, ...]) -> None:
    """``eace argv`` ends with an exit code in ``ok`` or with exit 2 and exactly one line."""
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    if code == 2:
        lines = captured.err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("eace: error: "), captured.err
    else:
        assert code in ok, (code, captured.err[-500:])


def _check_instance(path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    inst = _api_reads_or_refuses(lambda: read_instance(path))
    assert inst is None or isinstance(inst, OPInstance | CoupledInstance)
    argv = ["solve", str(path), "--solver", "greedy", "--format", "json"]
    if isinstance(inst, CoupledInstance):
        argv += ["--coupling", "utility"]
    _cli(argv, capsys, ok=(0,))


FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)


@pytest.mark.parametrize("fmt", sorted(TEXT_SEEDS))
@FUZZ
@given(data=st.data())
def test_mutated_text_instance(
    fmt: str, data: st.DataObject, fuzz_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seed = TEXT_SEEDS[fmt]
    path = _write(fuzz_dir, data.draw(mutated_text(seed.read_text())), seed.suffix)
    COUNTS[fmt] += 1
    _check_instance(path, capsys)


@pytest.mark.parametrize("fmt", sorted(JSON_SEEDS))
@FUZZ
@given(data=st.data())
def test_mutated_json_instance(
    fmt: str, data: st.DataObject, fuzz_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(fuzz_dir, data.draw(mutated_json(JSON_SEEDS[fmt].read_text())), ".json")
    COUNTS[fmt] += 1
    _check_instance(path, capsys)


@pytest.mark.parametrize("fmt", sorted(SOLUTION_SEEDS))
@FUZZ
@given(data=st.data())
def test_mutated_solution(
    fmt: str, data: st.DataObject, fuzz_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    instance_file, seed = SOLUTION_SEEDS[fmt]
    path = _write(fuzz_dir, data.draw(mutated_json(seed.read_text())), ".json")
    COUNTS[fmt] += 1
    instance = read_instance(instance_file)

    def claim() -> Any:
        sol = read_solution(path)
        if isinstance(instance, CoupledInstance):
            return coupled_result_from_dict(sol, instance, path=path)
        assert isinstance(instance, OPInstance)
        return result_from_dict(sol, instance, path=path)

    _api_reads_or_refuses(claim)
    _cli(["validate", str(instance_file), str(path)], capsys, ok=(0, 1))
