"""The coupled UAV/UGV orienteering problem of one exploration tour (paper §III-C).

Data (:class:`CoupledInstance`, :class:`CoupledResult`), the self-contained validator
(:func:`validate_coupled`), the seeded generator, and the couplings registered by name
(``utility`` = Algorithm 2, ``joint``, ``exhaustive``, ``value``) behind :func:`solve_coupled`::

    from eace_opt.coupled import solve_coupled, validate_coupled

Several UAVs carried by one UGV (``CoupledInstance(uavs=k)``): the air layer becomes a team
orienteering problem (:mod:`eace_opt.coupled.team`), the take-offs are timed and repaired
for separation (:mod:`eace_opt.coupled.schedule`) and the validator checks every UAV and
every pair of them.
"""

from eace_opt.coupled.generate import generate_coupled as generate_coupled
from eace_opt.coupled.instance import CoupledInstance as CoupledInstance
from eace_opt.coupled.registry import COUPLINGS as COUPLINGS
from eace_opt.coupled.registry import available_couplings as available_couplings
from eace_opt.coupled.registry import solve_coupled as solve_coupled
from eace_opt.coupled.result import CoupledResult as CoupledResult
from eace_opt.coupled.validation import validate_coupled as validate_coupled

__all__ = [
    "COUPLINGS",
    "CoupledInstance",
    "CoupledResult",
    "available_couplings",
    "generate_coupled",
    "solve_coupled",
    "validate_coupled",
]
