#!/usr/bin/env python3
"""Side-by-side benchmark of tankdyn-mbd and Exudyn on chains of N links.

Both engines get the same chain (see crates/tankdyn-mbd/examples/bench_chain.rs): N links of
1 kg, 1 m, box section 0.1 m x 0.1 m, laid along x, released from rest under gravity
(0, 0, -9.81), joined to each other and to the ground at the first link by
  - revolute joints about y, or
  - 6-DOF bushings: K = diag(1e7, 1e7, 1e7 N/m, 1e4, 0, 1e4 N m/rad), C = 1e-3 K.
Generalised-alpha, rho_inf = 0.8, h = 1 ms, index-3 constraints, sparse linear solver,
one thread; Newton tolerance 1e-8 in both (meanings differ, see docs/bench/mbd.md);
Exudyn with modified Newton by default (--exudyn-newton full for its default).

Usage: python3 tools/mbd/bench_exudyn.py [--n 10 100 1000] [--repeat 3] [--t-end 1.0]
Prints a markdown table with medians and the ratio Exudyn/tankdyn measured in this run,
and the largest difference of the tip (last link CG) position history.
Exits 0 with a note if exudyn is not installed (pip install exudyn).
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def rust_binary():
    """The bench_chain example: the one named by TANKDYN_BENCH_CHAIN (built by the caller, as
    the cargo test crates/tankdyn-mbd/tests/exudyn_reference.rs does), or built here."""
    exe = os.environ.get("TANKDYN_BENCH_CHAIN")
    if exe:
        return exe
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    exe = os.path.join(target, "release", "examples", "bench_chain")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "tankdyn-mbd", "--example", "bench_chain"],
                   cwd=ROOT, check=True)
    return exe


def run_rust(exe, kind, n, t_end, h, repeat):
    with tempfile.NamedTemporaryFile(suffix=".csv", delete=False) as f:
        tip = f.name
    out = subprocess.run([exe, "--kind", kind, "--n", str(n), "--t-end", str(t_end), "--h", str(h),
                          "--repeat", str(repeat), "--tip", tip], capture_output=True, text=True, check=True)
    line = [l for l in out.stdout.splitlines() if l.startswith("RESULT")][0]
    kv = dict(p.split("=", 1) for p in line.split()[1:])
    rows = []
    with open(tip) as f:
        next(f)
        for l in f:
            t, x, z = map(float, l.split(","))
            rows.append((t, x, z))
    os.unlink(tip)
    return float(kv["wall_median_s"]), int(kv["steps"]), rows


def build_exudyn(kind, n, t_end, h, modified_newton=True):
    import numpy as np
    import exudyn as exu
    from exudyn.utilities import ObjectGround, RigidBodyInertia, SensorBody
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ObjectGround())
    m, L = 1.0, 1.0
    ixx = m * (0.01 + 0.01) / 12.0
    iyy = m * (1.0 + 0.01) / 12.0
    inertia = RigidBodyInertia(mass=m, inertiaTensor=np.diag([ixx, iyy, iyy]))
    K = np.diag([1e7, 1e7, 1e7, 1e4, 0.0, 1e4])
    C = 1e-3 * K
    bodies = []
    for k in range(n):
        b = mbs.CreateRigidBody(inertia=inertia, referencePosition=[(k + 0.5) * L, 0, 0],
                                gravity=[0, 0, -9.81], nodeType=exu.NodeType.RotationRotationVector)
        prev = ground if k == 0 else bodies[-1]
        if kind == "revolute":
            mbs.CreateRevoluteJoint(bodyNumbers=[prev, b], position=[k * L, 0, 0], axis=[0, 1, 0],
                                    useGlobalFrame=True)
        else:
            p0 = [0.0, 0, 0] if k == 0 else [0.5 * L, 0, 0]
            mbs.CreateRigidBodySpringDamper(itemNumbers=[prev, b], localPosition0=p0,
                                            localPosition1=[-0.5 * L, 0, 0], stiffness=K, damping=C)
        bodies.append(b)
    sensor = mbs.AddSensor(SensorBody(bodyNumber=bodies[-1], localPosition=[0, 0, 0], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = int(round(t_end / h))
    s.timeIntegration.endTime = t_end
    s.timeIntegration.generalizedAlpha.spectralRadius = 0.8
    s.timeIntegration.generalizedAlpha.useIndex2Constraints = False
    s.timeIntegration.generalizedAlpha.useNewmark = False
    s.timeIntegration.newton.relativeTolerance = 1e-8
    s.timeIntegration.newton.useModifiedNewton = modified_newton
    s.timeIntegration.verboseMode = 0
    s.linearSolverType = exu.LinearSolverType.EigenSparse
    s.parallel.numberOfThreads = 1
    s.solutionSettings.writeSolutionToFile = False
    s.solutionSettings.sensorsWritePeriod = 0.01
    s.displayComputationTime = False
    return exu, mbs, s, sensor


def run_exudyn(kind, n, t_end, h, repeat, modified_newton=True):
    times = []
    rows = None
    for _ in range(repeat):
        exu, mbs, s, sensor = build_exudyn(kind, n, t_end, h, modified_newton)
        t0 = time.perf_counter()
        ok = exu.SolveDynamic(mbs, s)
        times.append(time.perf_counter() - t0)
        data = mbs.GetSensorStoredData(sensor)
        rows = [(r[0], r[1], r[3]) for r in data]
        if not ok or any(x != x for _, x, _ in rows):
            raise RuntimeError("Exudyn failed or returned NaN")
    return statistics.median(times), rows


def max_tip_diff(a, b):
    """Largest |dx|, |dz| of history a against history b linearly interpolated to a's times
    (Exudyn's sensor times are not exactly on the 0.01 s grid)."""
    import numpy as np
    tb = np.array([r[0] for r in b])
    xb = np.array([r[1] for r in b])
    zb = np.array([r[2] for r in b])
    d = 0.0
    for t, x, z in a:
        if tb[0] <= t <= tb[-1]:
            d = max(d, abs(x - np.interp(t, tb, xb)), abs(z - np.interp(t, tb, zb)))
    return d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--kinds", nargs="+", default=["revolute", "bushing"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--t-end-large", type=float, default=0.2, help="simulated time for N >= 500")
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--exudyn-newton", choices=["modified", "full"], default="modified",
                    help="Exudyn Newton variant (tankdyn reuses its factorisation: modified is the fair match)")
    a = ap.parse_args()
    try:
        import exudyn  # noqa: F401
        have_exu = True
    except ImportError:
        have_exu = False
        print("exudyn is not installed (pip install exudyn): timing tankdyn only")
    exe = rust_binary()
    print(f"Exudyn Newton: {a.exudyn_newton}; repeats: {a.repeat} (medians)")
    print(f"| chain | N | sim. time [s] | tankdyn ms/step | tankdyn s per sim. s | Exudyn ms/step | Exudyn s per sim. s | Exudyn / tankdyn | max tip difference [m] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kind in a.kinds:
        for n in a.n:
            t_end = a.t_end if n < 500 else a.t_end_large
            tw, steps, trows = run_rust(exe, kind, n, t_end, a.h, a.repeat)
            if have_exu:
                ew, erows = run_exudyn(kind, n, t_end, a.h, a.repeat, a.exudyn_newton == "modified")
                diff = max_tip_diff(trows, erows)
                print(f"| {kind} | {n} | {t_end} | {1e3*tw/steps:.3f} | {tw/t_end:.3f} | {1e3*ew/steps:.3f} | {ew/t_end:.3f} | {ew/tw:.1f} | {diff:.2e} |", flush=True)
            else:
                print(f"| {kind} | {n} | {t_end} | {1e3*tw/steps:.3f} | {tw/t_end:.3f} | - | - | - | - |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
