//! Bad input: each problem is reported clearly, naming the key, row or column.

mod common;
use common::{NoFiles, course};
use std::collections::HashMap;
use tankdyn_terrain::{CourseSpec, SpeedSchedule, TerrainError};

fn parse(text: &str) -> Result<CourseSpec, String> {
    #[derive(serde::Deserialize, Debug)]
    #[allow(dead_code)]
    struct Top {
        course: CourseSpec,
    }
    toml::from_str::<Top>(text)
        .map(|t| t.course)
        .map_err(|e| e.to_string())
}

/// The violations of a description, as `path: rule` strings.
fn violations(text: &str) -> Vec<String> {
    course(text)
        .validate()
        .iter()
        .map(|v| format!("{}: {}", v.path, v.rule))
        .collect()
}

fn has(v: &[String], path: &str, words: &str) -> bool {
    v.iter()
        .any(|x| x.starts_with(&format!("{path}: ")) && x.contains(words))
}

#[test]
fn unknown_keys_are_rejected_by_serde() {
    for (text, key) in [
        ("[course]\nresolutoin = 0.01\n", "resolutoin"),
        (
            "[course.surface]\ntype = \"sine\"\namplitde = 0.1\n",
            "amplitde",
        ),
        (
            "[[course.feature]]\ntype = \"step\"\nat = 20.0\nheigth = 0.1\n",
            "heigth",
        ),
        (
            "[course.surface]\ntype = \"measured\"\nfile = \"a.csv\"\ncolumns = { x = \"s\" }\n",
            "x",
        ),
    ] {
        let e = parse(text).unwrap_err();
        assert!(e.contains("unknown field") && e.contains(key), "{e}");
    }
    let e = parse("[course.surface]\ntype = \"gravel\"\n").unwrap_err();
    assert!(e.contains("unknown variant") && e.contains("gravel"), "{e}");
    let e = parse("[[course.feature]]\ntype = \"pothole\"\nat = 3.0\n").unwrap_err();
    assert!(e.contains("pothole") && e.contains("half_round"), "{e}");
}

#[test]
fn negative_wavelength() {
    let v = violations("[course.surface]\ntype = \"sine\"\namplitude = 0.1\nwavelength = -2.0\n");
    assert!(
        has(&v, "surface.wavelength", "must be > 0 (got -2)"),
        "{v:?}"
    );
}

#[test]
fn zero_resolution() {
    let v = violations("[course]\nresolution = 0.0\n");
    assert!(has(&v, "resolution", "must be > 0 (got 0)"), "{v:?}");
    let e = course("[course]\nresolution = 0.0\n")
        .build(&NoFiles)
        .unwrap_err();
    assert!(e.to_string().contains("`resolution` must be > 0"), "{e}");
    let v = violations("[course]\nresolution = 1e-3\nlength = 1e5\n");
    assert!(has(&v, "resolution", "more than the limit"), "{v:?}");
    // Below the grid-spacing bound (0.1 mm) the bound speaks first.
    let v = violations("[course]\nresolution = 1e-6\nlength = 1000.0\n");
    assert!(has(&v, "resolution", "at least 1e-4 m"), "{v:?}");
}

#[test]
fn unknown_class_letter() {
    let v = violations("[course.surface]\ntype = \"iso8608\"\nclass = \"Z\"\n");
    assert!(
        has(&v, "surface.class", "unknown ISO 8608 class `Z`"),
        "{v:?}"
    );
    let v = violations("[course.surface]\ntype = \"iso8608\"\nclass = \"C\"\ngd_n0 = 1e-4\n");
    assert!(has(&v, "surface.gd_n0", "not both"), "{v:?}");
}

#[test]
fn feature_beyond_course_or_in_lead_in() {
    let v = violations(
        "[course]\nlength = 100.0\nlead_in = 10.0\n\
         [[course.feature]]\ntype = \"cosine_bump\"\nat = 99.5\nheight = 0.1\nlength = 1.0\n\
         [[course.feature]]\ntype = \"step\"\nat = 5.0\nheight = 0.1\n",
    );
    assert!(
        has(&v, "feature[0].at", "beyond the course end at 100 m"),
        "{v:?}"
    );
    assert!(has(&v, "feature[1].at", "inside the flat lead-in"), "{v:?}");
}

#[test]
fn all_problems_are_reported_at_once() {
    let v = violations(
        "[course]\nresolution = 0.01\nlength = 100.0\nlead_in = -1.0\n\
         [course.surface]\ntype = \"sine\"\nwavelength = 0.05\nclass = \"D\"\n\
         [[course.feature]]\ntype = \"half_round\"\nat = 20.0\nradius = 0.1\nheight = 0.2\nlength = 3.0\n\
         [[course.feature]]\ntype = \"trapezoid\"\nat = 30.0\nheight = 0.2\nramp_up = 0.0\ntop = 1.0\n",
    );
    for (path, words) in [
        ("lead_in", "must be >= 0"),
        ("surface.amplitude", "is required for type `sine`"),
        ("surface.wavelength", ">= 8·resolution"),
        ("surface.class", "is not used by type `sine`"),
        ("feature[0].height", "must be <= radius"),
        ("feature[0].length", "is not used by type `half_round`"),
        ("feature[1].ramp_up", "must be > 0"),
        ("feature[1].ramp_down", "is required for type `trapezoid`"),
    ] {
        assert!(
            has(&v, path, words),
            "missing `{path}: ..{words}..` in {v:#?}"
        );
    }
    assert_eq!(v.len(), 8, "{v:#?}");
}

#[test]
fn iso_band_limits() {
    let v = violations(
        "[course]\nresolution = 0.05\n[course.surface]\ntype = \"iso8608\"\nn_max = 5.0\n",
    );
    assert!(
        has(&v, "surface.n_max", "<= 1/(8·resolution) = 2.5"),
        "{v:?}"
    );
    let v =
        violations("[course]\nlength = 50.0\n[course.surface]\ntype = \"iso8608\"\nn_min = 0.01\n");
    assert!(has(&v, "surface.n_min", "longest wavelength"), "{v:?}");
    let v = violations(
        "[course.surface]\ntype = \"iso8608\"\ncoherence = \"identical\"\ntrack_spacing = 2.0\n",
    );
    assert!(
        has(&v, "surface.track_spacing", "only used with coherence"),
        "{v:?}"
    );
    // Defaults adapt to the course: a short, coarse course is valid as written.
    assert!(
        violations(
            "[course]\nlength = 50.0\nresolution = 0.05\n[course.surface]\ntype = \"iso8608\"\n"
        )
        .is_empty()
    );
}

fn measured(csv: &str) -> TerrainError {
    let mut files = HashMap::new();
    files.insert("road.csv".to_string(), csv.to_string());
    course("[course]\nlength = 50.0\n[course.surface]\ntype = \"measured\"\nfile = \"road.csv\"\n")
        .build(&files)
        .unwrap_err()
}

fn csv_error(e: TerrainError) -> (u64, String, String) {
    match e {
        TerrainError::Csv(e) => {
            assert_eq!(e.file, "road.csv");
            (
                e.line.expect("a located error"),
                e.column.unwrap_or_default(),
                e.rule,
            )
        }
        other => panic!("expected a CSV error, got {other:?}"),
    }
}

#[test]
fn csv_non_monotonic_distance() {
    let (line, col, rule) = csv_error(measured("s,z\n0,0\n1,0.1\n0.5,0.2\n"));
    assert_eq!((line, col.as_str()), (4, "s"));
    assert!(
        rule.contains("increase strictly") && rule.contains("previous 1, here 0.5"),
        "{rule}"
    );
}

#[test]
fn csv_nan_and_non_numeric() {
    let (line, col, rule) = csv_error(measured("s,z_left,z_right\n0,0,0\n1,NaN,0\n"));
    assert_eq!((line, col.as_str()), (3, "z_left"));
    assert!(rule.contains("not a finite number"), "{rule}");
    let (line, col, rule) = csv_error(measured("s [m],z [mm]\n0,0\n1,1\n2,abc\n"));
    assert_eq!((line, col.as_str()), (4, "z"));
    assert!(rule.contains("`abc` is not a number"), "{rule}");
    let (line, col, _) = csv_error(measured("s,z\n0,0\n1,\n"));
    assert_eq!((line, col.as_str()), (3, "z"));
}

#[test]
fn csv_missing_column_unknown_unit_short_and_ragged() {
    let (line, col, rule) = csv_error(measured("s,z_left\n0,0\n1,0\n"));
    assert_eq!((line, col.as_str()), (1, "z_right"));
    assert!(
        rule.contains("missing column") && rule.contains("s, z_left"),
        "{rule}"
    );
    let (line, col, rule) = csv_error(measured("distance,z\n0,0\n1,0\n"));
    assert_eq!((line, col.as_str()), (1, "s"));
    assert!(rule.contains("missing column"));
    let (_, col, rule) = csv_error(measured("s [furlong],z\n0,0\n1,0\n"));
    assert_eq!(col, "s");
    assert!(rule.contains("unknown unit `furlong`"), "{rule}");
    let (line, col, rule) = csv_error(measured("s,z\n0,0\n"));
    assert_eq!((line, col.as_str()), (2, "s"));
    assert!(rule.contains("at least 2 data rows"), "{rule}");
    let (line, _, rule) = csv_error(measured("s,z\n0,0\n1,2,3\n"));
    assert_eq!(line, 3);
    assert!(rule.contains("3 fields but the header has 2"), "{rule}");
    // The error message names file, line, column and rule.
    let msg = measured("s,z\n0,0\n1,NaN\n").to_string();
    assert_eq!(
        msg,
        "road.csv: line 3, column `z`: `NaN` is not a finite number"
    );
}

#[test]
fn missing_file_is_an_io_error_with_the_path() {
    let e = course("[course.surface]\ntype = \"measured\"\nfile = \"nowhere.csv\"\n")
        .build(&NoFiles)
        .unwrap_err();
    assert!(
        matches!(e, TerrainError::Io { ref path, .. } if path == "nowhere.csv"),
        "{e}"
    );
}

#[test]
fn a_run_that_leaves_the_course_is_an_error() {
    let c = course("[course]\nlength = 100.0\n")
        .build(&NoFiles)
        .unwrap();
    assert!(c.check_reach(100.0).is_ok());
    let v = SpeedSchedule::constant(5.0);
    assert!(c.check_run(&v, 18.0, 5.0).is_ok()); // 90 + 5 m
    let e = c.check_run(&v, 20.0, 5.0).unwrap_err(); // 105 m
    assert!(
        matches!(e, TerrainError::OffCourse { needed, end } if needed == 105.0 && end == 100.0)
    );
    assert!(e.to_string().contains("course.length"), "{e}");
}

#[test]
fn descriptions_round_trip_through_toml() {
    let text = "[course]\nresolution = 0.02\nlength = 200.0\nlead_in = 5.0\ncontact_filter = 0.3\n\
                [course.surface]\ntype = \"iso8608\"\nclass = \"E\"\nseed = 12\ncoherence = \"independent\"\n\
                [[course.feature]]\ntype = \"platform\"\nat = 20.0\nheight = 0.5\nramp_up = 3.0\ntop = 6.0\nramp_down = 3.0\n\
                [[course.feature]]\ntype = \"step\"\nat = 100.0\nheight = 0.1\ntrack = \"right\"\n";
    let a = course(text);
    #[derive(serde::Serialize)]
    struct Top<'a> {
        course: &'a CourseSpec,
    }
    let back = toml::to_string(&Top { course: &a }).unwrap();
    assert_eq!(course(&back), a, "{back}");
    assert!(a.validate().is_empty());
    let flat = tankdyn_terrain::Course::flat(50.0).unwrap();
    assert_eq!(flat.eval(10.0), ((0.0, 0.0), (0.0, 0.0)));
    assert_eq!(flat.end(), 50.0);
}
