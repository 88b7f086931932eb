"""Reader guards: strict number syntax, no numpy warnings, BOM in coupled JSON, claim checks."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import pytest

from eace_opt.coupled.validation import validate_coupled
from eace_opt.errors import InstanceFormatError
from eace_opt.io import read_instance, read_json_instance, read_solution, result_from_dict
from eace_opt.io.common import is_number, parse_float, parse_int
from eace_opt.io.coupled_json import read_coupled_json
from eace_opt.io.solution import coupled_result_from_dict

HOSTILE = Path(__file__).parents[1] / "hostile" / "files"


@pytest.mark.parametrize("token", ["1_000", "１０", " 1", "1 ", "0x10", "1e", "--1", ""])
def test_python_float_extensions_are_not_numbers(token: str) -> None:
    assert not is_number(token)
    with pytest.raises(InstanceFormatError, match="is not a number"):
        parse_float(token, path="f.txt", line=3, what="x")


@pytest.mark.parametrize(("token", "value"), [("1e5", 1e5), ("-.5", -0.5), ("+3.", 3.0)])
def test_ascii_numbers_still_parse(token: str, value: float) -> None:
    assert parse_float(token, path="f.txt", line=1, what="x") == value


def test_an_integer_with_thousands_of_digits_is_a_format_error() -> None:
    with pytest.raises(InstanceFormatError, match="not a finite number"):
        parse_int("9" * 5000, path="f.txt", line=1, what="DIMENSION")
    assert parse_int("-12", path="f.txt", line=1, what="id") == -12


@pytest.mark.parametrize(
    "name",
    ["classic_huge_coordinates.txt", "huge_coordinates.json", "oplib_huge_coordinates.oplib"],
)
def test_overflowing_coordinates_raise_without_a_numpy_warning(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InstanceFormatError, match="coordinates too large") as err:
            read_instance(HOSTILE / name)
    assert err.value.path == str(HOSTILE / name)


def test_coupled_json_accepts_a_bom(tmp_path: Path) -> None:
    plain = HOSTILE / "coupled_tiny.json"
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert read_coupled_json(bom).uav_budget_m == read_coupled_json(plain).uav_budget_m


def test_coupled_fallback_must_be_a_json_boolean() -> None:
    inst = read_coupled_json(HOSTILE / "coupled_tiny.json")
    data = read_solution(HOSTILE / "coupled_tiny.solution.json")
    assert coupled_result_from_dict(data, inst).fallback is False
    with pytest.raises(InstanceFormatError, match="'fallback': 'false' is not a JSON boolean"):
        coupled_result_from_dict({**data, "fallback": "false"}, inst)


@pytest.mark.parametrize("field", ["objective", "uav_reward", "ugv_reward", "bound"])
def test_validate_coupled_flags_a_nan_claim(field: str) -> None:
    inst = read_coupled_json(HOSTILE / "coupled_tiny.json")
    data = read_solution(HOSTILE / "coupled_tiny.solution.json")
    result = coupled_result_from_dict(data, inst)
    assert validate_coupled(inst, result).ok
    bad = type(result).from_dict({**data, field: math.nan})
    report = validate_coupled(inst, bad)
    assert any(f"{field} nan is not a finite number" in v for v in report.violations)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"objective": None}, "'objective': null"),
        ({"bound": math.inf}, "'bound': inf is not a finite number"),
        ({"length": math.nan}, "'length': nan is not a finite number"),
        ({"instance": "other"}, "the solution is for 'other', not 'tiny'"),
        ({"route_ids": [1, 4, 3, 2, 1]}, "the ids name another route"),
        ({"walk": [0, True]}, "'walk': must be a list of node ids"),
    ],
)
def test_result_from_dict_refuses_claims_it_cannot_check(
    change: dict[str, object], message: str
) -> None:
    inst = read_json_instance(HOSTILE / "tiny.json")
    data = json.loads((HOSTILE / "tiny.solution.json").read_text())
    assert result_from_dict(data, inst) is not None
    with pytest.raises(InstanceFormatError, match=message.replace("(", r"\(")):
        result_from_dict({**data, **change}, inst, path="s.json")
