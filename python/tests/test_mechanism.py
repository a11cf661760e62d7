"""Mechanism files on the multibody engine from Python: the same samples as `tankdyn mbd run`,
a located input error, and a diverging run raising SimulationError with its partial results."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest

import tankdyn as td

DIVERGING = """
# A torque ramp that grows without bound: the pendulum spins up until Newton fails.
[[force]]
type = "torque"
name = "motor"
body = "bob"
direction = [0.0, 1.0, 0.0]
magnitude = { linear = { offset = 0.0, slope = 1e9 } }
"""


def test_pendulum_equals_the_cli(root, run_cli, tmp_path):
    model = root / "examples" / "mbd" / "pendulum.toml"
    run_cli("mbd", "run", str(model), "--out", str(tmp_path / "out"))
    with open(tmp_path / "out" / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    r = td.run_mechanism(model)
    # The CSV header carries the unit: `bob.x [m]`.
    assert [f"{n} [{r.units[n]}]" if r.units[n] else n for n in r] == rows[0][1:]
    data = np.array([[float(v) for v in row] for row in rows[1:]])
    assert np.array_equal(r.time, data[:, 0])
    for j, name in enumerate(r, start=1):
        assert np.array_equal(r[name], data[:, j]), name
    assert r.units["bob.theta"] == "rad" and r.units["bob.az"] == "m/s^2"
    calls = []
    td.run_mechanism(model, progress=lambda t, t_end: calls.append((t, t_end)))
    assert all(0 <= t <= t_end == 5.0 for t, t_end in calls)


def test_diverging_mechanism_raises_with_partial_results(root, tmp_path):
    f = tmp_path / "diverging.toml"
    f.write_text((root / "examples" / "mbd" / "pendulum.toml").read_text() + DIVERGING)
    with pytest.raises(td.SimulationError) as e:
        td.run_mechanism(f)
    err = e.value
    assert 0 < err.time < 5.0
    assert err.element and err.quantity
    assert isinstance(err.results, td.Results) and len(err.results) >= 1
    assert err.results.time[-1] <= err.time
    assert str(f) in str(err)
    # The partial results carry the failed run's typed summary.
    s = err.results.summary
    assert s.status == "failed" and s.error_kind == "run" and s.error and s.error in str(err)
    assert s.model == "mechanism" and s.scenario.file == str(f)
    assert s.samples == len(err.results)
    assert s.statistics["bob.x"].max == err.results["bob.x"].max()


def test_bad_mechanism_file_is_located(root, tmp_path):
    f = tmp_path / "bad.toml"
    text = (root / "examples" / "mbd" / "pendulum.toml").read_text()
    # The bob's mass, written with its provenance: `mass = { value = 2.0, status = ... }`.
    bad = text.replace("mass = { value = 2.0,", "mass = { value = -2.0,")
    assert bad != text
    f.write_text(bad)
    with pytest.raises(td.InputError) as e:
        td.run_mechanism(f)
    assert e.value.file == str(f)
    assert "mass" in e.value.key
    assert e.value.line == next(i for i, l in enumerate(text.splitlines(), 1)
                                if l.startswith("mass = { value = 2.0,"))
