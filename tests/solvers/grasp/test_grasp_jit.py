"""The compiled GRASP kernels and the same code run as plain Python (``NUMBA_DISABLE_JIT=1``,
in a subprocess because numba reads it at import) give identical routes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.solvers.grasp import construct
from eace_opt.solvers.registry import solve

ROOT = Path(__file__).resolve().parents[3]
FILES = [
    "instances/op/uniform-random-n15-path.txt",
    "instances/op/clustered-gen3-n25-tour.oplib",
    "instances/op/roadmap-n40-path.json",
]
RUNS = [{"seed": 0, "iterations": 12}, {"seed": 5, "iterations": 8, "construction": "segment"}]

SCRIPT = """
import json, sys
import numpy as np
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.solvers.grasp import construct
from eace_opt.solvers.registry import solve
spec = json.loads(sys.argv[1])
out = {"jit": type(construct.fill).__name__ != "function", "routes": []}
for inst in [read_instance(f) for f in spec["files"]] + [OPInstance.from_matrix(
        np.array(spec["matrix"]), spec["rewards"], start=0, end=1, budget=spec["budget"])]:
    for run in spec["runs"]:
        res = solve(inst, "grasp", **run)
        out["routes"].append([[str(v) for v in res.route], res.objective])
print(json.dumps(out))
"""


def asymmetric() -> OPInstance:
    """A small metric instance with asymmetric distances (climbing costs extra), where 2-opt
    is off and insertion scans read the transposed matrix."""
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 10, size=(14, 2))
    height = rng.uniform(0, 3, size=14)
    dist = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    dist = dist + np.maximum(0.0, height[None, :] - height[:, None])
    return OPInstance.from_matrix(dist, rng.integers(1, 9, 14), start=0, end=1, budget=25.0)


@pytest.mark.slow
def test_compiled_and_plain_python_kernels_agree() -> None:
    assert type(construct.fill).__name__ != "function", "numba should compile the kernels here"
    files = [str(ROOT / f) for f in FILES]
    inst = asymmetric()
    spec = {
        "files": files,
        "runs": RUNS,
        "matrix": inst.dist.tolist(),
        "rewards": inst.rewards.tolist(),
        "budget": inst.budget,
    }
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(spec)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=600,
    )
    plain = json.loads(proc.stdout)
    assert plain["jit"] is False
    compiled = []
    for case in [read_instance(f) for f in files] + [inst]:
        assert isinstance(case, OPInstance)
        for run in RUNS:
            res = solve(case, "grasp", **run)
            compiled.append([[str(v) for v in res.route], res.objective])
    assert plain["routes"] == compiled
    assert len(compiled) == 2 * (len(FILES) + 1)
