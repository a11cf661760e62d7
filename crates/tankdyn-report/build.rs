//! Embeds the JavaScript bundle of the report (web/dist: vendor.js, vendor.css,
//! LICENSES.txt, built by `npm ci && npm run build` in web/) when it exists; without it the
//! report is written with its static tables and a note on how to get the interactive plots
//! (docs/report.md). TANKDYN_WEB_DIST points to another dist folder.
use std::path::PathBuf;

const FILES: [&str; 3] = ["vendor.js", "vendor.css", "LICENSES.txt"];

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    println!("cargo:rerun-if-env-changed=TANKDYN_WEB_DIST");
    let web = manifest.join("../../web");
    let dist = std::env::var_os("TANKDYN_WEB_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| web.join("dist"));
    let complete = FILES.iter().all(|f| dist.join(f).is_file());
    if dist.is_dir() {
        for f in FILES {
            println!("cargo:rerun-if-changed={}", dist.join(f).display());
        }
        println!("cargo:rerun-if-changed={}", dist.display());
    } else if web.join("package.json").is_file() {
        // the folder the bundle will appear in (a new dist/ changes web/'s entries)
        println!(
            "cargo:rerun-if-changed={}",
            web.join("package.json").display()
        );
        println!("cargo:rerun-if-changed={}", web.display());
    }
    for f in FILES {
        let text = if complete {
            std::fs::read_to_string(dist.join(f)).expect("reading the web bundle")
        } else {
            String::new()
        };
        std::fs::write(out.join(f), text).expect("writing OUT_DIR");
    }
    println!(
        "cargo:rustc-env=TANKDYN_REPORT_BUNDLE={}",
        if complete { "1" } else { "0" }
    );
    if !complete {
        println!(
            "cargo:warning=the report's JavaScript bundle ({}) was not built: reports will have static tables only (cd web && npm ci && npm run build)",
            dist.display()
        );
    }
}
