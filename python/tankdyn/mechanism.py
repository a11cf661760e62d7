"""Any mechanism file on the multibody engine (``tankdyn mbd run``; format in docs/mbd.md)."""

from __future__ import annotations

import os
from typing import Callable, Optional, Union

from . import _tankdyn
from .errors import SimulationError
from .results import Results

__all__ = ["run_mechanism"]


def run_mechanism(
    path: Union[str, "os.PathLike[str]"],
    progress: Optional[Callable[[float, float], object]] = None,
) -> Results:
    """Runs the dynamics of a mechanism file and returns every output channel (per body
    position, Euler angles, velocities and accelerations in the world frame; joint reactions;
    force elements; energies) with its unit.

    ``progress(t, t_end)`` [s] is called about ten times a second of wall time; an exception
    it raises stops the run and is raised here. Ctrl-C stops the run cleanly
    (``KeyboardInterrupt``). The run itself releases the GIL.

    Raises :class:`~tankdyn.errors.InputError` for a bad file (with its line and key) and
    :class:`~tankdyn.errors.SimulationError` when the run stops early (``time``, ``element``,
    ``quantity``; ``results`` holds the samples up to the last good step).
    """
    try:
        raw = _tankdyn.run_mechanism(os.fspath(path), progress)
    except SimulationError as e:
        if isinstance(e.results, dict):
            e.results = Results._from_raw(e.results)
        raise
    return Results._from_raw(raw)
