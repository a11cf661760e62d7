//! Independent reference: SciPy's `CubicHermiteSpline` rebuilt from `Profile::to_csv_string`
//! must give the same z and dz/ds, and SciPy's `PchipInterpolator` the same measured-data
//! slopes. Without SciPy: a failure under `CI=true` / `TANKDYN_REQUIRE_REFERENCES=1`, a
//! visible skip otherwise (`tankdyn_core::reference`).

mod common;
use common::{NoFiles, course};
use std::io::Write;
use std::process::{Command, Stdio};
use tankdyn_terrain::measured::pchip_slopes;

const SCRIPT: &str = r#"
import sys, numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator
text = sys.stdin.read().split("----\n")
rows = np.array([[float(v) for v in l.split(",")] for l in text[0].strip().splitlines()[1:]])
h = CubicHermiteSpline(rows[:, 0], rows[:, 1], rows[:, 2])
pts = np.array([float(v) for v in text[1].split()])
for s, z, m in zip(pts, h(pts), h(pts, 1)):
    print(repr(float(z)), repr(float(m)))
xy = np.array([[float(v) for v in l.split(",")] for l in text[2].strip().splitlines()])
print("PCHIP", " ".join(repr(float(v)) for v in PchipInterpolator(xy[:, 0], xy[:, 1]).derivative()(xy[:, 0])))
"#;

#[test]
fn scipy_cubic_hermite_and_pchip_agree() {
    let Some(python) = tankdyn_core::reference::python_with(
        &["numpy", "scipy.interpolate"],
        "tankdyn-terrain scipy_cubic_hermite_and_pchip_agree (SciPy)",
    ) else {
        return;
    };
    let c = course(
        "[course]\nresolution = 0.01\nlength = 30.0\nlead_in = 2.0\n\
         [course.surface]\ntype = \"iso8608\"\nclass = \"F\"\nseed = 4\n\
         [[course.feature]]\ntype = \"half_round\"\nat = 10.0\nradius = 0.1\n\
         [[course.feature]]\ntype = \"trapezoid\"\nat = 15.003\nheight = 0.2\nramp_up = 0.5\ntop = 0.3\nramp_down = 0.4\n",
    )
    .build(&NoFiles)
    .unwrap();
    let p = &c.left;
    let pts: Vec<f64> = (0..3001).map(|i| i as f64 * 0.009_997 + 0.000_31).collect();
    // measured-style data with uneven spacing, plateaus and sign changes
    let x: Vec<f64> = (0..40)
        .map(|i| i as f64 * 0.3 + (i as f64 * 1.7).sin() * 0.1)
        .collect();
    let y: Vec<f64> = (0..40)
        .map(|i| {
            if i % 7 == 3 {
                0.2
            } else {
                (i as f64 * 0.9).sin()
            }
        })
        .collect();
    let mut input = p.to_csv_string();
    input.push_str("----\n");
    for s in &pts {
        input.push_str(&format!("{s} "));
    }
    input.push_str("\n----\n");
    for (a, b) in x.iter().zip(&y) {
        input.push_str(&format!("{a},{b}\n"));
    }
    let mut child = Command::new(&python)
        .args(["-c", SCRIPT])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let mut worst = (0.0f64, 0.0f64);
    for s in &pts {
        let l = lines.next().unwrap();
        let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        let (z, m) = p.eval(*s);
        worst.0 = worst.0.max((z - v[0]).abs());
        worst.1 = worst.1.max((m - v[1]).abs());
    }
    eprintln!(
        "max |dz| = {:.2e} m, max |dslope| = {:.2e} against scipy",
        worst.0, worst.1
    );
    assert!(
        worst.0 < 1e-14 && worst.1 < 1e-11,
        "z and slope differences {worst:?}"
    );
    let pchip: Vec<f64> = lines
        .next()
        .unwrap()
        .trim_start_matches("PCHIP ")
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let ours = pchip_slopes(&x, &y);
    for (i, (a, b)) in ours.iter().zip(&pchip).enumerate() {
        assert!(
            (a - b).abs() < 1e-12 * (1.0 + b.abs()),
            "point {i}: {a} vs scipy {b}"
        );
    }
}
