"""Errors raised for invalid input (expected planning failures are statuses, not errors)."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario that cannot be used, with where and what.

    Attributes
    ----------
    source : the file (or ``builtin:NAME``) the scenario came from.
    field : dotted path of the offending field (``obstacles[2].radius``), or "" for the
        file as a whole.
    problem : what is wrong, in words a user can act on.
    """

    def __init__(self, source: str, field: str, problem: str) -> None:
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {problem}")
        self.source = source
        self.field = field
        self.problem = problem


class InputError(ValueError):
    """A command-line flag whose value is out of range, names nothing, or cannot be used
    (reported with exit status 2); the message names the flag."""
