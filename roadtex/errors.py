"""Errors raised by readers of user-provided files."""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """A file a user (or an instrument) provided is missing or malformed.

    The message always names the file, the field and what was expected, so a
    failed rule tells the user what to fix without a traceback hunt.
    """

    def __init__(self, path: str | Path, field: str, problem: str):
        self.path = Path(path)
        self.field = field
        self.problem = problem
        super().__init__(f"{self.path}: {field}: {problem}")
