//! `tankdyn report` and the report.html that `tankdyn run` and `tankdyn study run` write:
//! the tables and the data the page carries (the browser test, web/test/browser.mjs, checks
//! what a browser draws of it); the poses a multibody run streams for the 3D player; bad
//! input exits with code 2.

use std::path::Path;

mod common;
use common::{assert_bad_input, stderr, tankdyn, tmp};

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
}

/// The page's data (`#td-data`), or `None` for a static report (built without the bundle).
fn page_data(html: &str) -> Option<serde_json::Value> {
    let open = "<script type=\"application/json\" id=\"td-data\">";
    let i = html.find(open)? + open.len();
    let j = html[i..].find("</script>").unwrap() + i;
    Some(serde_json::from_str(&html[i..j].replace("<\\/", "</")).unwrap())
}

/// Bytes of the page's float buffer (`#td-bin-0`, base64).
fn blob_len(html: &str) -> usize {
    let open = "<script type=\"application/octet-stream\" id=\"td-bin-0\">";
    let i = html.find(open).unwrap() + open.len();
    let j = html[i..].find("</script>").unwrap() + i;
    let b64: String = html[i..j].chars().filter(|c| !c.is_whitespace()).collect();
    b64.len() / 4 * 3 - b64.chars().rev().take_while(|c| *c == '=').count()
}

/// Every array reference of every plot lies inside the buffer and is not empty.
fn check_refs(html: &str, data: &serde_json::Value) -> usize {
    let len = blob_len(html);
    let mut n = 0;
    for g in data["plot_groups"].as_array().unwrap() {
        for p in g["plots"].as_array().unwrap() {
            let series = p["series"].as_array().unwrap();
            assert!(!series.is_empty(), "plot {} has no series", p["id"]);
            for s in series {
                for r in [&s["x"], &s["y"]] {
                    let (off, l) = (r["offset"].as_u64().unwrap(), r["length"].as_u64().unwrap());
                    let w = if r["type"] == "f64" { 8 } else { 4 };
                    assert!(l > 0, "plot {}: empty array", p["id"]);
                    assert!(
                        (off + l * w) as usize <= len,
                        "plot {}: outside the buffer",
                        p["id"]
                    );
                }
                assert_eq!(s["x"]["length"], s["y"]["length"], "plot {}", p["id"]);
            }
            n += 1;
        }
    }
    n
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `tankdyn run` writes report.html (tables with the scenario, the vehicle's provenance, the
/// modes, statistics and armament; plots of its channels with data in them); `--no-report`
/// writes none.
#[test]
fn run_writes_a_report_and_no_report_opts_out() {
    let d = tmp("report", "run");
    let o = tankdyn(&d, &["run", "--set", "duration=3", "--out", "r", "--quiet"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("report: r/report.html"));
    let html = read(&d.join("r/report.html"));
    for f in [
        "<!doctype html>",
        "T-72, ISO 8608 class D road, 20 km/h — with duration=3",
        "provenance of its values",
        "FIRM",
        "CALIBRATED suspension.station[0].arm.length",
        "Modes of the ride model",
        "hull.z_acc",
        "Armament",
        "ride comfort",
    ] {
        assert!(html.contains(f), "`{f}` missing from the report");
    }
    // the counts are the vehicle file's
    let s = common::summary(&d.join("r"));
    let firm = s["vehicle"]["provenance"]["counts"]["FIRM"]
        .as_u64()
        .unwrap();
    let est = s["vehicle"]["provenance"]["counts"]["EST"]
        .as_u64()
        .unwrap();
    assert!(firm > 0 && est > firm, "{firm} FIRM, {est} EST");
    assert!(html.contains(&format!("{firm} FIRM, {est} EST")));
    match page_data(&html) {
        Some(data) => {
            assert!(!html.contains("id=\"td-no-bundle\""));
            let n = check_refs(&html, &data);
            assert!(n >= 10, "{n} plots");
            let ids: Vec<String> = data["plot_groups"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|g| g["plots"].as_array().unwrap().iter())
                .map(|p| p["id"].as_str().unwrap().to_string())
                .collect();
            for want in [
                "td-hull-hull-pitch",
                "td-acc-above_wheel_1-az",
                "td-psd-hull-z_acc",
                "td-arm-gun_elev_error_mrad",
                "td-arm-psd-gun_elev_error_mrad",
            ] {
                assert!(ids.iter().any(|i| i == want), "no plot {want} in {ids:?}");
            }
            // the spectra mark the ride model's three modes
            let psd = data["plot_groups"]
                .as_array()
                .unwrap()
                .iter()
                .find(|g| g["host"] == "td-psd")
                .unwrap();
            assert_eq!(psd["plots"][0]["marks"].as_array().unwrap().len(), 3);
            assert!(data["player"].is_null(), "a ride run has no 3D player");
        }
        None => assert!(
            html.contains("id=\"td-no-bundle\""),
            "static report without its note"
        ),
    }
    // opt out; an earlier run's report does not stay beside the new results
    let o = tankdyn(
        &d,
        &[
            "run",
            "--set",
            "duration=1",
            "--out",
            "r",
            "--quiet",
            "--no-report",
        ],
    );
    ok(&o);
    assert!(!d.join("r/report.html").exists());
}

/// Several runs on one report: every time-history plot has one series per run, labelled.
#[test]
fn report_overlays_runs_with_their_labels() {
    let d = tmp("report", "overlay");
    for (v, out) in [("10", "slow"), ("30", "fast")] {
        let set = format!("speed.kmh={v}");
        ok(&tankdyn(
            &d,
            &[
                "run",
                "--set",
                "duration=2",
                "--set",
                &set,
                "--out",
                out,
                "--quiet",
                "--no-report",
            ],
        ));
    }
    let o = tankdyn(
        &d,
        &[
            "report",
            "slow",
            "fast",
            "--label",
            "10 km/h",
            "--label",
            "30 km/h",
            "--out",
            "both.html",
        ],
    );
    ok(&o);
    let html = read(&d.join("both.html"));
    assert!(html.contains("2 runs: 10 km/h, 30 km/h"));
    if let Some(data) = page_data(&html) {
        check_refs(&html, &data);
        let hull = data["plot_groups"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["host"] == "td-hull")
            .unwrap();
        for p in hull["plots"].as_array().unwrap() {
            let labels: Vec<&str> = p["series"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["label"].as_str().unwrap())
                .collect();
            assert_eq!(labels, ["10 km/h", "30 km/h"], "plot {}", p["id"]);
        }
    }
}

#[test]
fn report_of_bad_input_exits_2() {
    let d = tmp("report", "bad");
    assert_bad_input(
        &tankdyn(&d, &["report", "nowhere"]),
        &["nowhere: no such results folder or file"],
    );
    std::fs::create_dir_all(d.join("empty")).unwrap();
    assert_bad_input(
        &tankdyn(&d, &["report", "empty"]),
        &["empty: not a tankdyn results folder"],
    );
    std::fs::create_dir_all(d.join("broken")).unwrap();
    std::fs::write(
        d.join("broken/summary.json"),
        "{\"tankdyn_version\": \"0.1.0\", \"status\": 3}",
    )
    .unwrap();
    assert_bad_input(
        &tankdyn(&d, &["report", "broken"]),
        &["broken/summary.json: not the summary.json of a tankdyn run"],
    );
    std::fs::write(d.join("notes.txt"), "x").unwrap();
    assert_bad_input(
        &tankdyn(&d, &["report", "notes.txt"]),
        &["notes.txt: not a results folder, study folder, verify.json or compare.csv"],
    );
    assert_bad_input(
        &tankdyn(&d, &["report", "empty", "--label", "a", "--label", "b"]),
        &["2 --label values for 1 RESULTS"],
    );
    // a rate of poses that is not one
    assert_bad_input(
        &tankdyn(&d, &["run", "--set", "outputs.pose_rate=-1", "--quiet"]),
        &["outputs.pose_rate", "must be a rate >= 0 Hz"],
    );
    assert_bad_input(
        &tankdyn(&d, &["run", "--set", "outputs.pose_rate=10", "--quiet"]),
        &["outputs.pose_rate", "is a multibody option"],
    );
    assert_bad_input(&tankdyn(&d, &["gltf", "empty"]), &["empty: no poses.bin"]);
    assert_bad_input(
        &tankdyn(
            &d,
            &[
                "run",
                "t72_mb_class_d_20kmh",
                "--set",
                "outputs.pose_rate=400",
                "--quiet",
            ],
        ),
        &["outputs.pose_rate", "must not exceed output_rate = 200 Hz"],
    );
}

/// A study's report plots each metric against each parameter.
#[test]
fn study_run_writes_a_report_of_each_metric_against_each_parameter() {
    let d = tmp("report", "study");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/wheelbase.toml");
    let o = tankdyn(
        &d,
        &[
            "study",
            "run",
            file.to_str().unwrap(),
            "--out",
            "s",
            "--quiet",
        ],
    );
    ok(&o);
    let html = read(&d.join("s/report.html"));
    assert!(html.contains("Study s"));
    assert!(html.contains("x0.9") && html.contains("x1.1"));
    let table = tankdyn_sim::study::read_table(&d.join("s")).unwrap();
    assert_eq!(table.parameters, ["vehicle.suspension.station[*].x"]);
    assert_eq!(table.rows.len(), 3);
    if let Some(data) = page_data(&html) {
        check_refs(&html, &data);
        let study = data["plot_groups"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["host"].as_str().unwrap().starts_with("td-study"))
            .unwrap();
        // every figure with a value in a completed case, against the one parameter
        let figures = (0..table.figures.len())
            .filter(|&j| table.rows.iter().any(|r| r.figures[j].is_some()))
            .count();
        assert!(figures > 5, "{figures} figures");
        assert_eq!(study["plots"].as_array().unwrap().len(), figures);
        for p in study["plots"].as_array().unwrap() {
            assert_eq!(p["series"][0]["x"]["length"], 3, "plot {}", p["id"]);
        }
    }
}

/// A multibody run streams every body's pose to poses.bin at `outputs.pose_rate` (each
/// body with its shape: hull, turret, gun, arms, wheels, sprockets, idlers, rollers and
/// every shoe), and its report carries them to the 3D player; `pose_rate = 0` writes none.
#[test]
fn a_multibody_run_streams_its_poses_for_the_player() {
    let d = tmp("report", "mb");
    let o = tankdyn(
        &d,
        &[
            "run",
            "t72_mb_class_d_20kmh",
            "--set",
            "duration=0.4",
            "--set",
            "outputs.pose_rate=10",
            "--out",
            "mb",
            "--quiet",
        ],
    );
    ok(&o);
    let p = tankdyn_sim::poses::read(&d.join("mb/poses.bin")).unwrap();
    assert_eq!(p.header.rate, 10.0);
    assert_eq!(p.time.len(), 5, "{:?}", p.time);
    for (k, t) in p.time.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-9, "{:?}", p.time);
    }
    let s = common::summary(&d.join("mb"));
    // the model's section: `structure` (summary schema 3), `model` before
    let structure = if s["structure"].is_object() {
        &s["structure"]
    } else {
        &s["model"]
    };
    let bodies = structure["bodies"].as_u64().unwrap() as usize;
    assert_eq!(p.header.bodies.len(), bodies);
    let count = |k: &str| p.header.bodies.iter().filter(|b| b.kind == k).count();
    let shoes = 2 * 98;
    assert_eq!(
        [
            count("hull"),
            count("turret"),
            count("gun"),
            count("arm"),
            count("road_wheel"),
            count("sprocket"),
            count("idler"),
            count("roller"),
            count("shoe"),
        ],
        [1, 1, 1, 12, 12, 2, 2, 6, shoes]
    );
    // every rotation is a unit quaternion; the hull is where the run's channels put it:
    // its CG sits above the origin (hull.x, hull.height) by the same offset in every frame
    let hull = p
        .header
        .bodies
        .iter()
        .position(|b| b.kind == "hull")
        .unwrap();
    for k in 0..p.time.len() {
        for b in 0..bodies {
            let q = &p.pose(k, b)[3..];
            let n = q.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-5, "frame {k} body {b}: |q| = {n}");
        }
    }
    let csv = read(&d.join("mb/timeseries.csv"));
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| {
        head.iter()
            .position(|h| h.starts_with(&format!("{n} ")))
            .unwrap()
    };
    let (cx, cz) = (col("hull.x"), col("hull.height"));
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // the output rate is 200 Hz: frame k is row 20 k
    let offset = |k: usize| {
        let h = p.pose(k, hull);
        let r = &rows[20 * k];
        (h[0] as f64 - r[cx], h[2] as f64 - r[cz])
    };
    let (ox, oz) = offset(0);
    assert!(ox.abs() < 1.0 && oz.abs() < 1.5, "CG offset {ox} {oz}");
    for k in 1..p.time.len() {
        let (x, z) = offset(k);
        assert!(
            (x - ox).abs() < 0.01 && (z - oz).abs() < 0.01,
            "frame {k}: CG offset ({x}, {z}), at t = 0 ({ox}, {oz})"
        );
    }
    let html = read(&d.join("mb/report.html"));
    if let Some(data) = page_data(&html) {
        check_refs(&html, &data);
        assert_eq!(data["player"]["time"]["length"], 5);
        assert_eq!(data["player"]["poses"]["length"], 5 * bodies * 7);
        assert_eq!(data["player"]["bodies"].as_array().unwrap().len(), bodies);
    }
    // the glTF export: a GLB of version 2 with the bodies as named nodes and the animation
    let o = tankdyn(&d, &["gltf", "mb", "--out", "mb.glb"]);
    ok(&o);
    let glb = std::fs::read(d.join("mb.glb")).unwrap();
    assert_eq!(&glb[..4], b"glTF");
    assert_eq!(u32::from_le_bytes(glb[4..8].try_into().unwrap()), 2);
    assert_eq!(
        u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
        glb.len()
    );
    let jl = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    assert_eq!(&glb[16..20], b"JSON");
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + jl]).unwrap();
    assert_eq!(doc["asset"]["version"], "2.0");
    let names: Vec<&str> = doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n["name"].as_str())
        .collect();
    for b in &p.header.bodies {
        assert!(names.contains(&b.name.as_str()), "no node {}", b.name);
    }
    let anim = &doc["animations"][0];
    assert_eq!(anim["channels"].as_array().unwrap().len(), 2 * bodies);
    let input = anim["samplers"][0]["input"].as_u64().unwrap() as usize;
    assert_eq!(doc["accessors"][input]["count"], 5);
    assert!((doc["accessors"][input]["max"][0].as_f64().unwrap() - 0.4).abs() < 1e-6);
    let o = tankdyn(
        &d,
        &[
            "run",
            "t72_mb_class_d_20kmh",
            "--set",
            "duration=0.1",
            "--set",
            "outputs.pose_rate=0",
            "--out",
            "mb",
            "--quiet",
            "--no-report",
        ],
    );
    ok(&o);
    assert!(!d.join("mb/poses.bin").exists());
}

/// The verify table (verify.json) and the test-against-simulation table (compare.csv) on a
/// report beside a run.
#[test]
fn report_shows_the_verify_and_compare_tables() {
    let d = tmp("report", "tables");
    ok(&tankdyn(
        &d,
        &[
            "run",
            "--set",
            "duration=3",
            "--out",
            "r",
            "--quiet",
            "--no-report",
        ],
    ));
    // verify on figures given (no multibody run): a pitch mode out of its band fails
    let run = |v: f64, rms: f64| {
        serde_json::json!({
            "speed_kmh": v, "completed": true, "rms_above_wheel1": rms,
            "bounce_psd": {"frequency": 1.45, "resolution": 0.1, "segments": 1},
            "pitch_psd": {"frequency": 1.12, "resolution": 0.1, "segments": 1},
        })
    };
    let figures = serde_json::json!({
        "vehicle": "T-72",
        "eigen": {
            "settle_time": 2.0, "coordinates": 1217, "wall_seconds": 1.0,
            "hull_modes": [
                {"frequency": 0.72, "damping_ratio": 0.2, "kind": "surge+pitch",
                 "bounce": 0.01, "pitch": 0.18, "roll": 0.0, "surge": 0.26},
                {"frequency": 1.378, "damping_ratio": 0.26, "kind": "bounce",
                 "bounce": 0.4, "pitch": 0.02, "roll": 0.0, "surge": 0.01},
            ],
        },
        "ride": {"bounce": 1.510, "pitch": 1.059},
        "runs": [run(10.0, 0.3), run(20.0, 0.9), run(30.0, 1.4)],
    });
    std::fs::write(d.join("figures.json"), figures.to_string()).unwrap();
    let o = tankdyn(&d, &["verify", "--figures", "figures.json", "--out", "v"]);
    assert_eq!(o.status.code(), Some(1), "a check fails: {}", stderr(&o));
    let o = tankdyn(
        &d,
        &[
            "compare",
            "--test",
            "r/timeseries.csv",
            "--sim",
            "r",
            "--map",
            "hull.z_acc=hull.z_acc",
            "--out",
            "c",
        ],
    );
    ok(&o);
    ok(&tankdyn(
        &d,
        &["report", "r", "v", "c/compare.csv", "--out", "all.html"],
    ));
    let html = read(&d.join("all.html"));
    let verify: serde_json::Value = serde_json::from_str(&read(&d.join("v/verify.json"))).unwrap();
    assert!(html.contains("Verify (S1.13): fail"));
    for c in verify["checks"].as_array().unwrap() {
        let row = format!(
            "<td>{}</td><td>{}</td>",
            c["id"].as_str().unwrap(),
            c["rule"]
                .as_str()
                .unwrap()
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
                .replace('\'', "&#39;")
        );
        assert!(html.contains(&row), "verify row {row} missing");
    }
    let csv = read(&d.join("c/compare.csv"));
    assert!(html.contains("Test against simulation (compare)"));
    for cell in csv.lines().next().unwrap().split(',') {
        assert!(
            html.contains(&format!("<th>{cell}</th>")),
            "compare column {cell} missing"
        );
    }
}
