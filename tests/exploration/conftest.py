"""Shared fixtures of the exploration tests."""

from __future__ import annotations

import argparse

import pytest


@pytest.fixture
def mission_parser() -> argparse.ArgumentParser:
    """A parser with the ``explore`` and ``experiment`` subcommands, as the CLI builds them."""
    from eace_opt.cli.experiment import add_parser as add_experiment
    from eace_opt.cli.explore import add_parser as add_explore

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    add_explore(sub)
    add_experiment(sub)
    return parser
