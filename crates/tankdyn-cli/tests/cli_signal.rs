//! End-to-end tests of `tankdyn psd`, `compare` and `plot`: results on synthetic data that
//! are checked by hand computation, and bad input that must give a clear error and exit code 2.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use tankdyn_signal::filter::{Biquad, Sos};
use tankdyn_signal::spectral::WelchParams;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tankdyn"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tankdyn-cli-signal-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Asserts exit code 2, no panic, and that stderr contains every `needle`.
fn assert_input_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit code 2, stderr: {e}"
    );
    assert!(!e.contains("panicked"), "panic: {e}");
    for n in needles {
        assert!(e.contains(n), "stderr lacks `{n}`: {e}");
    }
}

fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut u = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (a, b) = (u().max(1e-300), u());
            (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
        })
        .collect()
}

fn write_csv(path: &Path, header: &str, cols: &[&[f64]], fs: f64) {
    let mut s = String::from(header);
    s.push('\n');
    for k in 0..cols[0].len() {
        let _ = write!(s, "{}", k as f64 / fs);
        for c in cols {
            let _ = write!(s, ",{:e}", c[k]);
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// A lightly damped resonance (f_n, ζ) driven by white noise, sampled at fs.
fn resonance(n: usize, fs: f64, f_n: f64, zeta: f64, seed: u64) -> Vec<f64> {
    let w = 2.0 * std::f64::consts::PI * f_n;
    let sos = Sos {
        sections: vec![Biquad::bilinear(
            [1.0, 0.0, 0.0],
            [1.0, 2.0 * zeta / w, 1.0 / (w * w)],
            fs,
        )],
        fs,
    };
    sos.filter(&noise(n, seed))
}

#[test]
fn compare_recovers_natural_frequency_offset_and_hand_computed_errors() {
    let dir = tmpdir("compare");
    let fs = 200.0;
    let (f_n, zeta) = (1.54, 0.05);
    let n = 60_000; // 300 s
    let lead = 400;
    let offset_samples = 70; // 0.35 s
    let s = resonance(n + lead, fs, f_n, zeta, 42);
    let sim: Vec<f64> = s[lead..].to_vec();
    let meas_noise = noise(n, 7);
    let test: Vec<f64> = (0..n)
        .map(|k| s[k + lead - offset_samples] + 0.05 * meas_noise[k])
        .collect();
    let results = dir.join("run");
    std::fs::create_dir_all(&results).unwrap();
    write_csv(&results.join("timeseries.csv"), "time,hull_az", &[&sim], fs);
    let measured = dir.join("measured.csv");
    write_csv(&measured, "t [s],az [m/s^2]", &[&test], fs);
    let out = dir.join("cmp");
    let o = run(&[
        "compare",
        "--test",
        measured.to_str().unwrap(),
        "--sim",
        results.to_str().unwrap(),
        "--map",
        "az=hull_az",
        "--out",
        out.to_str().unwrap(),
        "--band",
        "0.5:5",
    ]);
    assert!(o.status.success(), "compare failed: {}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("| Peak |") && table.contains("| Natural frequency |"),
        "{table}"
    );
    for f in [
        "compare.csv",
        "compare.md",
        "compare.json",
        "az_vs_hull_az_time.png",
        "az_vs_hull_az_psd.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let p = &j["pairs"][0];
    // Hand computation of peak and RMS from the arrays written to the files (values went
    // through `{:e}` formatting, which is exact for f64 round trips).
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let (tp, sp, tr, sr) = (peak(&test), peak(&sim), rms(&test), rms(&sim));
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1e-300);
    assert!(close(p["test"]["peak"].as_f64().unwrap(), tp, 1e-12));
    assert!(close(p["simulation"]["peak"].as_f64().unwrap(), sp, 1e-12));
    assert!(close(p["test"]["rms"].as_f64().unwrap(), tr, 1e-12));
    assert!(close(p["simulation"]["rms"].as_f64().unwrap(), sr, 1e-12));
    let e_peak = (sp - tp) / tp * 100.0;
    let e_rms = (sr - tr) / tr * 100.0;
    assert!(close(
        p["error_percent"]["peak"].as_f64().unwrap(),
        e_peak,
        1e-9
    ));
    assert!(close(
        p["error_percent"]["rms"].as_f64().unwrap(),
        e_rms,
        1e-9
    ));
    // Natural frequency: the PSD peak of the resonance, ω_n·√(1 − 2ζ²) (1.536 Hz), within
    // two bins of the 75 s segments (a quarter of the record: Δf = 1/75 Hz), for test and simulation.
    let f_peak = f_n * (1.0 - 2.0 * zeta * zeta).sqrt();
    let nf_t = p["test"]["natural_frequency"].as_f64().unwrap();
    let nf_s = p["simulation"]["natural_frequency"].as_f64().unwrap();
    let df = p["test"]["resolution"].as_f64().unwrap();
    assert!((df - 1.0 / 75.0).abs() < 1e-4, "df {df}");
    assert!(
        (nf_t - f_peak).abs() < 2.0 * df,
        "test natural frequency {nf_t} vs {f_peak}"
    );
    assert!(
        (nf_s - f_peak).abs() < 2.0 * df,
        "sim natural frequency {nf_s} vs {f_peak}"
    );
    // ... and exactly what the library gives with the documented segment rule.
    let seg = (n - 1) as f64 / fs / 4.0;
    let nperseg = (seg * fs).round() as usize;
    let lib = tankdyn_signal::stats::natural_frequency_with(
        &test,
        fs,
        (0.5, 5.0),
        &WelchParams::with_nperseg(nperseg),
    )
    .unwrap();
    assert!(close(nf_t, lib.frequency, 1e-12));
    let e_nf = (nf_s - nf_t) / nf_t * 100.0;
    assert!(close(
        p["error_percent"]["natural_frequency"].as_f64().unwrap(),
        e_nf,
        1e-9
    ));
    // The known time offset is recovered to better than one sample.
    let d = p["offset"].as_f64().unwrap();
    assert!((d - 0.35).abs() < 1.0 / fs, "offset {d}");
    // CSV: three rows, same numbers.
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(
        rows[0],
        "test_column,sim_column,quantity,unit,test,simulation,error_percent"
    );
    assert_eq!(rows.len(), 4);
    let f: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(&f[..4], &["az", "hull_az", "peak", "m/s^2"]);
    assert!(close(f[6].parse::<f64>().unwrap(), e_peak, 1e-9));

    // A time window on the test time base: statistics over 50 .. 250 s only; the simulation
    // window is shifted by the estimated offset.
    let out2 = dir.join("cmp2");
    let o = run(&[
        "compare",
        "--test",
        measured.to_str().unwrap(),
        "--sim",
        results.to_str().unwrap(),
        "--map",
        "az=hull_az",
        "--out",
        out2.to_str().unwrap(),
        "--from",
        "50",
        "--to",
        "250",
        "--plot-format",
        "svg",
    ]);
    assert!(
        o.status.success(),
        "compare --from/--to failed: {}",
        stderr(&o)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("compare.json")).unwrap()).unwrap();
    let p = &j["pairs"][0];
    let d = p["offset"].as_f64().unwrap();
    let tw: Vec<f64> = (0..n)
        .filter(|k| (50.0..=250.0).contains(&(*k as f64 / fs)))
        .map(|k| test[k])
        .collect();
    let sw: Vec<f64> = (0..n)
        .filter(|k| (50.0..=250.0).contains(&(*k as f64 / fs + d)))
        .map(|k| sim[k])
        .collect();
    assert_eq!(p["test"]["samples"].as_u64().unwrap() as usize, tw.len());
    assert_eq!(
        p["simulation"]["samples"].as_u64().unwrap() as usize,
        sw.len()
    );
    assert!(close(p["test"]["rms"].as_f64().unwrap(), rms(&tw), 1e-12));
    assert!(close(
        p["simulation"]["peak"].as_f64().unwrap(),
        peak(&sw),
        1e-12
    ));
    let e = (rms(&sw) - rms(&tw)) / rms(&tw) * 100.0;
    assert!(close(p["error_percent"]["rms"].as_f64().unwrap(), e, 1e-9));
    assert!((p["segment"].as_f64().unwrap() - 50.0).abs() < 0.01);
    assert!(out2.join("az_vs_hull_az_psd.svg").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn psd_writes_frequency_and_one_column_per_input_and_plots() {
    let dir = tmpdir("psd");
    let fs = 100.0;
    let a = noise(4096, 1);
    let b: Vec<f64> = (0..4096)
        .map(|k| (2.0 * std::f64::consts::PI * 5.0 * k as f64 / fs).sin())
        .collect();
    let f = dir.join("m.csv");
    write_csv(&f, "time,a (g),b [m/s^2]", &[&a, &b], fs);
    let out = dir.join("psd.csv");
    let png = dir.join("psd.png");
    let svg = dir.join("psd.svg");
    let o = run(&[
        "psd",
        f.to_str().unwrap(),
        "--column",
        "a",
        "b",
        "--nperseg",
        "512",
        "--window",
        "hamming",
        "--detrend",
        "linear",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "frequency,a,b");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 257);
    // Same numbers as the library; column a converted from g to m/s².
    let a_si: Vec<f64> = a.iter().map(|v| v * 9.806_65).collect();
    let p = WelchParams {
        window: tankdyn_signal::Window::Hamming,
        nperseg: Some(512),
        noverlap: Some(256),
        detrend: tankdyn_signal::Detrend::Linear,
        ..WelchParams::default()
    };
    let s = tankdyn_signal::welch(&a_si, fs, &p).unwrap();
    for (r, v) in rows.iter().zip(&s.value) {
        assert!((r[1] - v).abs() <= 1e-12 * v.abs().max(1e-300));
    }
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let o = run(&[
        "psd",
        f.to_str().unwrap(),
        "--column",
        "b",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains("frequency [Hz]")
    );
    // Without --out and --plot the CSV goes to stdout; --fs replaces the time column.
    let o = run(&["psd", f.to_str().unwrap(), "--column", "b", "--fs", "100"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("frequency,b\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rounded_time_stamps_are_uniform_and_irregular_sampling_is_resampled() {
    let dir = tmpdir("timebase");
    // 3 kHz with time printed to 4 decimals: steps of 0.0003 and 0.0004 s.
    let mut text = String::from("time,x\n");
    for k in 0..3000 {
        let _ = writeln!(text, "{:.4},{}", k as f64 / 3000.0, (k as f64 * 0.1).sin());
    }
    let f = dir.join("rounded.csv");
    std::fs::write(&f, text).unwrap();
    let o = run(&[
        "psd",
        f.to_str().unwrap(),
        "--column",
        "x",
        "--nperseg",
        "256",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("treated as uniform"), "{}", stderr(&o));
    // A record with a missing stretch (samples 100..200 absent) is resampled, with a note.
    let mut text = String::from("time,x\n");
    for k in (0..1000).filter(|k| !(100..200).contains(k)) {
        let _ = writeln!(text, "{},{}", k as f64 / 100.0, (k as f64 * 0.1).sin());
    }
    let f = dir.join("gap.csv");
    std::fs::write(&f, text).unwrap();
    let o = run(&["psd", f.to_str().unwrap(), "--column", "x"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("resampled linearly"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("rate (100.000000 Hz)"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plot_writes_time_histories() {
    let dir = tmpdir("plot");
    let fs = 50.0;
    let x = noise(500, 3);
    let y: Vec<f64> = x.iter().map(|v| 0.1 * v).collect();
    let res = dir.join("run");
    std::fs::create_dir_all(&res).unwrap();
    write_csv(
        &res.join("timeseries.csv"),
        "time,hull_az,hull.pitch",
        &[&x, &y],
        fs,
    );
    let o = run(&[
        "plot",
        res.to_str().unwrap(),
        "--channels",
        "hull_az",
        "hull.pitch",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(res.join("timehistory.png").is_file());
    let svg = dir.join("th.svg");
    let o = run(&[
        "plot",
        res.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
        "--psd",
        dir.join("p.svg").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::read_to_string(&svg).unwrap();
    assert!(t.contains("hull.pitch") && t.contains("time [s]"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_gives_located_errors_and_exit_code_2() {
    let dir = tmpdir("bad");
    let p = |name: &str, text: &str| -> String {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        f.to_str().unwrap().to_string()
    };
    let good = p("good.csv", "time,az\n0,1\n0.1,2\n0.2,3\n0.3,1\n0.4,0\n");
    let nonmono = p("nonmono.csv", "time,az\n0,1\n0.1,2\n0.1,3\n0.3,1\n");
    let nan = p("nan.csv", "time,az\n0,1\n0.1,NaN\n0.2,3\n");
    let gap = p("gap.csv", "time,az\n0,1\n0.1,\n0.2,3\n");
    let text = p("text.csv", "time,az\n0,1\n0.1,abc\n0.2,3\n");
    let ragged = p("ragged.csv", "time,az\n0,1\n0.1,2,7\n0.2,3\n");
    let empty = p("empty.csv", "");
    let missing = dir.join("nope.csv");
    let missing = missing.to_str().unwrap();

    assert_input_error(&run(&["psd", missing, "--column", "az"]), &["nope.csv"]);
    assert_input_error(
        &run(&["psd", &good, "--column", "ax"]),
        &["good.csv", "column `ax`: missing column", "time, az"],
    );
    assert_input_error(
        &run(&["psd", &nonmono, "--column", "az"]),
        &["nonmono.csv", "line 4", "increase strictly"],
    );
    assert_input_error(
        &run(&["psd", &nan, "--column", "az"]),
        &["nan.csv", "line 3", "`az`", "not a finite number"],
    );
    assert_input_error(
        &run(&["psd", &gap, "--column", "az"]),
        &["gap.csv", "line 3", "`az`", "empty"],
    );
    assert_input_error(
        &run(&["psd", &text, "--column", "az"]),
        &["text.csv", "line 3", "`abc`"],
    );
    assert_input_error(
        &run(&["psd", &ragged, "--column", "az"]),
        &["ragged.csv", "line 3"],
    );
    assert_input_error(&run(&["psd", &empty, "--column", "az"]), &["empty.csv"]);
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--window", "kaiser"]),
        &["--window", "kaiser"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--overlap", "1"]),
        &["--overlap"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--detrend", "cubic"]),
        &["--detrend"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--scaling", "loud"]),
        &["--scaling"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--fs=-3"]),
        &["--fs"],
    );
    assert_input_error(
        &run(&[
            "psd",
            &good,
            "--column",
            "az",
            "--time-column",
            "time",
            "--fs",
            "10",
        ]),
        &["either"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--plot", "x.pdf"]),
        &["x.pdf", ".png or .svg"],
    );
    assert_input_error(
        &run(&["psd", &good, "--column", "az", "--nfft", "1"]),
        &["--nfft"],
    );
    // Clap's own usage errors also exit with 2.
    assert_eq!(run(&["psd", &good]).status.code(), Some(2));

    let res = dir.join("run");
    std::fs::create_dir_all(&res).unwrap();
    std::fs::write(
        res.join("timeseries.csv"),
        "time,hull_az\n0,1\n0.1,2\n0.2,3\n0.3,1\n0.4,0\n",
    )
    .unwrap();
    let res = res.to_str().unwrap();
    let out = dir.join("cmp");
    let out = out.to_str().unwrap();
    assert_input_error(
        &run(&[
            "compare", "--test", &good, "--sim", res, "--map", "az", "--out", out,
        ]),
        &["TESTCOL=SIMCOL"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_ax",
            "--out",
            out,
        ]),
        &["timeseries.csv", "column `hull_ax`: missing column"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            missing,
            "--map",
            "az=hull_az",
            "--out",
            out,
        ]),
        &["nope.csv", "no such file"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &nonmono,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--out",
            out,
        ]),
        &["nonmono.csv", "line 4"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--band",
            "20:30",
            "--out",
            out,
        ]),
        &["natural frequency", "band"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--band",
            "x",
            "--out",
            out,
        ]),
        &["--band"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            dir.to_str().unwrap(),
            "--map",
            "az=hull_az",
            "--out",
            out,
        ]),
        &["no timeseries.csv"],
    );

    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--from",
            "10",
            "--to",
            "5",
            "--out",
            out,
        ]),
        &["--from"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--from",
            "100",
            "--out",
            out,
        ]),
        &["fewer than 4 samples"],
    );
    assert_input_error(
        &run(&[
            "compare",
            "--test",
            &good,
            "--sim",
            res,
            "--map",
            "az=hull_az",
            "--plot-format",
            "gif",
            "--out",
            out,
        ]),
        &["--plot-format"],
    );
    assert_input_error(
        &run(&["plot", res, "--channels", "hull_q"]),
        &["column `hull_q`: missing column"],
    );
    assert_input_error(&run(&["plot", res, "--out", "a.jpg"]), &[".png or .svg"]);
    assert_input_error(&run(&["plot", missing]), &["no such file"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `compare --table`: the shipped table of seed 001's Table 3 against a synthetic record
/// whose figures are known by hand (a 1.5 Hz sine of amplitude 2 m/s²: peak 2, RMS 2/√2, PSD
/// peak at 1.5 Hz), the errors computed from the
/// table's values, the seed's own model's errors beside them (5.07 %, 8.82 %, 1.99 %: not the
/// table's printed 5 %, 1 %, 1.3 %), and a table without provenance refused (exit 2).
#[test]
fn compare_against_the_seed_001_table_3_figures() {
    let dir = tmpdir("table3");
    let fs = 100.0;
    let n = 4000; // 40 s
    let a = 2.0;
    let f0 = 1.5;
    let x: Vec<f64> = (0..n)
        .map(|k| a * (2.0 * std::f64::consts::PI * f0 * k as f64 / fs).sin())
        .collect();
    let results = dir.join("run");
    std::fs::create_dir_all(&results).unwrap();
    write_csv(
        &results.join("timeseries.csv"),
        "time [s],above_wheel_1.az [m/s^2]",
        &[&x],
        fs,
    );
    let table =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/measured/seed001_table3.toml");
    let out = dir.join("cmp");
    let o = run(&[
        "compare",
        "--table",
        table.to_str().unwrap(),
        "--sim",
        results.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--band",
        "0.5:5",
        "--segment",
        "10",
    ]);
    assert!(o.status.success(), "compare --table failed: {}", stderr(&o));
    let md = String::from_utf8_lossy(&o.stdout);
    assert!(md.contains("RecurDyn") && md.contains("| Peak |"), "{md}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let sim = &j["simulation"];
    let (peak, rms, nf) = (
        sim["peak"].as_f64().unwrap(),
        sim["rms"].as_f64().unwrap(),
        sim["natural_frequency"].as_f64().unwrap(),
    );
    assert!((peak - a).abs() < 1e-3 * a, "peak {peak}");
    assert!((rms - a / 2f64.sqrt()).abs() < 1e-3 * a, "rms {rms}");
    assert!((nf - f0).abs() < 0.02, "natural frequency {nf}");
    let e = &j["error_percent"];
    let pct = |t: f64, s: f64| 100.0 * (s - t) / t;
    assert!((e["peak"].as_f64().unwrap() - pct(3.7042, peak)).abs() < 1e-9);
    assert!((e["rms"].as_f64().unwrap() - pct(0.6395, rms)).abs() < 1e-9);
    assert!((e["natural_frequency"].as_f64().unwrap() - pct(1.51, nf)).abs() < 1e-9);
    let r = &j["reference_model_error_percent"];
    assert!((r["peak"].as_f64().unwrap() - 5.0699).abs() < 1e-3);
    assert!((r["rms"].as_f64().unwrap() - 8.8194).abs() < 1e-3);
    assert!((r["natural_frequency"].as_f64().unwrap() - 1.9868).abs() < 1e-3);
    assert_eq!(j["provenance"]["test.peak"]["status"], "FIRM");
    // a test figure without its provenance is refused, located
    let bare = dir.join("bare.toml");
    std::fs::write(
        &bare,
        "name = \"x\"\nchannel = \"above_wheel_1.az\"\nunit = \"m/s^2\"\n[test]\npeak = 3.7\nrms = { value = 0.64, status = \"FIRM\", source = \"s\" }\nnatural_frequency = { value = 1.51, status = \"FIRM\", source = \"s\" }\n",
    )
    .unwrap();
    let o = run(&[
        "compare",
        "--table",
        bare.to_str().unwrap(),
        "--sim",
        results.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_input_error(&o, &["test.peak", "provenance"]);
}
