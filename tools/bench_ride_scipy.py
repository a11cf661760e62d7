#!/usr/bin/env python3
"""Side-by-side benchmark of the ride model: tankdyn versus SciPy's solve_ivp on the same model.

The same run times both:
  1. `tankdyn bench ride --export DIR` times tankdyn's integrator (median of repeats) and writes
     the model (the `ride3` parameters), both track profiles (nodes, values, slopes) and its
     solution at the output times;
  2. this script builds the equations of motion again, independently, from the ride3
     parameters (M from the kinetic energy, K and C from the potential and dissipation
     energies: K = Σ k_i b_i b_iᵀ, b_i = [1, -x_i, y_i]), drives them with the same profiles
     through scipy.interpolate.CubicHermiteSpline, and times solve_ivp (RK45, rtol 1e-8,
     atol 1e-10, the same output times);
  3. a reference solution (DOP853, rtol 1e-12, atol 1e-14) measures the accuracy of both.

Usage: python3 tools/bench_ride_scipy.py [--tankdyn target/release/tankdyn] [--repeat 21]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline


def load_profile(path):
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    return CubicHermiteSpline(d[:, 0], d[:, 1], d[:, 2], extrapolate=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tankdyn", default=os.environ.get("TANKDYN", "target/release/tankdyn"))
    ap.add_argument("--repeat", type=int, default=21)
    ap.add_argument("--scipy-repeat", type=int, default=3)
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()

    work = tempfile.mkdtemp(prefix="tankdyn-bench-")
    out = subprocess.run(
        [a.tankdyn, "bench", "ride", "--export", work, "--repeat", str(a.repeat), "--json"],
        check=True, capture_output=True, text=True)
    td = json.loads(out.stdout)
    model = json.load(open(os.path.join(work, "model.json")))
    left = load_profile(os.path.join(work, "left.csv"))
    right = load_profile(os.path.join(work, "right.csv"))
    dleft, dright = left.derivative(), right.derivative()
    sol_td = np.loadtxt(os.path.join(work, "tankdyn.csv"), delimiter=",", skiprows=1)

    r = model["ride3"]
    m, I = r["mass"], r["inertia"]
    wheels = r["wheels"]
    x = np.array([w["x"] for w in wheels])
    y = np.array([w["y"] for w in wheels])
    k = np.array([w["k"] for w in wheels])
    c = np.array([w["c"] for w in wheels])
    B = np.vstack([np.ones_like(x), -x, y])           # 3 x n lever vectors b_i
    M = np.array([[m, 0, 0], [0, I["pitch"], I["product"]], [0, I["product"], I["roll"]]])
    K = (B * k) @ B.T
    C = (B * c) @ B.T
    Kw, Cw = B * k, B * c
    Minv = np.linalg.inv(M)
    on_left = y >= 0
    start, v = model["start"], model["speed"]
    T, rate = model["duration"], model["output_rate"]
    t_eval = np.arange(int(round(T * rate)) + 1) / rate

    def road(t):
        s = start + v * t + x
        z = np.where(on_left, left(s), right(s))
        zd = np.where(on_left, dleft(s), dright(s)) * v
        return z, zd

    def rhs(t, st):
        q, qd = st[:3], st[3:]
        z, zd = road(t)
        return np.concatenate([qd, Minv @ (Kw @ z + Cw @ zd - K @ q - C @ qd)])

    z0, _ = road(0.0)
    q0 = np.linalg.solve(K, Kw @ z0)
    y0 = np.concatenate([q0, np.zeros(3)])

    times, sol = [], None
    for _ in range(a.scipy_repeat):
        t0 = time.perf_counter()
        sol = solve_ivp(rhs, (0.0, T), y0, method="RK45", rtol=1e-8, atol=1e-10, t_eval=t_eval)
        times.append(time.perf_counter() - t0)
    assert sol.success, sol.message
    scipy_wall = float(np.median(times))

    t0 = time.perf_counter()
    ref = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t_eval)
    ref_wall = time.perf_counter() - t0
    assert ref.success, ref.message

    rows = []
    for j, name in enumerate(["hull.z", "hull.pitch", "hull.roll"]):
        rms = float(np.sqrt(np.mean(ref.y[j] ** 2)))
        e_td = float(np.max(np.abs(sol_td[:, 1 + j] - ref.y[j])))
        e_sp = float(np.max(np.abs(sol.y[j] - ref.y[j])))
        rows.append({"channel": name, "rms": rms, "tankdyn_max_error": e_td,
                     "scipy_rk45_max_error": e_sp})

    res = {
        "tankdyn_wall_median": td["wall_time_median"],
        "tankdyn_real_time_factor": td["real_time_factor"],
        "tankdyn_ns_per_step": td["ns_per_step"],
        "scipy_rk45_wall_median": scipy_wall,
        "scipy_rk45_nfev": int(sol.nfev),
        "scipy_real_time_factor": T / scipy_wall,
        "speedup_vs_scipy": scipy_wall / td["wall_time_median"],
        "reference_dop853_wall": ref_wall,
        "reference_nfev": int(ref.nfev),
        "accuracy": rows,
    }
    print(f"ride model, {T:.0f} s simulated, {len(t_eval)} output samples")
    print(f"  tankdyn    median {td['wall_time_median']*1e3:9.3f} ms  (real-time factor {td['real_time_factor']:.0f})")
    print(f"  SciPy RK45 median {scipy_wall*1e3:9.1f} ms  ({sol.nfev} RHS evaluations)")
    print(f"  ratio SciPy/tankdyn: {res['speedup_vs_scipy']:.0f}x")
    print("  max error against DOP853 (rtol 1e-12):")
    for rw in rows:
        print(f"    {rw['channel']:<11} RMS {rw['rms']:.3e}  tankdyn {rw['tankdyn_max_error']:.2e}  RK45 {rw['scipy_rk45_max_error']:.2e}")
    if a.json:
        json.dump(res, open(a.json, "w"), indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
