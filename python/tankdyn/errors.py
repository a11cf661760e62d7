"""Exceptions of tankdyn, by kind.

* :class:`InputError` (a :class:`ValueError`): a description file, an override or a function
  argument breaks a rule. ``file``, ``line``, ``key`` and ``rule`` locate the first problem;
  ``problems`` lists all of them (a description is checked as a whole).
* :class:`SimulationError` (a :class:`RuntimeError`): a run stopped before its end (a
  diverging mechanism, a non-finite solution). ``time``, ``element`` and ``quantity`` say
  where; ``results`` holds what was computed up to then, when there is any.

Both derive from :class:`TankdynError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

__all__ = ["TankdynError", "InputError", "SimulationError", "Problem"]


@dataclass(frozen=True)
class Problem:
    """One broken rule, with where it was written."""

    #: The file the key was written in (``builtin:t72.toml`` for an embedded file); ``None``
    #: for a function argument or an override.
    file: Optional[str]
    #: 1-based line in ``file``.
    line: Optional[int]
    #: Dotted key path (``hull.mass``, ``suspension.station[0].x``), or the name of the
    #: function argument.
    key: str
    #: The rule broken, in words (``must be > 0 (got -3)``).
    rule: str
    #: The override that wrote the key (``"speed.kmh=-5"``), when it came from ``overrides``.
    override: Optional[str] = None

    def __str__(self) -> str:
        if self.override is not None:
            at = f"override `{self.override}`: "
        elif self.file is not None and self.line is not None:
            at = f"{self.file}:{self.line}: "
        elif self.file is not None:
            at = f"{self.file}: "
        else:
            at = ""
        return f"{at}`{self.key}` {self.rule}" if self.key else f"{at}{self.rule}"


class TankdynError(Exception):
    """Base class of the exceptions raised by tankdyn."""


class InputError(TankdynError, ValueError):
    """Bad input: a description file, an override or an argument breaks a rule.

    Attributes ``file``, ``line``, ``key`` and ``rule`` are those of the first problem;
    ``problems`` holds every problem found.
    """

    problems: list[Problem]
    file: Optional[str]
    line: Optional[int]
    key: str
    rule: str
    override: Optional[str]

    def __init__(self, message: str, problems: Sequence[Problem] = ()) -> None:
        super().__init__(message)
        self.problems = list(problems)
        first = self.problems[0] if self.problems else Problem(None, None, "", message)
        self.file = first.file
        self.line = first.line
        self.key = first.key
        self.rule = first.rule
        self.override = first.override


class SimulationError(TankdynError, RuntimeError):
    """A run stopped before its end.

    ``time`` [s] is the simulated time of the failed step, ``element`` the body, joint or
    channel where the problem is largest, ``quantity`` what went wrong there (``position``,
    ``newton correction``, ...), ``value`` its value; ``results`` the samples up to the last
    good step (or ``None``).
    """

    def __init__(
        self,
        message: str,
        *,
        time: float,
        element: str,
        quantity: str,
        value: Optional[float] = None,
        reason: str = "",
        results: Any = None,
    ) -> None:
        super().__init__(message)
        self.time = time
        self.element = element
        self.quantity = quantity
        self.value = value
        self.reason = reason
        self.results = results
