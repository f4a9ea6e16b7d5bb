"""Run a benchmark by name and print one JSON line of figures (`tactic bench <name> [overrides]`)."""

from __future__ import annotations

import json
import sys

from tactic_data.cli import dispatch


def emit(figures: dict) -> dict:
    """Print a benchmark's figures as one JSON line (the contract of every `tactic bench`)."""
    print(json.dumps(figures, sort_keys=True), flush=True)
    return figures


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    return dispatch(argv, "tactic.benchmarks", None, "usage: tactic bench <name> [overrides]\n\nBenchmarks:", "benchmark")
