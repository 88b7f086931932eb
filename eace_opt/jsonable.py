"""The one conversion of toolkit values (numpy scalars and arrays, tuples, ids) to JSON values.

Results, solution files, instance files and experiment records all write ``stats`` and
``metadata`` dictionaries that may hold numpy values; :func:`to_jsonable` is the single rule
that turns them into what :func:`json.dumps` accepts, so every file agrees on the encoding.
:func:`dumps` is the one place that turns such data into JSON text: it refuses ``NaN`` and
infinities (which :func:`json.dumps` would write as the non-JSON ``NaN`` / ``Infinity``).
It lives beside :mod:`eace_opt.tolerance` rather than in :mod:`eace_opt.io` because
:mod:`eace_opt.result` needs it and :mod:`eace_opt.io` imports the result.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["dumps", "to_jsonable"]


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


def dumps(value: Any, **kwargs: Any) -> str:
    """``value`` as JSON text (through :func:`to_jsonable`); ``ValueError`` naming the problem
    when it holds a ``NaN`` or an infinity, never the non-JSON ``NaN`` / ``Infinity``."""
    try:
        return json.dumps(to_jsonable(value), allow_nan=False, **kwargs)
    except ValueError as exc:
        raise ValueError(f"cannot write a non-finite number as JSON ({exc})") from None
