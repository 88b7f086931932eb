"""eace-opt: orienteering solvers and energy-aware UAV-UGV collaborative exploration.

The public API is a handful of names::

    from eace_opt import read_instance, solve, validate
    inst = read_instance("instances/op/uniform-gen3-n40-path.json")
    res = solve(inst, "milp-gsec", time_limit=10)
    print(res.summary(), validate(inst, res))
"""

from eace_opt.errors import EaceError as EaceError
from eace_opt.errors import InstanceFormatError as InstanceFormatError
from eace_opt.errors import InvalidInstanceError as InvalidInstanceError
from eace_opt.errors import InvalidParameterError as InvalidParameterError
from eace_opt.errors import UnknownSolverError as UnknownSolverError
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
