"""The typed summary of a run: ``summary.json`` of ``tankdyn run`` (the application layer's
``Summary``, schema version 2) as Python objects.

A :class:`Summary` comes from a results folder (:func:`~tankdyn.read_summary`,
``Results.read(folder).summary``) or from a run made here (``Simulation.run().summary``). A run
made here keeps its samples in memory and fills what ``tankdyn run`` fills without its results
folder's analysis: the scenario and vehicle as run, the channels, sample count and times, the
per-channel :attr:`~Summary.statistics` (computed on first use by the same running statistics,
equal to the command's bit for bit), the ride model's :attr:`~Summary.modes` and the
:attr:`~Summary.armament` section. The sections that need the written time series (``analysis``,
``static``, the multibody ``settle``/``run``/``drive``/``model``) are only in a results
folder's summary; :attr:`Summary.sections` holds whatever sections the summary has.

Units: SI, angles in radians; the armament's errors in mrad (their names say so).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Iterator, Optional

import pandas as pd

__all__ = [
    "Channel",
    "ChannelStats",
    "ErrorStats",
    "ArmamentSummary",
    "ScenarioInfo",
    "VehicleInfo",
    "Summary",
]


@dataclass(frozen=True)
class Channel:
    """An output or input of a simulation (names and units of docs/channels.md,
    docs/armament.md)."""

    name: str
    #: SI unit (``m``, ``rad``, ``rad/s``, ``N*m``; ``-`` or ``""`` for none).
    unit: str
    #: What it is, with its frame and sign.
    description: str


@dataclass(frozen=True)
class ChannelStats:
    """Statistics of one channel over the samples of the run (``statistics`` of
    ``summary.json``), in the channel's unit."""

    unit: str
    #: Root mean square about zero.
    rms: float
    #: Largest absolute value.
    peak: float
    mean: float
    min: float
    max: float


def _number(v: Any) -> float:
    # summary.json writes a non-finite statistic as null
    return math.nan if v is None else float(v)


def _stats(d: Mapping[str, Any]) -> ChannelStats:
    return ChannelStats(
        unit=d.get("unit", ""),
        **{k: _number(d.get(k)) for k in ("rms", "peak", "mean", "min", "max")},
    )


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of one pointing error or disturbance after the armament's settling time
    [mrad]."""

    samples: int
    rms: float
    mean: float
    peak: float
    #: Share of samples with ``|error| <= threshold_mrad`` [-].
    within: float


@dataclass(frozen=True)
class ArmamentSummary:
    """The stabilisation summary of a run with the armament (``armament.summary`` of
    ``summary.json``; docs/armament.md)."""

    #: The stabiliser loops were on.
    stabiliser: bool
    #: ``builtin`` (the built-in two-axis stabiliser) or ``external`` (drive commands set from
    #: outside through ``Simulation.set_input``).
    control: str
    feedforward_elevation: bool
    feedforward_azimuth: bool
    #: Threshold of :attr:`ErrorStats.within` [mrad].
    threshold_mrad: float
    #: Statistics start after this run time [s].
    settle: float
    gun_elev_error_mrad: ErrorStats
    gun_azim_error_mrad: ErrorStats
    muzzle_elev_error_mrad: ErrorStats
    muzzle_azim_error_mrad: ErrorStats
    #: The disturbances: hull pitch in the gun plane and hull yaw [mrad].
    hull_pitch_at_gun_mrad: ErrorStats
    hull_yaw_mrad: ErrorStats
    #: RMS hull pitch at the gun / RMS gun elevation error [-], and yaw / azimuth.
    elevation_ratio: float
    azimuth_ratio: float
    internal_steps: int

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ArmamentSummary":
        kw: dict[str, Any] = {}
        for f in fields(cls):
            v = d.get(f.name)
            if f.name.endswith("_mrad") and f.name != "threshold_mrad":
                v = ErrorStats(
                    samples=int(v["samples"]),
                    **{k: _number(v.get(k)) for k in ("rms", "mean", "peak", "within")},
                )
            elif f.name in ("elevation_ratio", "azimuth_ratio", "threshold_mrad", "settle"):
                v = _number(v)
            kw[f.name] = v
        return cls(**kw)


@dataclass(frozen=True)
class ScenarioInfo:
    """The scenario as run."""

    #: Scenario file (``builtin:NAME.toml`` for a built-in one; the mechanism file).
    file: str
    #: The overrides, as ``PATH=VALUE`` texts.
    overrides: list[str]
    #: The validated scenario after the overrides, as plain values (SI units).
    spec: Any
    #: Course length [m] and the hull's start position on it [m].
    course_length: Optional[float] = None
    start: Optional[float] = None


@dataclass(frozen=True)
class VehicleInfo:
    """The vehicle as run."""

    name: str
    file: str
    #: The 3-DOF ride model the vehicle reduces to (ride runs).
    ride3: Optional[dict[str, Any]] = None
    #: The vehicle file's ``[multibody]`` table as run and the provenance of its values
    #: (multibody runs).
    multibody: Optional[dict[str, Any]] = None
    multibody_provenance: Optional[dict[str, Any]] = None


class _Statistics(Mapping):
    """Channel name → :class:`ChannelStats`, each computed on first use."""

    def __init__(self, names: list[str], compute: Callable[[str], ChannelStats]) -> None:
        self._names = names
        self._compute = compute
        self._done: dict[str, ChannelStats] = {}

    def __getitem__(self, name: str) -> ChannelStats:
        if name not in self._done:
            if name not in self._names:
                raise KeyError(name)
            self._done[name] = self._compute(name)
        return self._done[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"<statistics of {len(self._names)} channels>"


#: Where :func:`~tankdyn.read_summary` keeps the ``model`` section of a schema-2 summary.json,
#: which wrote the key ``model`` twice (the kind, then the multibody section, now ``structure``).
_MODEL_SECTION = "\0model section"

_TOP = {
    "schema_version", "tankdyn_version", "status", "error", "error_kind", "model", "scenario",
    "vehicle", "samples", "simulated_time", "wall_time", "real_time_factor", "channels",
    "statistics",
}


@dataclass
class Summary:
    """The record of one run (``summary.json``)."""

    #: Version of the ``summary.json`` layout.
    schema_version: int
    tankdyn_version: str
    #: ``completed``, ``failed``, ``interrupted`` (or ``running``: a run still going, or one
    #: that was killed).
    status: str
    #: The failure when the run did not complete, and its kind (``input``, ``run``, ``io``,
    #: ``interrupted``).
    error: Optional[str]
    error_kind: Optional[str]
    #: ``ride3``, ``multibody`` or ``mechanism``.
    model: str
    scenario: ScenarioInfo
    vehicle: VehicleInfo
    #: Output samples, simulated time [s] (first to last sample), wall time of the run [s]
    #: and their ratio.
    samples: int
    simulated_time: float
    wall_time: float
    real_time_factor: Optional[float]
    #: The channels in column order.
    channels: list[Channel]
    #: Channel name → :class:`ChannelStats` over the run's samples.
    statistics: Mapping[str, ChannelStats]
    #: The model's own sections as plain values (ride: ``modes``, ``armament``, and in a
    #: results folder ``static``, ``run``, ``analysis``; multibody: ``armament``, and in a
    #: results folder ``structure``, ``drive``, ``settle``, ``run``, ``analysis``, ``notes``).
    sections: dict[str, Any] = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        """The run reached its end."""
        return self.status == "completed"

    @property
    def units(self) -> dict[str, str]:
        """Channel name (and ``time``) → unit."""
        return {"time": "s", **{c.name: c.unit for c in self.channels}}

    @property
    def armament(self) -> Optional[ArmamentSummary]:
        """The stabilisation summary, or ``None`` without an armament."""
        a = self.sections.get("armament")
        if not a or not a.get("summary"):
            return None
        return ArmamentSummary.from_dict(a["summary"])

    @property
    def modes(self) -> Optional[list["Mode"]]:
        """The ride model's natural modes (:class:`~tankdyn.Mode`), sorted by undamped
        frequency; ``None`` for a model without them."""
        from .model import Mode

        m = self.sections.get("modes")
        return None if m is None else [Mode(**x) for x in m]

    def statistics_frame(self) -> pd.DataFrame:
        """:attr:`statistics` as a DataFrame: one row per channel (in column order),
        columns ``unit``, ``rms``, ``peak``, ``mean``, ``min``, ``max``;
        ``df.attrs["units"]`` maps each channel to its unit."""
        names = [c.name for c in self.channels] or list(self.statistics)
        rows = [self.statistics[n] for n in names]
        df = pd.DataFrame(
            {k: [getattr(r, k) for r in rows] for k in ("unit", "rms", "peak", "mean", "min", "max")},
            index=pd.Index(names, name="channel"),
        )
        df.attrs["units"] = {n: r.unit for n, r in zip(names, rows)}
        return df

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], statistics: Optional[Mapping[str, ChannelStats]] = None
    ) -> "Summary":
        """From ``summary.json``'s values (``statistics`` given: used instead of the dict's)."""
        model = d.get("model", "")
        sections = {k: v for k, v in d.items() if k not in _TOP and k != _MODEL_SECTION}
        # Schema 2 wrote the multibody section as a second key ``model``; it is
        # ``structure`` since schema 3.
        if _MODEL_SECTION in d:
            sections["structure"] = d[_MODEL_SECTION]
        elif isinstance(model, dict):
            # read by json.load alone: the section overwrote the kind
            sections["structure"] = model
            model = "multibody" if (d.get("vehicle") or {}).get("multibody") else ""
        sc = d.get("scenario") or {}
        ve = d.get("vehicle") or {}
        if statistics is None:
            statistics = {k: _stats(v) for k, v in (d.get("statistics") or {}).items()}
        return cls(
            schema_version=int(d.get("schema_version", 0)),
            tankdyn_version=d.get("tankdyn_version", ""),
            status=d.get("status", ""),
            error=d.get("error"),
            error_kind=d.get("error_kind"),
            model=model,
            scenario=ScenarioInfo(
                file=sc.get("file", ""),
                overrides=list(sc.get("overrides") or []),
                spec=sc.get("spec"),
                course_length=sc.get("course_length"),
                start=sc.get("start"),
            ),
            vehicle=VehicleInfo(
                name=ve.get("name", ""),
                file=ve.get("file", ""),
                ride3=ve.get("ride3"),
                multibody=ve.get("multibody"),
                multibody_provenance=ve.get("multibody_provenance"),
            ),
            samples=int(d.get("samples", 0)),
            simulated_time=_number(d.get("simulated_time")),
            wall_time=_number(d.get("wall_time")),
            real_time_factor=d.get("real_time_factor"),
            channels=[
                Channel(c["name"], c.get("unit", ""), c.get("description", ""))
                for c in d.get("channels") or []
            ],
            statistics=statistics,
            sections=sections,
        )
