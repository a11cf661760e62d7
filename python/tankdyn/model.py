"""Vehicles, scenarios and the hull ride model.

Descriptions are read exactly as the command line reads them (``tankdyn-spec``: includes,
provenance, overrides, every problem located): ``overrides={"speed.kmh": 30}`` is the
command line's ``--set speed.kmh=30``, and a bad file or override raises
:class:`~tankdyn.errors.InputError` with its file, line, key and rule.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Literal, Mapping, Optional, Union

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from . import _tankdyn
from ._tankdyn import Scenario, Vehicle

__all__ = [
    "Vehicle",
    "Scenario",
    "Mode",
    "load_vehicle",
    "load_scenario",
    "builtin_vehicles",
    "builtin_scenarios",
    "modes",
    "frf",
]

Source = Union[str, "os.PathLike[str]"]
Overrides = Optional[Mapping[str, Any]]


def load_vehicle(source: Source = "t72", overrides: Overrides = None) -> Vehicle:
    """Reads and validates a vehicle: a built-in name (``t72``, ``marder``, ``m113``) or a
    vehicle file, with ``overrides`` (key paths relative to the vehicle:
    ``{"hull.mass": 45000}``)."""
    return _tankdyn.load_vehicle(os.fspath(source), overrides)


def load_scenario(source: Optional[Source] = None, overrides: Overrides = None) -> Scenario:
    """Reads and validates a scenario and its vehicle: a built-in name (see
    :func:`builtin_scenarios`; default ``t72_class_d_20kmh``) or a scenario file, with
    ``overrides`` (``{"speed.kmh": 30, "vehicle.hull.mass": 45000}``: ``vehicle.*`` paths go
    to the vehicle)."""
    return _tankdyn.load_scenario(None if source is None else os.fspath(source), overrides)


def builtin_vehicles() -> list[str]:
    """Names of the built-in vehicles."""
    return _tankdyn.builtin_vehicles()


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios."""
    return _tankdyn.builtin_scenarios()


def _vehicle(vehicle: Union[Vehicle, Source], overrides: Overrides) -> Vehicle:
    if isinstance(vehicle, Vehicle):
        if overrides:
            raise TypeError("overrides apply when loading: pass a vehicle name or file with them")
        return vehicle
    return load_vehicle(vehicle, overrides)


@dataclass(frozen=True)
class Mode:
    """One natural mode of the hull on its suspension (3-DOF ride model: bounce z of the
    sprung-mass CG, up [m]; pitch about +Y, nose down positive [rad]; roll about +X, left side
    up positive [rad])."""

    #: Undamped natural frequency [Hz] (K φ = ω² M φ).
    undamped_hz: float
    #: Damped natural frequency |Im λ|/2π [Hz]; 0 when overdamped.
    damped_hz: float
    #: Damping ratio ζ = −Re λ/|λ| [-].
    damping_ratio: float
    #: ``bounce``, ``pitch`` or ``roll``: the motion with the largest share of kinetic energy.
    dominant: str
    #: Undamped mode shape, mass-normalised (φᵀMφ = 1): ``{"z": m, "pitch": rad, "roll": rad}``.
    shape: dict[str, float]
    #: Share of kinetic energy: ``{"bounce", "pitch", "roll"}`` (sums to 1).
    energy_share: dict[str, float]


def modes(vehicle: Union[Vehicle, Source] = "t72", overrides: Overrides = None) -> list[Mode]:
    """Natural modes of the hull ride model of a vehicle, sorted by undamped frequency (the
    figures of ``tankdyn modes``)."""
    out = []
    for m in _tankdyn.modes(_vehicle(vehicle, overrides)):
        z, p, r = m["shape"]
        b, ep, er = m["energy_share"]
        out.append(
            Mode(
                undamped_hz=m["undamped_hz"],
                damped_hz=m["damped_hz"],
                damping_ratio=m["damping_ratio"],
                dominant=m["dominant"],
                shape={"z": z, "pitch": p, "roll": r},
                energy_share={"bounce": b, "pitch": ep, "roll": er},
            )
        )
    return out


def frf(
    vehicle: Union[Vehicle, Source] = "t72",
    frequency: Optional[ArrayLike] = None,
    *,
    speed: Optional[float] = None,
    tracks: Literal["in-phase", "anti-phase", "left"] = "in-phase",
    overrides: Overrides = None,
) -> pd.DataFrame:
    """Frequency response of the hull ride model to a unit road amplitude (``tankdyn frf``).

    ``frequency`` [Hz] (default 400 log-spaced points from 0.1 to 20 Hz). With ``speed``
    [m/s] the road is travelled (each wheel sees it delayed by its distance behind the front
    wheel); ``tracks`` then says whether the right track sees the same profile, its negative
    (roll) or nothing. Without ``speed`` every wheel moves together.

    Returns a DataFrame indexed by frequency [Hz] with complex columns ``bounce`` [m/m],
    ``pitch`` [rad/m], ``roll`` [rad/m] and ``<point>_az`` [(m/s²)/m] for every hull point
    of the vehicle; ``df.attrs["units"]`` gives each column's unit.
    """
    f = np.geomspace(0.1, 20.0, 400) if frequency is None else np.asarray(frequency, dtype=float)
    r = _tankdyn.frf(
        _vehicle(vehicle, overrides), np.ascontiguousarray(f.ravel()), speed, tracks
    )
    cols = {"bounce": r["bounce"], "pitch": r["pitch"], "roll": r["roll"]}
    units = {"frequency": "Hz", "bounce": "m/m", "pitch": "rad/m", "roll": "rad/m"}
    for name, az in r["points"].items():
        cols[f"{name}.az"] = az
        units[f"{name}.az"] = "m/s^2/m"
    df = pd.DataFrame(cols, index=pd.Index(r["frequency"], name="frequency"))
    df.attrs["units"] = units
    return df
