"""eace-opt: orienteering solvers and energy-aware UAV-UGV collaborative exploration.

The public API is a handful of names::

    from eace_opt import read_instance, solve, validate
    inst = read_instance("instances/op/uniform-gen3-n40-path.json")
    res = solve(inst, "milp-gsec", time_limit=10)
    print(res.summary(), validate(inst, res))

The names are loaded on first use (:func:`__getattr__`): ``import eace_opt`` (and so every
``eace_opt.<module>`` import, the ``eace`` command's start-up among them) imports neither
numpy nor scipy nor any solver until a name that needs them is asked for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from eace_opt.errors import EaceError as EaceError
from eace_opt.errors import InstanceFormatError as InstanceFormatError
from eace_opt.errors import InvalidInstanceError as InvalidInstanceError
from eace_opt.errors import InvalidParameterError as InvalidParameterError
from eace_opt.errors import UnknownSolverError as UnknownSolverError

if TYPE_CHECKING:
    from eace_opt.instance import OPInstance as OPInstance
    from eace_opt.io import read_instance as read_instance
    from eace_opt.io import read_solution as read_solution
    from eace_opt.io import write_instance as write_instance
    from eace_opt.io import write_solution as write_solution
    from eace_opt.result import Result as Result
    from eace_opt.result import Status as Status
    from eace_opt.solvers.registry import available_solvers as available_solvers
    from eace_opt.solvers.registry import solve as solve
    from eace_opt.validation import ValidationReport as ValidationReport
    from eace_opt.validation import validate as validate

__all__ = [
    "EaceError",
    "InstanceFormatError",
    "InvalidInstanceError",
    "InvalidParameterError",
    "OPInstance",
    "Result",
    "Status",
    "UnknownSolverError",
    "ValidationReport",
    "available_solvers",
    "read_instance",
    "read_solution",
    "solve",
    "validate",
    "write_instance",
    "write_solution",
]

__version__ = "0.1.0"

_LAZY = {
    "OPInstance": "eace_opt.instance",
    "Result": "eace_opt.result",
    "Status": "eace_opt.result",
    "ValidationReport": "eace_opt.validation",
    "available_solvers": "eace_opt.solvers.registry",
    "read_instance": "eace_opt.io",
    "read_solution": "eace_opt.io",
    "solve": "eace_opt.solvers.registry",
    "validate": "eace_opt.validation",
    "write_instance": "eace_opt.io",
    "write_solution": "eace_opt.io",
}
"""Public names loaded on first use, and the module each comes from."""


def __getattr__(name: str) -> Any:
    """Load a public name of :data:`_LAZY` on first use (then it is a plain attribute)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
