//! Includes on disk (issue 11): cycles through path aliases and links are caught and named,
//! nesting and the number of files read are capped, only regular files of bounded size are
//! read (`/dev/zero`, a FIFO, a huge file are refused at once), text that is not UTF-8 is
//! located, and `include = "builtin:t72"` works in a user's own file.

use std::path::{Path, PathBuf};
use std::time::Duration;

use tankdyn_spec::{FsResolver, load_vehicle, read_text_file};

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tankdyn-includes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// Loads `path` as a vehicle the way the command line does, on its own thread, and fails
/// the test when it takes more than 10 s (a hang).
fn load(path: &Path, sets: &[&str]) -> Result<tankdyn_spec::LoadedVehicle, String> {
    let path = path.to_path_buf();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let r = read_text_file(&path, tankdyn_spec::files::MAX_FILE_BYTES)
            .map_err(|e| e.to_string())
            .and_then(|text| {
                load_vehicle(&path.display().to_string(), &text, &FsResolver, &sets)
                    .map_err(|e| e.to_string())
            });
        let _ = tx.send(r);
    });
    rx.recv_timeout(Duration::from_secs(10))
        .expect("loading did not end within 10 s")
}

/// `include = ["sub/../v.toml", "sub/../v.toml"]` grew exponentially; with one alias it ended
/// at "File name too long" after an 8 KB message that never said "cycle".
#[test]
fn an_alias_of_the_including_file_is_a_named_cycle() {
    let d = dir("alias");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let v = write(
        &d,
        "v.toml",
        "include = [\"sub/../v.toml\", \"sub/../v.toml\"]\nname = \"x\"\n",
    );
    let e = load(&v, &[]).unwrap_err();
    let top = v.display().to_string();
    assert!(
        e.contains(&format!("{top}:1: key `include` includes `{}/sub/../v.toml` again, a cycle: {top} → {}/sub/../v.toml", d.display(), d.display())),
        "{e}"
    );
    assert!(e.len() < 2000, "{} bytes: {e}", e.len());
}

#[test]
fn a_cycle_through_two_files_names_both() {
    let d = dir("two");
    let a = write(&d, "a.toml", "include = \"b.toml\"\n");
    write(&d, "b.toml", "[hull]\ninclude = \"a.toml\"\n");
    let e = load(&a, &[]).unwrap_err();
    let (a, b) = (
        a.display().to_string(),
        d.join("b.toml").display().to_string(),
    );
    assert!(
        e.contains(&format!(
            "{b}:2: key `hull.include` includes `{a}` again, a cycle: {a} → {b} → {a}"
        )),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn a_cycle_through_a_symbolic_link_is_caught() {
    let d = dir("link");
    let v = write(&d, "v.toml", "include = \"l.toml\"\n");
    std::os::unix::fs::symlink(&v, d.join("l.toml")).unwrap();
    let e = load(&v, &[]).unwrap_err();
    assert!(e.contains("again, a cycle") && e.contains("l.toml"), "{e}");
}

#[test]
fn deep_nesting_is_capped() {
    let d = dir("deep");
    for i in 0..40 {
        write(
            &d,
            &format!("f{i}.toml"),
            &format!("include = \"f{}.toml\"\n", i + 1),
        );
    }
    write(&d, "f40.toml", "name = \"x\"\n");
    let e = load(&d.join("f0.toml"), &[]).unwrap_err();
    assert!(e.contains("nests includes deeper than 16 files"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

/// Every level including the next twice: 2^14 files without a cap.
#[test]
fn repeated_includes_are_capped() {
    let d = dir("wide");
    for i in 0..14 {
        let n = format!("f{}.toml", i + 1);
        write(
            &d,
            &format!("f{i}.toml"),
            &format!("include = [\"{n}\", \"{n}\"]\n"),
        );
    }
    write(&d, "f14.toml", "name = \"x\"\n");
    let t = std::time::Instant::now();
    let e = load(&d.join("f0.toml"), &[]).unwrap_err();
    assert!(
        e.contains("reads more than 1000 files through includes"),
        "{e}"
    );
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

/// `include = "/dev/zero"` or a FIFO never ended.
#[cfg(unix)]
#[test]
fn devices_and_pipes_are_refused_at_once() {
    let d = dir("dev");
    let v = write(&d, "v.toml", "include = \"/dev/zero\"\n");
    let e = load(&v, &[]).unwrap_err();
    assert!(
        e.contains("key `include` cannot read `/dev/zero`: /dev/zero: is a device, pipe or socket, not a regular file"),
        "{e}"
    );
    let fifo = d.join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let v = write(&d, "w.toml", "include = \"pipe.toml\"\n");
        let e = load(&v, &[]).unwrap_err();
        assert!(
            e.contains("is a device, pipe or socket, not a regular file"),
            "{e}"
        );
        // The top file itself.
        let e = load(&fifo, &[]).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }
    let e = load(&d, &[]).unwrap_err();
    assert!(e.contains("is a directory, not a regular file"), "{e}");
}

#[test]
fn a_huge_file_is_refused_without_reading_it() {
    let d = dir("huge");
    let big = d.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(1 << 40)
        .unwrap();
    let v = write(&d, "v.toml", "include = \"big.toml\"\n");
    let e = load(&v, &[]).unwrap_err();
    assert!(
        e.contains("is 1099511627776 bytes, more than the 4 MiB"),
        "{e}"
    );
}

#[test]
fn text_that_is_not_utf8_gives_its_line() {
    let d = dir("utf8");
    let sub = d.join("s.toml");
    std::fs::write(&sub, b"# station\nname = \"1\"\nx = 1.0 # \xe9t\xe9\n").unwrap();
    let v = write(&d, "v.toml", "include = \"s.toml\"\n");
    let e = load(&v, &[]).unwrap_err();
    assert!(
        e.contains(&format!(
            "{}:3: byte 0xe9 at column 11 is not UTF-8 text",
            sub.display()
        )),
        "{e}"
    );
    let e = load(&sub, &[]).unwrap_err();
    assert!(
        e.starts_with(&format!("{}:3: byte 0xe9", sub.display())),
        "{e}"
    );
}

#[test]
fn a_missing_include_is_located() {
    let d = dir("missing");
    let v = write(
        &d,
        "v.toml",
        "name = \"x\"\n\n[turret]\ninclude = \"nope.toml\"\n",
    );
    let e = load(&v, &[]).unwrap_err();
    assert!(
        e.starts_with(&format!(
            "{}:4: key `turret.include` cannot read `nope.toml`",
            v.display()
        )),
        "{e}"
    );
    let v = write(&d, "w.toml", "include = [\"a.toml\", 3]\n");
    let e = load(&v, &[]).unwrap_err();
    assert!(
        e.contains("must be a file name or a list of file names"),
        "{e}"
    );
}

/// `include = "builtin:t72"` did not work in a user's variant file.
#[test]
fn a_user_file_can_include_a_builtin_vehicle() {
    let d = dir("builtin");
    let v = write(
        &d,
        "heavy.toml",
        "include = \"builtin:t72\"\nname = \"T-72 heavy\"\n\n[hull]\nmass = 25000.0\n",
    );
    let loaded = load(&v, &[]).unwrap();
    assert_eq!(loaded.spec.name, "T-72 heavy");
    assert_eq!(loaded.spec.hull.mass, 25000.0);
    // The built-in's own includes (turret, stations) came along.
    assert!(loaded.spec.turret.is_some());
    assert_eq!(loaded.spec.suspension.stations.len(), 6);
    // The overridden mass no longer carries the built-in's provenance; the rest does.
    assert!(!loaded.doc.provenance.contains_key("hull.mass"));
    assert!(loaded.doc.provenance.contains_key("hull.cg"));
    // Lines of the built-in's keys point into the built-in file.
    assert_eq!(
        loaded.doc.origin("hull.cg").to_string(),
        format!(
            "builtin:t72.toml:{}",
            tankdyn_spec::builtin::text("t72")
                .unwrap()
                .lines()
                .position(|l| l.starts_with("cg = "))
                .unwrap()
                + 1
        )
    );
    let v = write(&d, "bad.toml", "include = \"builtin:t99\"\n");
    let e = load(&v, &[]).unwrap_err();
    assert!(e.contains("there is no built-in file `t99`"), "{e}");
}

/// A value given with `--set` carries provenance USER naming the assignment, not the
/// provenance of the value it replaced.
#[test]
fn an_overridden_value_carries_user_provenance() {
    let d = dir("user");
    let v = write(&d, "v.toml", "include = \"builtin:t72\"\n");
    let base = load(&v, &[]).unwrap();
    assert_ne!(
        base.doc.provenance["hull.mass"].status,
        tankdyn_core::Status::User
    );
    let loaded = load(&v, &["hull.mass=40000"]).unwrap();
    assert_eq!(loaded.spec.hull.mass, 40000.0);
    let p = &loaded.doc.provenance["hull.mass"];
    assert_eq!(p.status, tankdyn_core::Status::User);
    assert_eq!(p.source, "--set hull.mass=40000");
    assert_eq!(
        serde_json::to_value(p.status).unwrap(),
        serde_json::json!("USER")
    );
    // Everything not overridden keeps its own provenance.
    assert_eq!(
        base.doc.provenance["hull.cg"],
        loaded.doc.provenance["hull.cg"]
    );
}
