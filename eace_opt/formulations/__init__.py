"""OP formulations: each builds a backend-neutral :class:`MILPModel` from an instance."""

from eace_opt.formulations.model import MILPModel as MILPModel

__all__ = ["MILPModel"]
