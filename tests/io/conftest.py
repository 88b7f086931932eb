"""Print the fuzz test's count of generated inputs per format in the terminal summary."""

from __future__ import annotations

import json

import pytest


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """One line per run of ``test_fuzz.py``: inputs per format and their total."""
    factory = getattr(terminalreporter.config, "_tmp_path_factory", None)
    if factory is None:
        return
    counts_file = factory.getbasetemp() / "fuzz_counts.json"
    if not counts_file.exists():
        return
    counts = json.loads(counts_file.read_text())
    listed = ", ".join(f"{k}={v}" for k, v in counts.items())
    failed = [r for r in terminalreporter.stats.get("failed", []) if "test_fuzz" in r.nodeid]
    verdict = f"{len(failed)} fuzz test(s) failed" if failed else "all handled"
    terminalreporter.write_sep("-", f"fuzz inputs per format ({verdict})")
    terminalreporter.write_line(f"{listed}; total {sum(counts.values())}")
