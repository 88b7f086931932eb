"""Helpers shared by the subcommands: reading instances, rich consoles, option parsing."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any

from rich.console import Console

from eace_opt.cli import CLIError

__all__ = ["console", "parse_assignments"]


def console() -> Console:
    """A rich console on the current ``sys.stdout`` (wide enough for result tables)."""
    return Console(file=sys.stdout, width=max(120, Console(file=sys.stdout).width))


def parse_assignments(items: Sequence[str] | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings as a dict; values are JSON literals when they parse, else text."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise CLIError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out
