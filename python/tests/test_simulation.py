"""`tankdyn.Simulation` (the application layer's Simulation) from Python: for one scenario of
each model kind the channels equal the command's timeseries.csv bit for bit; a PID written in
Python closes the gun's loop through set_input/step_to as well as the built-in stabiliser;
snapshot/restore repeats the same values bit for bit; bad input is located; two threads run
two simulations to the results of a serial run; Ctrl-C stops a long step_to."""

from __future__ import annotations

import _thread
import csv
import math
import re
import struct
import threading
from pathlib import Path

import numpy as np
import pytest

import tankdyn as td


def read_csv_exact(path: Path) -> tuple[list[str], list[str], np.ndarray]:
    """Names, units (from the `name [unit]` header) and every value parsed by Python's
    correctly rounded float()."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, units = [], []
    for h in rows[0]:
        m = re.match(r"^(.*\S)\s*\[([^\]]*)\]$", h)
        names.append(m[1] if m else h)
        units.append(m[2] if m else "")
    return names, units, np.array([[float(v) for v in r] for r in rows[1:]])


def assert_equals_the_csv(r: td.Results, path: Path) -> None:
    names, units, data = read_csv_exact(path)
    assert names == ["time", *r], "the same channels in the same order"
    assert len(r) == data.shape[0]
    assert np.array_equal(r.time.view(np.uint64), data[:, 0].view(np.uint64))
    for j, name in enumerate(r, start=1):
        # Bit patterns: equal values, and NaN where the CSV has NaN.
        assert np.array_equal(r[name].view(np.uint64), data[:, j].view(np.uint64)), name
        if units[j]:
            assert r.units[name] == units[j], name


@pytest.mark.parametrize(
    "scenario, overrides",
    [
        ("t72_class_d_20kmh", {"duration": 5}),                  # ride3, hull alone
        ("t72_stab_class_d_on", {"duration": 5}),                # ride3 + armament
        ("t72_mb_class_d_20kmh", {"duration": 0.5}),             # multibody T-72
    ],
)
def test_run_equals_the_cli_timeseries(run_cli, tmp_path, scenario, overrides):
    sets = [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]
    out = tmp_path / "out"
    run_cli("run", scenario, "--out", str(out), *sets)
    sim = td.Simulation(scenario, overrides)
    assert sim.kind == ("multibody" if "_mb_" in scenario else "ride3")
    r = sim.run()
    assert sim.finished and r.time[-1] == pytest.approx(overrides["duration"])
    assert_equals_the_csv(r, out / "timeseries.csv")
    # The results object of every run: numpy channels with units, a DataFrame.
    df = r.to_pandas()
    assert df.attrs["units"]["hull.pitch"] == "rad" and len(df) == len(r)


def bits(values: list[float]) -> bytes:
    return struct.pack(f"{len(values)}d", *values)


@pytest.mark.parametrize(
    "make",
    [
        lambda root: td.Simulation("t72_stab_class_d_on", {"duration": 3}),
        lambda root: td.Simulation.mechanism(root / "examples" / "mbd" / "pendulum.toml"),
    ],
    ids=["ride+armament", "mechanism"],
)
def test_snapshot_restore_is_bit_identical(root, make):
    sim = make(root)
    sim.step_to(1.0)
    snap = sim.snapshot()
    assert snap.time == sim.time
    first = []
    for _ in range(100):
        sim.step()
        first.append(bits(sim.values_list()))
    assert first[0] != first[-1], "the run moved on"
    sim.restore(snap)
    assert sim.time == snap.time
    second = []
    for _ in range(100):
        sim.step()
        second.append(bits(sim.values_list()))
    assert first == second
    # A snapshot of a simulation with other channels (here the hull alone) is refused.
    other = td.Simulation("t72_class_d_20kmh", {"duration": 1, "armament.enabled": False})
    with pytest.raises(td.InputError):
        other.restore(snap)


def test_snapshot_restore_multibody(tmp_path):
    sim = td.Simulation("t72_mb_class_d_20kmh", {"duration": 1.0, "multibody.settle_time": 0.3})
    sim.step_to(0.1)
    snap = sim.snapshot()
    first = [None] * 20
    for k in range(20):
        sim.step()
        first[k] = bits(sim.values_list())
    sim.restore(snap)
    for k in range(20):
        sim.step()
        assert bits(sim.values_list()) == first[k], k


class Pi:
    """One axis of the built-in stabiliser (docs/armament.md, S0.7) written in Python, fed
    only by output channels and acting only through the drive-command input: angle loop
    ω_d = sat(K_a·(ref − ∫gyro) + ref_rate, rate_limit), PI rate loop
    u = sat(K_p·(ω_d − gyro) + I, u_lim), the integral held while the command saturates in the
    direction of the error (anti-windup), forward Euler at the sample interval; the command is
    held over the interval."""

    def __init__(self, gains: dict, u_lim: float) -> None:
        self.ka, self.kp, self.ki = gains["angle_gain"], gains["rate_kp"], gains["rate_ki"]
        self.rate_limit, self.u_lim, self.integral = gains["rate_limit"], u_lim, 0.0

    def command(self, ref: float, ref_rate: float, angle: float, rate: float, dt: float) -> float:
        wd = min(max(self.ka * (ref - angle) + ref_rate, -self.rate_limit), self.rate_limit)
        ew = wd - rate
        raw = self.kp * ew + self.integral
        u = min(max(raw, -self.u_lim), self.u_lim)
        if not ((raw > self.u_lim and ew > 0.0) or (raw < -self.u_lim and ew < 0.0)):
            self.integral += self.ki * ew * dt
        return u


def test_a_python_pid_holds_the_gun_like_the_builtin_stabiliser():
    # The S0.13 run (60 s, class D road, 20 km/h): once with the built-in stabiliser, once
    # with its loops off (armament.control = "external") and the same law, same gains, in
    # Python between the steps at the stabiliser's sample rate (the output rate, 1 kHz).
    name = "t72_stab_class_d_on"
    builtin = td.Simulation(name)
    builtin.run()
    b = builtin.armament_summary()
    assert b.control == "builtin"

    arm = td.load_scenario(name).vehicle.to_dict()["armament"]
    stab, drive = arm["stabiliser"], arm["gun"]["drive"]
    assert not stab["elevation"]["feedforward"]
    # The hydraulic drive's command is the spool fraction, limited to ±1 (docs/armament.md).
    u_el = 1.0 if drive["type"] == "hydraulic" else drive["torque"]["limit"]
    pid_el = Pi(stab["elevation"], u_el)
    pid_az = Pi(stab["azimuth"], arm["turret"]["drive"]["torque_limit"])

    sim = td.Simulation(name, {"armament.control": "external"})
    names = [c.name for c in sim.outputs]
    assert {"gun_valve_command", "turret_motor_command"} <= {c.name for c in sim.inputs}
    i = {n: names.index(n) for n in (
        "reference_elevation", "reference_elevation_rate", "gun_gyro_angle", "gun_gyro",
        "reference_azimuth", "reference_azimuth_rate", "turret_gyro_angle", "turret_gyro")}
    dt = sim.interval
    k = 0
    while True:
        v = sim.values_list()
        sim.set_input("gun_valve_command", pid_el.command(
            v[i["reference_elevation"]], v[i["reference_elevation_rate"]],
            v[i["gun_gyro_angle"]], v[i["gun_gyro"]], dt))
        sim.set_input("turret_motor_command", pid_az.command(
            v[i["reference_azimuth"]], v[i["reference_azimuth_rate"]],
            v[i["turret_gyro_angle"]], v[i["turret_gyro"]], dt))
        if sim.finished:
            break
        k += 1
        sim.step_to(k * dt)
    e = sim.armament_summary()
    assert e.control == "external"
    assert e.gun_elev_error_mrad.samples == b.gun_elev_error_mrad.samples
    rms_b, rms_e = b.gun_elev_error_mrad.rms, e.gun_elev_error_mrad.rms
    print(f"RMS gun elevation error: built-in stabiliser {rms_b:.6f} mrad, "
          f"Python PID {rms_e:.6f} mrad ({100 * (rms_e / rms_b - 1):+.3f} %); azimuth: "
          f"{b.gun_azim_error_mrad.rms:.6f} / {e.gun_azim_error_mrad.rms:.6f} mrad")
    assert abs(rms_e / rms_b - 1.0) < 0.10
    # Without the commands the gun is not held: the comparison above is not of two idle runs.
    idle = td.Simulation(name, {"armament.control": "external"})
    idle.run()
    assert idle.armament_summary().gun_elev_error_mrad.rms > 5 * rms_b


def test_bad_input_is_located(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('name = "bad"\nvehicle = "t72"\nduration = 10.0\nspeed = { kmh = -5.0 }\n')
    with pytest.raises(td.InputError) as e:
        td.Simulation(f)
    assert (e.value.file, e.value.line, e.value.key) == (str(f), 4, "speed.kmh")
    with pytest.raises(td.InputError) as e:
        td.Simulation("t72_class_d_20kmh", {"speed.kmh": -5})
    assert e.value.key == "speed.kmh" and e.value.override == "speed.kmh=-5"
    with pytest.raises(td.InputError) as e:
        td.Simulation(tmp_path / "missing.toml")
    assert e.value.file == str(tmp_path / "missing.toml") and "built-in scenarios" in e.value.rule
    sim = td.Simulation("t72_stab_class_d_on", {"duration": 1})
    # A drive command belongs to an outside controller: refused under the built-in law.
    with pytest.raises(td.InputError, match="external"):
        sim.set_input("gun_valve_command", 0.1)
    with pytest.raises(td.InputError, match="reference_elevation_rate"):
        sim.set_input("no_such_input", 1.0)
    with pytest.raises(td.InputError):
        sim.set_input("reference_elevation_rate", math.nan)
    with pytest.raises(td.InputError):
        sim.value("no_such_channel")


def test_a_gunner_rate_input_raises_the_gun():
    sim = td.Simulation("t72_stab_class_d_on", {"duration": 1})
    snap = sim.snapshot()
    sim.step_to(0.5)
    held = sim.value("gun_elevation")
    sim.restore(snap)
    sim.set_input("reference_elevation_rate", 0.01)
    sim.step_to(0.5)
    raised = sim.value("gun_elevation") - held
    # 10 mrad/s for 0.5 s: about 5 mrad.
    assert abs(raised - 0.005) < 0.002, raised
    assert sim.values()["gun_elevation"] == sim.value("gun_elevation")


def test_two_threads_equal_a_serial_run():
    jobs = [("t72_stab_class_d_on", {"duration": 10}), ("t72_class_d_20kmh", {"duration": 10})]
    serial = [td.Simulation(s, o).run() for s, o in jobs]
    got: list = [None, None]

    def work(k: int) -> None:
        got[k] = td.Simulation(*jobs[k]).run()

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(serial, got):
        assert b is not None, "a thread did not finish"
        assert list(a) == list(b)
        assert np.array_equal(a.time, b.time)
        for name in a:
            assert np.array_equal(a[name].view(np.uint64), b[name].view(np.uint64)), name


def test_progress_and_its_exception_stop_a_run():
    calls = []
    td.Simulation("t72_class_d_20kmh").run(progress=lambda t, d: calls.append((t, d)))
    assert all(0 <= t <= d == 60.0 for t, d in calls)

    def stop(t, d):
        raise KeyboardInterrupt

    sim = td.Simulation("t72_mb_class_d_20kmh", {"duration": 5})
    with pytest.raises(KeyboardInterrupt):
        sim.run(progress=stop)
    assert 0 <= sim.time < 5


def test_ctrl_c_stops_a_long_step_to():
    sim = td.Simulation("t72_mb_class_d_20kmh", {"duration": 20})
    sim.settle()
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.step_to(20)
    finally:
        timer.cancel()
    # Stopped at a completed step, and it can go on from there.
    t = sim.time
    assert 0 < t < 20
    sim.step()
    assert sim.time > t
