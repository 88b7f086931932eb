"""The one JSON conversion: numpy values become JSON values, non-finite numbers are refused."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from eace_opt.io.json_format import dumps_by_key
from eace_opt.jsonable import dumps


def test_dumps_converts_numpy_values() -> None:
    assert json.loads(dumps({"a": np.float64(1.5), "b": np.arange(2)})) == {"a": 1.5, "b": [0, 1]}


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, np.float64("inf")])
def test_dumps_never_writes_nan_or_infinity(value: float) -> None:
    with pytest.raises(ValueError, match="non-finite"):
        dumps({"objective": value})
    with pytest.raises(ValueError, match="non-finite"):
        dumps_by_key({"objective": value})
