"""The typed summary of a run: `Simulation.run().summary` against the `summary.json` that
`tankdyn run` writes for the same scenario (statistics, armament and modes bit for bit; the
scenario and vehicle as run), a results folder's summary read back typed, and a failed run's
summary on its partial results."""

from __future__ import annotations

import json
import math

import pytest

import tankdyn as td


def same(a, b) -> bool:
    """Equal, with summary.json's null for a non-finite number."""
    if b is None:
        return a is None or (isinstance(a, float) and not math.isfinite(a))
    return a == b


@pytest.mark.parametrize(
    "scenario, overrides",
    [
        ("t72_stab_class_d_on", {"duration": 5}),        # ride3 + armament
        ("t72_mb_class_d_20kmh", {"duration": 0.5}),     # multibody T-72
    ],
)
def test_run_summary_equals_the_commands(run_cli, tmp_path, scenario, overrides):
    sets = [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]
    run_cli("run", scenario, "--out", str(tmp_path / "out"), "--quiet", *sets)
    want = json.loads((tmp_path / "out" / "summary.json").read_text())
    r = td.Simulation(scenario, overrides).run()
    s = r.summary
    assert isinstance(s, td.Summary) and s.completed and s.error is None
    # (a multibody summary.json writes `model` twice, the kind and the section: json.loads
    # keeps the section; read_summary both)
    assert s.model == td.read_summary(tmp_path / "out").model == (
        "multibody" if "_mb_" in scenario else "ride3")
    assert (s.schema_version, s.tankdyn_version) == (
        want["schema_version"], want["tankdyn_version"])
    assert s.samples == want["samples"] == len(r)
    assert s.simulated_time == pytest.approx(want["simulated_time"], rel=1e-12)
    assert s.wall_time > 0 and s.real_time_factor == pytest.approx(s.simulated_time / s.wall_time)
    # The scenario and the vehicle as run.
    assert s.scenario.file == want["scenario"]["file"]
    assert s.scenario.overrides == want["scenario"]["overrides"] == [f"{k}={v}" for k, v in overrides.items()]
    assert s.scenario.spec == want["scenario"]["spec"]
    assert s.scenario.course_length == want["scenario"]["course_length"]
    assert s.scenario.start == want["scenario"]["start"]
    for k in ("name", "file", "ride3", "multibody", "multibody_provenance"):
        assert getattr(s.vehicle, k) == want["vehicle"].get(k), k
    assert [vars(c) for c in s.channels] == want["channels"]
    # Every channel's statistics, bit for bit (the same running statistics, same order).
    assert list(s.statistics) == list(want["statistics"]) or set(s.statistics) == set(want["statistics"])
    for name, w in want["statistics"].items():
        got = s.statistics[name]
        assert got.unit == w["unit"], name
        for k in ("rms", "peak", "mean", "min", "max"):
            assert same(getattr(got, k), w[k]), (name, k, getattr(got, k), w[k])
    df = s.statistics_frame()
    assert df.loc["hull.pitch", "unit"] == "rad" and df.attrs["units"]["hull.pitch"] == "rad"
    assert df.loc["hull.pitch", "rms"] == want["statistics"]["hull.pitch"]["rms"]
    # The sections a run in memory computes: the armament's (ride and multibody), the modes.
    if want.get("armament"):
        assert s.sections["armament"] == want["armament"]
        a = s.armament
        assert a == td.ArmamentSummary.from_dict(want["armament"]["summary"])
        assert a.gun_elev_error_mrad.rms == want["armament"]["summary"]["gun_elev_error_mrad"]["rms"]
        assert a.control == "builtin" and a.elevation_ratio > 1  # the stabiliser holds the gun
    if s.model == "ride3":
        assert s.sections["modes"] == want["modes"]
        assert [m.dominant for m in s.modes] == ["pitch", "bounce", "roll"]
    else:
        assert s.modes is None


def test_a_stepped_simulation_summarises_what_run_returned():
    sim = td.Simulation("t72_stab_class_d_on", {"duration": 2})
    sim.step_to(1.0)
    r = sim.run()
    assert r.summary.samples == len(r) == 1001
    assert r.summary.simulated_time == pytest.approx(1.0)
    x = r["hull.z"]
    st = r.summary.statistics["hull.z"]
    assert st.max == x.max() and st.min == x.min()
    assert st.rms == pytest.approx(float((x**2).mean()) ** 0.5, rel=1e-12)
    # armament_summary(): the same typed object, over the whole run so far.
    assert sim.armament_summary() == r.summary.armament


def test_results_folder_summary_is_typed(run_cli, tmp_path):
    out = tmp_path / "out"
    run_cli("run", "t72_class_d_20kmh", "--out", str(out), "--quiet", "--set", "duration=3")
    want = json.loads((out / "summary.json").read_text())
    s = td.read_summary(out)
    assert s.status == "completed"
    assert s.armament == td.ArmamentSummary.from_dict(want["armament"]["summary"])
    assert s.statistics["hull.z"] == td.ChannelStats(**want["statistics"]["hull.z"])
    assert set(s.sections) >= {"static", "modes", "run", "analysis"}
    assert s.sections["analysis"] == want["analysis"]
    r = td.Results.read(out)
    assert r.summary == s and r.units["hull.z_acc"] == s.units["hull.z_acc"] == "m/s^2"
    (out / "summary.json").write_text("{ not json")
    with pytest.raises(td.InputError) as e:
        td.read_summary(out)
    assert e.value.file == str(out / "summary.json") and e.value.line == 1


def test_multibody_summary_keeps_its_kind_and_its_model_section(run_cli, tmp_path):
    out = tmp_path / "out"
    run_cli("run", "t72_mb_class_d_20kmh", "--out", str(out), "--quiet", "--set", "duration=0.2")
    s = td.read_summary(out)
    assert s.model == "multibody" and s.schema_version == 3
    assert s.sections["structure"]["dof"] == 1217 and s.sections["structure"]["bodies"] > 200
    # each key once in the file (schema 2 wrote `model` twice)
    pairs = json.loads((out / "summary.json").read_text(), object_pairs_hook=lambda p: p)
    assert [k for k, _ in pairs].count("model") == 1
    assert s.sections["settle"]["time"] > 0
