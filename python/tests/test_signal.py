"""psd / csd / coherence against scipy.signal.welch / csd / coherence (the reference is
SciPy itself, no file), and the arguments tankdyn refuses."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss

import tankdyn as td

TOL = 1e-12
FS = 250.0


def _signals() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20261217)
    n = 6000
    white = rng.standard_normal(n)
    t = np.arange(3001) / FS
    tone = (
        3.0
        + 0.2 * t
        + 1.5 * np.sin(2 * np.pi * 1.54 * t)
        + 0.3 * np.cos(2 * np.pi * 17.0 * t + 0.4)
        + 0.2 * rng.standard_normal(t.size)
    )
    # A filtered, delayed copy of the noise plus independent noise: coherence between 0 and 1.
    out = ss.lfilter([0, 0, 0, 1.0], [1.0, -0.6], white) + 0.5 * rng.standard_normal(n)
    return {"white": white, "tone": tone, "out": out, "short": rng.standard_normal(100)}


SIG = _signals()

# (id, x, y, fs, kwargs): defaults, every window, detrend none/constant/linear, overlap 0 to
# 75 %, zero padding with even and odd nfft, spectrum scaling, median averaging, a signal
# shorter than the default segment, signals of different lengths (csd zero-pads).
CASES = [
    ("defaults", "white", "out", FS, {}),
    ("defaults_fs1_short", "short", "white", 1.0, {}),
    ("hamming_linear_spectrum", "tone", "white", FS,
     dict(window="hamming", nperseg=512, noverlap=100, detrend="linear", scaling="spectrum")),
    ("blackman_zero_padded_even", "white", "out", FS,
     dict(window="blackman", nperseg=300, nfft=1000)),
    ("boxcar_no_detrend_odd_nfft", "tone", "tone", FS,
     dict(window="boxcar", nperseg=301, noverlap=0, detrend=False)),
    ("hann_linear_overlap75", "white", "out", 1000.0,
     dict(nperseg=1024, noverlap=768, detrend="linear")),
    ("median", "white", "out", FS, dict(nperseg=128, average="median")),
    ("median_even_segments", "out", "white", FS,
     dict(nperseg=1000, noverlap=0, average="median")),
    ("hamming_spectrum_no_detrend", "out", "white", FS,
     dict(window="hamming", nperseg=200, scaling="spectrum", detrend=False)),
    ("odd_nperseg_odd_nfft_padded", "tone", "white", 37.5,
     dict(nperseg=255, nfft=511, noverlap=17)),
]
IDS = [c[0] for c in CASES]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| / max |b| (the error relative to the estimate's scale)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.filterwarnings("ignore:nperseg")
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_psd_equals_scipy_welch(case):
    _, x, _, fs, kw = case
    f, p = td.psd(SIG[x], fs, **kw)
    fr, pr = ss.welch(SIG[x], fs, **kw)
    assert rel(f, fr) <= TOL
    assert rel(p, pr) <= TOL


@pytest.mark.filterwarnings("ignore:nperseg")
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_csd_equals_scipy_csd(case):
    _, x, y, fs, kw = case
    f, p = td.csd(SIG[x], SIG[y], fs, **kw)
    fr, pr = ss.csd(SIG[x], SIG[y], fs, **kw)
    assert p.dtype == np.complex128
    assert rel(f, fr) <= TOL
    assert rel(p, pr) <= TOL


@pytest.mark.filterwarnings("ignore:nperseg")
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_coherence_equals_scipy_coherence(case):
    # coherence takes neither scaling nor average; y is cut to x's length (SciPy's coherence
    # of signals of different lengths is not a defined estimate).
    _, x, y, fs, kw = case
    kw = {k: v for k, v in kw.items() if k not in ("scaling", "average")}
    a, b = SIG[x], SIG[y][: SIG[x].size]
    f, c = td.coherence(a, b, fs, **kw)
    fr, cr = ss.coherence(a, b, fs, **kw)
    assert rel(f, fr) <= TOL
    assert rel(c, cr) <= TOL
    assert np.all((c >= 0) & (c <= 1 + 1e-12))


def test_keyword_and_positional_forms_agree_and_lists_are_accepted():
    x = SIG["white"]
    a = td.psd(x, 100.0, "hann", 256)
    b = td.psd(list(x), fs=100.0, window="hann", nperseg=256)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    # Integers are converted to float64 as SciPy does.
    i = (SIG["white"] * 1000).astype(np.int64)
    assert rel(td.psd(i, nperseg=128)[1], ss.welch(i, nperseg=128)[1]) <= TOL


def test_longer_segment_than_signal_warns_as_scipy():
    with pytest.warns(UserWarning, match="nperseg = 512 is greater than input length"):
        f, p = td.psd(SIG["short"], nperseg=512)
    assert p.size == 51


@pytest.mark.parametrize(
    "kwargs, key",
    [
        (dict(window=("tukey", 0.25)), "window"),
        (dict(window=np.ones(64), nperseg=64), "window"),
        (dict(window="kaiser"), "window"),
        (dict(detrend=lambda s: s), "detrend"),
        (dict(detrend="quadratic"), "detrend"),
        (dict(return_onesided=False), "return_onesided"),
        (dict(scaling="psd2"), "scaling"),
        (dict(average="max"), "average"),
        (dict(nperseg=64, noverlap=64), "noverlap"),
        (dict(nperseg=64, nfft=32), "nfft"),
        (dict(nperseg=0), "nperseg"),
        (dict(nperseg=-4), "nperseg"),
        (dict(noverlap=-1), "noverlap"),
        (dict(fs=0.0), "fs"),
        (dict(axis=1), "axis"),
    ],
)
def test_unsupported_or_invalid_arguments_raise_input_error(kwargs, key):
    with pytest.raises(td.InputError) as e:
        td.psd(SIG["white"], **kwargs)
    assert e.value.key == key
    assert e.value.file is None and e.value.line is None
    assert isinstance(e.value, ValueError)
    assert key in str(e.value)


def test_bad_samples_name_the_signal():
    y = SIG["out"].copy()
    y[17] = np.nan
    with pytest.raises(td.InputError) as e:
        td.csd(SIG["white"], y)
    assert e.value.key == "y" and "17" in e.value.rule
    with pytest.raises(td.InputError) as e:
        td.psd(np.zeros((4, 100)))
    assert e.value.key == "x"
    with pytest.raises(td.InputError) as e:
        td.psd(SIG["white"] + 1j)
    assert e.value.key == "x"
    with pytest.raises(td.InputError) as e:
        td.coherence(SIG["white"], [])
    assert e.value.key == "y"
