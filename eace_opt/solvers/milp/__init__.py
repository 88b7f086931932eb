"""MILP backends: each solves a :class:`~eace_opt.formulations.model.MILPModel`."""

from eace_opt.solvers.milp.base import MILPSolution as MILPSolution
from eace_opt.solvers.milp.base import get_backend as get_backend

__all__ = ["MILPSolution", "get_backend"]
