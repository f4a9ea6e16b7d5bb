"""The one error type of raw sessions: its message always names the file and the problem."""

from __future__ import annotations

from pathlib import Path


class RawSessionError(RuntimeError):
    def __init__(self, path: str | Path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}")
