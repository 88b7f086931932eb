"""MILP backends: each solves a :class:`~eace_opt.formulations.model.MILPModel`."""

from eace_opt.solvers.milp.base import MILPSolution as MILPSolution
from eace_opt.solvers.milp.base import Session as Session
from eace_opt.solvers.milp.base import get_backend as get_backend
from eace_opt.solvers.milp.base import open_session as open_session
from eace_opt.solvers.milp.base import supports_session as supports_session

__all__ = ["MILPSolution", "Session", "get_backend", "open_session", "supports_session"]
