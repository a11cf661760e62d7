"""A results folder of `tankdyn run` read back from Python: every value exact, units from
summary.json, and the ride-comfort figures equal to the run's own analysis."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest

import tankdyn as td


@pytest.fixture(scope="module")
def folder(run_cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("results") / "half_round"
    run_cli("run", "t72_half_round", "--out", str(out))
    return out


def test_read_results_is_exact_and_carries_units(folder):
    df = td.read_results(folder)
    with open(folder / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    # The header carries each unit: `hull_z [m]`; the columns are the channel names.
    assert header[0] == "time [s]" and header[1].endswith("]")
    names = [re.sub(r"\s*\[[^\]]*\]$", "", h) for h in header[1:]]
    assert df.index.name == "time" and list(df.columns) == names
    assert np.array_equal(df.index.to_numpy(), data[:, 0])
    assert np.array_equal(df.to_numpy(), data[:, 1:])
    summary = json.loads((folder / "summary.json").read_text())
    units = df.attrs["units"]
    assert units["time"] == "s"
    for c in summary["channels"]:
        assert units[c["name"]] == c["unit"]
    assert units["hull.z_acc"] == "m/s^2" and units["hull.pitch"] == "rad"
    assert df.attrs["descriptions"]["hull.z"].startswith("sprung-mass CG")
    assert td.read_summary(folder).status == "completed"


def test_ride_comfort_equals_the_runs_analysis(folder):
    df = td.read_results(folder)
    summary = td.read_summary(folder)
    fs = 1.0 / (df.index[1] - df.index[0])
    for channel, analysis in summary.sections["analysis"].items():
        r = td.ride_comfort(df[channel].to_numpy(), summary.scenario.spec["output_rate"])
        expected = analysis["comfort"]
        assert abs(fs / r.fs - 1) < 1e-9
        for k, v in expected.items():
            assert getattr(r, k) == v, (channel, k)
    # The half-round is the shock case: the figure is there and not trivially zero.
    assert r.shock_peak_g is not None and r.shock_peak_g > 0.1
    aw = td.weighted(df["hull.z_acc"].to_numpy(), r.fs, "Wk")
    assert np.sqrt(np.mean(aw**2)) == pytest.approx(
        summary.sections["analysis"]["hull.z_acc"]["comfort"]["weighted_rms_wk"], rel=1e-12)


def test_not_a_results_folder(tmp_path):
    with pytest.raises(td.InputError) as e:
        td.read_results(tmp_path)
    assert e.value.file == str(tmp_path / "timeseries.csv")


def test_results_arrays_and_dataframe_agree(folder):
    r = td.Results.read(folder)
    df = r.to_pandas()
    assert len(r) == len(df) == r.summary.samples
    assert list(r) == list(df.columns)
    assert np.array_equal(r["time"], df.index.to_numpy())
    assert np.array_equal(r["hull.pitch"], df["hull.pitch"].to_numpy())
    assert r.units["hull.pitch"] == df.attrs["units"]["hull.pitch"] == "rad"
