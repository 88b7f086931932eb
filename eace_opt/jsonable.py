"""The one conversion of toolkit values (numpy scalars and arrays, tuples, ids) to JSON values.

Results, solution files, instance files and experiment records all write ``stats`` and
``metadata`` dictionaries that may hold numpy values; :func:`to_jsonable` is the single rule
that turns them into what :func:`json.dumps` accepts, so every file agrees on the encoding.
It lives beside :mod:`eace_opt.tolerance` rather than in :mod:`eace_opt.io` because
:mod:`eace_opt.result` needs it and :mod:`eace_opt.io` imports the result.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(value: Any) -> Any:
    """``value`` as plain JSON data.

    ``None``, strings, booleans and numbers pass unchanged; numpy scalars become Python
    scalars and arrays nested lists; mappings become objects with string keys, lists and
    tuples become lists (converted element by element); anything else becomes ``str(value)``.
    """
    if value is None or isinstance(value, str | bool | int | float):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    return str(value)
