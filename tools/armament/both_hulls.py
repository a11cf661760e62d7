#!/usr/bin/env python3
"""Both hulls, one stabiliser (issue 12, item 7): the stabilisation errors of the T-72's
armament on the 3-DOF ride hull and on the multibody hull over the same road at the same
speed, side by side, with the evidence for the difference: band RMS of the hull pitch at the
gun (its spectrum), of the pitch acceleration and of the trunnion's vertical acceleration.

Runs `tankdyn run` six times (ride and multibody, stabiliser off / on / feed-forward) and
reads their results folders; nothing is tuned. The road: the multibody scenarios
t72_mb_stab_class_d_* use the ride scenarios' course (length 339 m, resolution, lead-in,
seed), so the ride runs here keep that length (`course.length=339`, else a shorter ride run
would synthesise another road) and start 1 s of travel behind, where the multibody hull,
which starts from rest with a 2 s smooth start, is 1 s late; both take statistics from 5 s.

    python3 tools/armament/both_hulls.py [--tankdyn target/release/tankdyn] [--duration 20]
                                         [--out results/both_hulls] [--reuse]

Needs numpy and scipy (Welch spectra). Writes <out>/both_hulls.md (the tables),
<out>/pitch_psd.csv (the two hull-pitch-at-gun spectra), <out>/pitch_at_gun.csv (the
histories over the window) with their spectra by `tankdyn psd` (<out>/pitch_at_gun_psd.csv,
.png), and prints the tables.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
from scipy.signal import welch

SPEED = 20.0 / 3.6  # m/s, the scenarios' speed
BANDS = [(0.2, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 10.0), (10.0, 50.0), (50.0, 500.0)]


def run(tankdyn, scenario, out, sets, reuse):
    if reuse and os.path.exists(os.path.join(out, "summary.json")):
        return
    cmd = [tankdyn, "run", scenario, "--quiet", "--force", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    print("$", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    names = [h.split(" [")[0] for h in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(names)}


def band_rms(x, fs, nperseg):
    f, p = welch(x, fs=fs, nperseg=nperseg, detrend="linear")
    df = f[1] - f[0]
    # the band's power: the sum of its lines times the resolution
    out = [np.sqrt(p[(f >= lo) & (f < hi)].sum() * df) for lo, hi in BANDS]
    return f, p, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tankdyn", default="target/release/tankdyn")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", default="results/both_hulls")
    ap.add_argument("--reuse", action="store_true", help="keep finished runs in --out")
    a = ap.parse_args()
    settle = 5.0
    # where the CG starts: the multibody hull origin at 8 m (its scenarios), the CG 0.051 m
    # ahead of it (vehicle file), and 1 s of travel behind for the smooth start
    veh = json.loads(subprocess.run([a.tankdyn, "vehicle", "show", "t72", "--format", "json"],
                                    check=True, capture_output=True, text=True).stdout)
    cg_x = veh["derived"]["sprung_cg"][0]
    ride_start = 8.0 + cg_x - SPEED * 1.0
    runs = {}
    for v in ["off", "on", "ff"]:
        for hull, scenario, sets in [
            ("ride", f"t72_stab_class_d_{v}",
             [f"duration={a.duration}", "course.length=339", f"start={ride_start:.4f}",
              f"armament.settle={settle}"]),
            ("multibody", f"t72_mb_stab_class_d_{v}", [f"duration={a.duration}"]),
        ]:
            out = os.path.join(a.out, f"{hull}_{v}")
            run(a.tankdyn, scenario, out, sets, a.reuse)
            with open(os.path.join(out, "summary.json")) as f:
                runs[(hull, v)] = (json.load(f), out)

    lines = []
    p = lines.append
    p(f"ISO 8608 class D road (seed 1, the same 339 m course), 20 km/h, {a.duration:g} s, "
      f"statistics from {settle:g} s, 1 kHz; errors in mrad (RMS / peak).\n")
    p("| | ride hull: off | on | on + ff | multibody hull: off | on | on + ff |")
    p("|---|---|---|---|---|---|---|")
    rows = [
        ("hull pitch at the gun, RMS (mean)", "hull_pitch_at_gun_mrad", "rm"),
        ("cradle elevation error, RMS / peak", "gun_elev_error_mrad", "rp"),
        ("muzzle elevation error, RMS / peak", "muzzle_elev_error_mrad", "rp"),
        ("cradle azimuth error, RMS", "gun_azim_error_mrad", "r"),
        ("hull yaw, RMS", "hull_yaw_mrad", "r"),
    ]
    for label, key, fmt in rows:
        cells = []
        for hull in ["ride", "multibody"]:
            for v in ["off", "on", "ff"]:
                s = runs[(hull, v)][0]["armament"]["summary"][key]
                cells.append({"rm": f"{s['rms']:.3f} ({s['mean']:+.3f})",
                              "rp": f"{s['rms']:.3f} / {s['peak']:.3f}",
                              "r": f"{s['rms']:.3f}"}[fmt])
        p(f"| {label} | " + " | ".join(cells) + " |")
    cells = []
    for hull in ["ride", "multibody"]:
        for v in ["off", "on", "ff"]:
            cells.append(f"{runs[(hull, v)][0]['armament']['summary']['elevation_ratio']:.2f}")
    p("| stabilisation ratio, RMS hull pitch / RMS cradle error | " + " | ".join(cells) + " |")

    # ---- evidence: spectra of the hull motion at the gun (the same for off/on/ff: one-way)
    p("\nBand RMS over the statistics window (Welch, Hann, 4 s segments, linear detrend), "
      "stabiliser-on runs:\n")
    p("| band [Hz] | " + " | ".join(f"{lo:g}–{hi:g}" for lo, hi in BANDS) + " |")
    p("|---|" + "---|" * len(BANDS))
    psd_cols = {}
    for hull in ["ride", "multibody"]:
        d = read_csv(os.path.join(runs[(hull, "on")][1], "timeseries.csv"))
        t = d["time"]
        m = t >= settle - 1e-9
        fs = 1.0 / np.median(np.diff(t))
        nps = int(4.0 * fs)
        f, pp, pitch = band_rms(d["hull_pitch_at_gun_mrad"][m], fs, nps)
        psd_cols[hull] = (f, pp)
        _, _, acc = band_rms(d["hull.pitch_acc"][m], fs, nps)
        _, _, err = band_rms(d["gun_elev_error_mrad"][m], fs, nps)
        # the trunnion's vertical acceleration, as the armament computes it from the hull
        # sample (a_z − θ̈·x_t + φ̈·y_t, trunnion relative to the sprung CG)
        xt, yt = runs[(hull, "on")][0]["armament"]["derived"]["trunnion_from_cg"][:2]
        az = d["hull.z_acc"][m] - d["hull.pitch_acc"][m] * xt + d["hull.roll_acc"][m] * yt
        _, _, trn = band_rms(az, fs, nps)
        for label, vals, fmt in [
            (f"{hull}: hull pitch at the gun [mrad]", pitch, "{:.3f}"),
            (f"{hull}: hull pitch acceleration [rad/s²]", acc, "{:.4f}"),
            (f"{hull}: trunnion vertical acceleration [m/s²]", trn, "{:.3f}"),
            (f"{hull}: cradle elevation error, stabiliser on [mrad]", err, "{:.4f}"),
        ]:
            p(f"| {label} | " + " | ".join(fmt.format(x) for x in vals) + " |")
    text = "\n".join(lines) + "\n"
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "both_hulls.md"), "w") as f:
        f.write(text)
    # the two hull-pitch-at-gun histories over the window, and their spectra plotted by
    # tankdyn's own Welch and plot (`tankdyn psd --plot`)
    cols = {}
    for hull in ["ride", "multibody"]:
        d = read_csv(os.path.join(runs[(hull, "on")][1], "timeseries.csv"))
        m = d["time"] >= settle - 1e-9
        cols[hull] = (d["time"][m], d["hull_pitch_at_gun_mrad"][m], d["gun_elev_error_mrad"][m])
    n = min(len(cols["ride"][0]), len(cols["multibody"][0]))
    both = os.path.join(a.out, "pitch_at_gun.csv")
    np.savetxt(both, np.column_stack([cols["ride"][0][:n], cols["ride"][1][:n], cols["multibody"][1][:n],
                                      cols["ride"][2][:n], cols["multibody"][2][:n]]),
               delimiter=",", comments="",
               header="time [s],ride.pitch_at_gun [mrad],multibody.pitch_at_gun [mrad],"
                      "ride.gun_error_on [mrad],multibody.gun_error_on [mrad]")
    subprocess.run([a.tankdyn, "psd", both, "--column", "ride.pitch_at_gun", "multibody.pitch_at_gun",
                    "ride.gun_error_on", "multibody.gun_error_on", "--nperseg", "4000",
                    "--detrend", "linear", "--out", os.path.join(a.out, "pitch_at_gun_psd.csv"),
                    "--plot", os.path.join(a.out, "pitch_at_gun_psd.png")],
                   check=True, stdout=subprocess.DEVNULL)
    fr, pr = psd_cols["ride"]
    fm, pm = psd_cols["multibody"]
    n = min(len(fr), len(fm))
    np.savetxt(os.path.join(a.out, "pitch_psd.csv"),
               np.column_stack([fr[:n], pr[:n], pm[:n]]), delimiter=",",
               header="frequency [Hz],ride hull_pitch_at_gun [mrad^2/Hz],multibody hull_pitch_at_gun [mrad^2/Hz]",
               comments="")
    print(text)


if __name__ == "__main__":
    main()
