"""Signal analysis: Welch spectra with SciPy's signatures and conventions, ISO 2631-1 ride
comfort.

:func:`psd`, :func:`csd` and :func:`coherence` take the arguments of ``scipy.signal.welch``,
``csd`` and ``coherence`` and return the same arrays (equal within 1e-12 relative, checked by
``python/tests/test_signal.py``). What ``tankdyn-signal`` does not implement is refused with
an :class:`~tankdyn.errors.InputError` (a ``ValueError``) naming the argument: windows other
than ``hann``, ``hamming``, ``blackman`` and ``boxcar`` (no tuples or arrays), callable
``detrend``, ``return_onesided=False``, and N-dimensional input (one 1-D signal per call).
Input is computed in float64 (SciPy keeps float32 as float32).
"""

from __future__ import annotations

import operator
import warnings
from dataclasses import dataclass
from typing import Any, Literal, Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _tankdyn
from .errors import InputError, Problem

__all__ = ["psd", "csd", "coherence", "ride_comfort", "weighted", "ComfortReport"]

Detrend = Union[Literal["constant", "linear"], Literal[False]]


def _bad(key: str, rule: str) -> InputError:
    p = Problem(None, None, key, rule)
    return InputError(str(p), [p])


def _signal(name: str, x: ArrayLike, axis: int) -> NDArray[np.float64]:
    a = np.asarray(x)
    if np.iscomplexobj(a):
        raise _bad(name, "must be real: complex signals (two-sided spectra) are not supported")
    if a.ndim != 1:
        raise _bad(
            name,
            f"must be one-dimensional (got shape {a.shape}); call once per signal, "
            "N-dimensional input with axis= is not supported",
        )
    if axis not in (-1, 0):
        raise _bad("axis", f"must be -1 or 0 for a one-dimensional signal (got {axis})")
    try:
        return np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _bad(name, f"must be an array of numbers ({e})") from None


def _count(name: str, v: Any) -> Optional[int]:
    if v is None:
        return None
    if isinstance(v, (float, np.floating)) and float(v).is_integer():
        return int(v)
    try:
        return operator.index(v)
    except TypeError:
        raise _bad(name, f"must be an integer (got {v!r})") from None


def _common(
    n: int,
    window: Any,
    nperseg: Any,
    noverlap: Any,
    nfft: Any,
    detrend: Any,
) -> tuple[str, Optional[int], Optional[int], Optional[int], str]:
    if not isinstance(window, str):
        raise _bad(
            "window",
            "must be a window name ('hann', 'hamming', 'blackman', 'boxcar'); "
            f"tuples and arrays are not supported (got {type(window).__name__})",
        )
    if detrend is False:
        d = "none"
    elif isinstance(detrend, str):
        d = detrend
    else:
        raise _bad(
            "detrend",
            f"must be 'constant', 'linear' or False (got {detrend!r}); a callable is not supported",
        )
    seg = _count("nperseg", nperseg)
    # SciPy: a string window without nperseg uses 256 samples; longer than the signal, the
    # signal's length, with a warning.
    effective = 256 if seg is None else seg
    if 0 < n < effective:
        warnings.warn(
            f"nperseg = {effective:d} is greater than input length  = {n:d}, "
            f"using nperseg = {n:d}",
            UserWarning,
            stacklevel=3,
        )
    return window, seg, _count("noverlap", noverlap), _count("nfft", nfft), d


def _onesided(return_onesided: bool) -> None:
    if not return_onesided:
        raise _bad("return_onesided", "must be True: two-sided spectra are not supported")


def psd(
    x: ArrayLike,
    fs: float = 1.0,
    window: str = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Detrend = "constant",
    return_onesided: bool = True,
    scaling: Literal["density", "spectrum"] = "density",
    axis: int = -1,
    average: Literal["mean", "median"] = "mean",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Welch power spectral density, as ``scipy.signal.welch``.

    Segments of ``nperseg`` samples (default 256, at most the signal's length) start every
    ``nperseg - noverlap`` samples (default overlap ``nperseg // 2``); each is detrended,
    windowed (periodic window), zero-padded to ``nfft`` and transformed. One-sided: every bin
    but DC (and Nyquist for even ``nfft``) is doubled.

    Returns ``(f, Pxx)``: frequencies [Hz] ``k * fs / nfft`` and the estimate, in unit²/Hz
    (``scaling="density"``) or unit² (``"spectrum"``: a sinusoid of amplitude A on a bin gives
    A²/2). ``average="median"`` takes the median of the segments divided by SciPy's bias.
    """
    a = _signal("x", x, axis)
    _onesided(return_onesided)
    w, seg, ov, nf, d = _common(a.size, window, nperseg, noverlap, nfft, detrend)
    return _tankdyn.welch(a, float(fs), w, seg, ov, nf, d, scaling, average)


def csd(
    x: ArrayLike,
    y: ArrayLike,
    fs: float = 1.0,
    window: str = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Detrend = "constant",
    return_onesided: bool = True,
    scaling: Literal["density", "spectrum"] = "density",
    axis: int = -1,
    average: Literal["mean", "median"] = "mean",
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Cross-spectral density ``Pxy``, as ``scipy.signal.csd``: the segment average of
    ``conj(X) * Y`` with :func:`psd`'s segmentation and scaling; the shorter signal is
    zero-padded to the longer one. Returns ``(f [Hz], Pxy)`` (complex, unit_x·unit_y/Hz or
    unit_x·unit_y)."""
    a = _signal("x", x, axis)
    b = _signal("y", y, axis)
    _onesided(return_onesided)
    w, seg, ov, nf, d = _common(max(a.size, b.size), window, nperseg, noverlap, nfft, detrend)
    return _tankdyn.csd(a, b, float(fs), w, seg, ov, nf, d, scaling, average)


def coherence(
    x: ArrayLike,
    y: ArrayLike,
    fs: float = 1.0,
    window: str = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Detrend = "constant",
    axis: int = -1,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Magnitude-squared coherence ``|Pxy|² / (Pxx·Pyy)``, as ``scipy.signal.coherence``.
    Returns ``(f [Hz], Cxy [-])``, 0 ≤ Cxy ≤ 1."""
    a = _signal("x", x, axis)
    b = _signal("y", y, axis)
    w, seg, ov, nf, d = _common(max(a.size, b.size), window, nperseg, noverlap, nfft, detrend)
    return _tankdyn.coherence(a, b, float(fs), w, seg, ov, nf, d)


@dataclass(frozen=True)
class ComfortReport:
    """Ride-comfort figures of one vertical acceleration history (ISO 2631-1, absorbed
    power, shock). A figure whose filter cannot be built at the sample rate is ``None`` and
    the reason is in ``notes``."""

    #: Sample rate [Hz] and duration [s] of the analysed signal.
    fs: float
    duration: float
    #: Unweighted RMS [m/s²] and peak |a| [m/s²].
    rms: float
    peak: float
    #: Wk-weighted RMS a_w [m/s²] (ISO 2631-1 §6.1; needs fs > 25 Hz).
    weighted_rms_wk: Optional[float]
    #: Vibration dose value, Wk [m/s^1.75] (§6.3.2).
    vdv_wk: Optional[float]
    #: Crest factor of the Wk-weighted signal [-] (the basic method holds up to 9).
    crest_factor_wk: Optional[float]
    #: True if the 100 Hz band limit of Wk was left out (fs < 250 Hz).
    wk_band_limit_omitted: bool
    #: Absorbed power [W] and whether it exceeds the 6 W limit.
    absorbed_power_w: Optional[float]
    absorbed_power_exceeds_limit: Optional[bool]
    #: Peak after the 30 Hz 4-pole low pass [g] and whether it exceeds 2.5 g.
    shock_peak_g: Optional[float]
    shock_exceeds_limit: Optional[bool]
    #: Why a figure is missing.
    notes: list[str]


def ride_comfort(az: ArrayLike, fs: float) -> ComfortReport:
    """Ride-comfort figures of a vertical acceleration ``az`` [m/s², without gravity] sampled
    at ``fs`` [Hz]: Wk-weighted RMS, VDV, crest factor (ISO 2631-1:1997), absorbed power
    (6 W limit) and the 2.5 g shock criterion."""
    return ComfortReport(**_tankdyn.ride_comfort(_signal("az", az, -1), float(fs)))


def weighted(
    a: ArrayLike, fs: float, weighting: Literal["Wk", "Wd", "Wf"] = "Wk"
) -> NDArray[np.float64]:
    """The ISO 2631-1 frequency-weighted acceleration a_w(t) [m/s²] of ``a`` [m/s²] sampled
    at ``fs`` [Hz]: ``Wk`` vertical, ``Wd`` horizontal, ``Wf`` motion sickness; causal
    filtering from rest, as a measuring instrument does (bilinear transform with prewarped
    corners)."""
    return _tankdyn.weighted(_signal("a", a, -1), float(fs), weighting)
