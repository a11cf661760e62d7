"""The FMI 2.0 co-simulation FMU of `tankdyn fmu` (crates/tankdyn-fmu, docs/fmu.md), checked
by fmpy, an independent FMI master: its modelDescription.xml passes fmpy's validation (the
FMI 2.0 schema, the variables, the model structure); `fmpy.simulate_fmu` runs it for 10 s
and its outputs at every communication point (step = the model's 1 ms output interval) equal
`tankdyn run`'s timeseries.csv of the same scenario bit for bit; getting the state at 5 s,
running to 10 s, setting the state back and running again repeats the outputs bit for bit;
a bad call is refused with fmi2Error and a message through the logger, never a crash. The
multibody T-72 (0.2 s) equals its run bit for bit too. Under `armament.control = "external"`
a PID in fmpy's master loop, the built-in stabiliser's law and gains, holds the gun like the
built-in stabiliser."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

# fmpy is installed by .ci/run: no skip when it is missing.
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
import tankdyn as td
# The one exact reader of timeseries.csv (Python's correctly rounded float()), and the
# built-in stabiliser's law written in Python (one axis).
from test_simulation import Pi, read_csv_exact as read_csv

SCENARIO = "t72_stab_class_d_on"  # the ride model with the armament and its stabiliser
DURATION = 10.0
STEP = 1e-3  # the scenario's output interval (output_rate = 1000 Hz)


@pytest.fixture(scope="module")
def exported(run_cli, tmp_path_factory):
    """The FMU of the scenario and the command's own run of it (same overrides)."""
    d = tmp_path_factory.mktemp("fmu")
    fmu = d / "stab.fmu"
    r = run_cli("fmu", SCENARIO, "--out", str(fmu), "--set", f"duration={DURATION}")
    assert "2 inputs" in r.stdout, r.stdout
    run_cli("run", SCENARIO, "--out", str(d / "run"), "--set", f"duration={DURATION}", "--quiet")
    return fmu, d / "run" / "timeseries.csv"


def outputs(md):
    return [v for v in md.modelVariables if v.causality == "output"]


def test_validate_fmu_reports_no_problem(exported):
    fmu, csv_path = exported
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "2.0"
    cs = md.coSimulation
    assert cs.modelIdentifier == "tankdyn"
    assert cs.canGetAndSetFMUstate and cs.canHandleVariableCommunicationStepSize
    assert float(md.defaultExperiment.stopTime) == DURATION
    assert float(md.defaultExperiment.stepSize) == STEP
    # Every output channel of the run, in order, with its unit; the two gunner's rates in.
    names, units, _ = read_csv(csv_path)
    outs = outputs(md)
    assert [v.name for v in outs] == names[1:]
    for v, u in zip(outs, units[1:]):
        assert (v.unit or "") == u, v.name
        assert v.description, v.name
    ins = [v for v in md.modelVariables if v.causality == "input"]
    assert [(v.name, v.unit) for v in ins] == [
        ("input.reference_elevation_rate", "rad/s"),
        ("input.reference_azimuth_rate", "rad/s"),
    ]
    assert len(md.outputs) == len(outs)  # ModelStructure/Outputs lists every output


def test_simulate_fmu_equals_tankdyn_run_bit_for_bit(exported):
    fmu, csv_path = exported
    names, _, data = read_csv(csv_path)
    res = simulate_fmu(
        str(fmu), stop_time=DURATION, step_size=STEP, output_interval=STEP, output=names[1:]
    )
    assert len(res) == data.shape[0] == round(DURATION / STEP) + 1
    # Communication points: fmpy's own k * 1 ms against the run's sample times.
    assert np.allclose(res["time"], data[:, 0], rtol=0, atol=1e-12)
    for j, name in enumerate(names[1:], start=1):
        a = np.ascontiguousarray(res[name], dtype=np.float64)
        assert np.array_equal(a.view(np.uint64), data[:, j].view(np.uint64)), name
    # Not a trivial signal: the gun moves and the stabiliser holds it.
    gun = res["gun_elev_error_mrad"][2000:]
    assert np.std(gun) > 0 and np.sqrt(np.mean(gun**2)) < np.sqrt(
        np.mean(res["hull_pitch_at_gun_mrad"][2000:] ** 2)
    )


class Master:
    """A minimal fmpy co-simulation master on the FMU's C functions."""

    def __init__(self, fmu: Path, tmp: Path):
        self.md = read_model_description(str(fmu))
        self.dir = tmp / "unzipped"
        shutil.unpack_archive(str(fmu), str(self.dir), "zip")
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(self.dir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="tank",
        )
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.out = [v.valueReference for v in outputs(self.md)]
        self.t = 0.0

    def start(self):
        s = self.slave
        s.instantiate()
        s.setupExperiment(startTime=0.0, stopTime=DURATION)
        s.enterInitializationMode()
        s.exitInitializationMode()

    def run_to(self, t_end: float, h: float = STEP) -> np.ndarray:
        rows = []
        k0 = round(self.t / STEP)
        k_end = round(t_end / STEP)
        n = round(h / STEP)
        for k in range(k0, k_end, n):
            self.slave.doStep(k * STEP, n * STEP)
            self.t = (k + n) * STEP
            rows.append(self.slave.getReal(self.out))
        return np.array(rows)


def test_state_at_5s_set_back_repeats_the_outputs(exported, tmp_path):
    fmu, csv_path = exported
    m = Master(fmu, tmp_path)
    m.start()
    # Variable communication steps on the way: 7 ms, then 1 ms.
    m.run_to(4.998, h=7 * STEP)
    m.run_to(5.0)
    at5 = np.array(m.slave.getReal(m.out))
    state = m.slave.getFMUstate()
    rate = m.vr["input.reference_elevation_rate"]
    m.slave.setReal([rate], [0.02])  # the gunner elevates at 20 mrad/s from 5 s
    first = m.run_to(DURATION)
    m.slave.setFMUstate(state)
    m.t = 5.0
    assert np.array_equal(np.array(m.slave.getReal(m.out)), at5)
    assert m.slave.getReal([rate]) == [0.0]  # the input held at 5 s comes back too
    m.slave.setReal([rate], [0.02])
    second = m.run_to(DURATION)
    m.slave.freeFMUstate(state)
    assert first.shape == (5000, len(m.out))
    assert np.array_equal(first.view(np.uint64), second.view(np.uint64))
    # The input acted: the reference elevation rose 0.02 rad/s x 5 s = 0.1 rad.
    ref = [v.name for v in outputs(m.md)].index("reference_elevation")
    assert first[-1, ref] - at5[ref] == pytest.approx(0.1, rel=1e-9)
    # Variable steps did not change the run: the outputs at 5 s are the run's.
    names, _, data = read_csv(csv_path)
    assert np.array_equal(at5.view(np.uint64), data[5000, 1:].view(np.uint64))
    m.slave.terminate()
    m.slave.freeInstance()


def test_bad_calls_are_fmi2Error_with_a_logged_reason(exported, tmp_path, capsys):
    fmu, _ = exported
    m = Master(fmu, tmp_path)
    m.start()
    with pytest.raises(FMICallException):
        m.slave.doStep(0.0, 1.5e-3)  # not a whole number of 1 ms
    assert "not a positive whole number of the model's output interval" in capsys.readouterr().out
    with pytest.raises(FMICallException):
        m.slave.doStep(0.5, 1e-3)  # not the FMU's time
    assert "is not the FMU's time" in capsys.readouterr().out
    with pytest.raises(FMICallException):
        m.slave.setReal([m.out[0]], [1.0])  # an output
    assert "is an output" in capsys.readouterr().out
    with pytest.raises(FMICallException):
        m.slave.doStep(0.0, DURATION + 1.0)  # past the scenario's end
    assert "past the scenario's end" in capsys.readouterr().out
    # Refusals left the instance usable: a good step still runs.
    m.slave.doStep(0.0, STEP)
    m.slave.terminate()
    m.slave.freeInstance()

    # A modelDescription.xml of other resources: refused at instantiation.
    bad = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=str(m.dir),
        modelIdentifier="tankdyn",
        instanceName="bad",
    )
    with pytest.raises(Exception, match="instantiate"):
        bad.instantiate()
    assert "is not this FMU's" in capsys.readouterr().out


def test_multibody_fmu_equals_tankdyn_run_bit_for_bit(run_cli, tmp_path):
    """The multibody T-72 of seed 001 with its armament: the FMU settles it in
    fmi2ExitInitializationMode, then every column of the run's timeseries.csv is the FMU's
    output bit for bit (the FMU also has the 196 pin tensions, which the CSV leaves out)."""
    scenario, duration = "t72_mb_stab_class_d_on", 0.2
    fmu = tmp_path / "mb.fmu"
    run_cli("fmu", scenario, "--out", str(fmu), "--set", f"duration={duration}")
    run_cli("run", scenario, "--out", str(tmp_path / "run"), "--set", f"duration={duration}",
            "--quiet")
    assert validate_fmu(str(fmu)) == []
    names, _, data = read_csv(tmp_path / "run" / "timeseries.csv")
    outs = [v.name for v in outputs(read_model_description(str(fmu)))]
    assert set(names[1:]) <= set(outs) and len(outs) == len(names) - 1 + 196
    res = simulate_fmu(
        str(fmu), stop_time=duration, step_size=STEP, output_interval=STEP, output=names[1:]
    )
    assert len(res) == data.shape[0] == round(duration / STEP) + 1
    for j, name in enumerate(names[1:], start=1):
        a = np.ascontiguousarray(res[name], dtype=np.float64)
        assert np.array_equal(a.view(np.uint64), data[:, j].view(np.uint64)), name


def test_a_parameter_set_by_the_master_equals_the_run_with_that_override(run_cli, tmp_path):
    """`tankdyn fmu --param PATH`: a fixed parameter with the files' value as start; set by
    the master before initialization, the FMU runs the scenario with `--set PATH=value`: its
    outputs equal `tankdyn run --set PATH=value` bit for bit (and at the start value, the
    plain run's)."""
    path, duration = "vehicle.armament.sensors.gun_gyro.bandwidth", 1.0
    fmu = tmp_path / "kp.fmu"
    r = run_cli("fmu", SCENARIO, "--out", str(fmu), "--set", f"duration={duration}",
                "--param", path)
    assert "1 parameters" in r.stdout, r.stdout
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    (p,) = [v for v in md.modelVariables if v.variability == "fixed"]
    assert (p.name, p.causality, float(p.start)) == (path, "parameter", 40.0)
    for kp in (None, 30.0):
        sets = ["--set", f"duration={duration}"] + ([] if kp is None else ["--set", f"{path}={kp}"])
        out = tmp_path / f"run_{kp}"
        run_cli("run", SCENARIO, "--out", str(out), *sets, "--quiet")
        names, _, data = read_csv(out / "timeseries.csv")
        res = simulate_fmu(
            str(fmu), stop_time=duration, step_size=STEP, output_interval=STEP,
            output=names[1:], start_values={} if kp is None else {path: kp},
        )
        assert len(res) == data.shape[0]
        for j, name in enumerate(names[1:], start=1):
            a = np.ascontiguousarray(res[name], dtype=np.float64)
            assert np.array_equal(a.view(np.uint64), data[:, j].view(np.uint64)), (kp, name)
        if kp is None:
            default_gun = data[:, names.index("gun_elev_error_mrad")]
        else:
            # The parameter acted: another gun error.
            assert not np.array_equal(default_gun, data[:, names.index("gun_elev_error_mrad")])


def test_a_pid_in_the_fmpy_master_loop_holds_the_gun_like_the_builtin_stabiliser(
        exported, run_cli, tmp_path):
    """The FMU of the same scenario with `armament.control = "external"`: the built-in loops
    are off and the drives follow `input.gun_valve_command` (servo-valve spool fraction, ±1)
    and `input.turret_motor_command` (motor torque at the shaft, N*m). fmpy's master loop
    closes the built-in stabiliser's law (S0.7, docs/armament.md) around it at the stabiliser's
    sample rate, the output rate of 1 kHz (communication step 1 ms): per axis the angle loop
    ω_d = sat(K_a·(reference − gyro_angle) + reference_rate, rate_limit) and the PI rate loop
    u = sat(K_p·(ω_d − gyro) + I, u_lim) with anti-windup, the vehicle's gains, the integral by
    forward Euler over the step (`Pi` of test_simulation.py). It maps to the built-in law
    one to one — same loops, gains, limits and feedback signals (the FMU's outputs
    `gun_gyro`, `gun_gyro_angle`, `turret_gyro`, `turret_gyro_angle`, `reference_*`); it
    differs in being sampled and held at 1 ms, where the built-in law is continuous inside
    the armament's RK4 steps, and this scenario has no feed-forward. Its RMS gun elevation
    error from the scenario's settle time on is within 10 % of the built-in stabiliser's."""
    _, csv_path = exported
    fmu = tmp_path / "external.fmu"
    r = run_cli("fmu", SCENARIO, "--out", str(fmu), "--set", f"duration={DURATION}",
                "--set", "armament.control=external")
    assert "4 inputs" in r.stdout, r.stdout
    assert validate_fmu(str(fmu)) == []

    arm = td.load_scenario(SCENARIO).vehicle.to_dict()["armament"]
    stab, drive = arm["stabiliser"], arm["gun"]["drive"]
    assert drive["type"] == "hydraulic" and not stab["elevation"]["feedforward"]
    pid_el = Pi(stab["elevation"], 1.0)  # spool fraction, limited to ±1
    pid_az = Pi(stab["azimuth"], arm["turret"]["drive"]["torque_limit"])

    m = Master(fmu, tmp_path)
    m.start()
    vr = m.vr
    read = [vr[n] for n in (
        "reference_elevation", "reference_elevation_rate", "gun_gyro_angle", "gun_gyro",
        "reference_azimuth", "reference_azimuth_rate", "turret_gyro_angle", "turret_gyro")]
    cmd = [vr["input.gun_valve_command"], vr["input.turret_motor_command"]]
    err = vr["gun_elev_error_mrad"]
    n = round(DURATION / STEP)
    gun = np.empty(n + 1)
    for k in range(n + 1):
        v = m.slave.getReal(read + [err])
        gun[k] = v[8]
        if k == n:
            break
        u = [pid_el.command(v[0], v[1], v[2], v[3], STEP),
             pid_az.command(v[4], v[5], v[6], v[7], STEP)]
        m.slave.setReal(cmd, u)
        m.slave.doStep(k * STEP, STEP)
    m.slave.terminate()
    m.slave.freeInstance()

    names, _, data = read_csv(csv_path)
    settle = td.load_scenario(SCENARIO).to_dict()["armament"]["settle"]
    after = data[:, 0] >= settle - 0.5 * STEP
    builtin = data[:, names.index("gun_elev_error_mrad")]
    rms_b = np.sqrt(np.mean(builtin[after] ** 2))
    rms_e = np.sqrt(np.mean(gun[after] ** 2))
    print(f"RMS gun elevation error from {settle} s to {DURATION} s: built-in stabiliser "
          f"{rms_b:.6f} mrad, PID in fmpy's master loop {rms_e:.6f} mrad "
          f"({100 * (rms_e / rms_b - 1):+.3f} %)")
    assert abs(rms_e / rms_b - 1.0) < 0.10
    # Not two idle runs: without the commands the gun error is many times larger.
    idle = simulate_fmu(str(fmu), stop_time=DURATION, step_size=STEP, output_interval=STEP,
                        output=["gun_elev_error_mrad"])
    assert np.sqrt(np.mean(idle["gun_elev_error_mrad"][after] ** 2)) > 5 * rms_b
