"""OP solvers, reached by name through the registry."""

from eace_opt.solvers.registry import SolverInfo as SolverInfo
from eace_opt.solvers.registry import available_solvers as available_solvers
from eace_opt.solvers.registry import get_solver as get_solver
from eace_opt.solvers.registry import register as register
from eace_opt.solvers.registry import solve as solve

__all__ = ["SolverInfo", "available_solvers", "get_solver", "register", "solve"]
