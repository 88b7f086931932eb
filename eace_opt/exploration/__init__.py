"""Simulated UAV-UGV exploration: Algorithm 3, the TERRA and UAV-only baselines, metrics.

``run_mission(make_world(1), MissionConfig(method="ours", seed=0))`` runs one mission of the
paper's pipeline (:mod:`.mission`); :mod:`.experiment` runs the environments × methods × seeds
grid behind ``eace experiment``. Worlds live in :mod:`.worlds`.
"""

from eace_opt.exploration.config import METHODS as METHODS
from eace_opt.exploration.config import MissionConfig as MissionConfig
from eace_opt.exploration.mission import run_mission as run_mission

__all__ = ["METHODS", "MissionConfig", "run_mission"]
