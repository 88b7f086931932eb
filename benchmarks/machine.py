"""What the benchmark reports record about the machine while they time things."""

from __future__ import annotations

import os
import subprocess


def uptime() -> str:
    """The ``uptime`` line (the load averages when the command is missing)."""
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "load average: " + ", ".join(f"{v:.2f}" for v in os.getloadavg())
