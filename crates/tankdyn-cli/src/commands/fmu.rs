//! `tankdyn fmu SCENARIO --out FILE.fmu`: an FMI 2.0 co-simulation FMU of a scenario
//! (docs/fmu.md). The resources are written first and read back by the FMU's own loader
//! (`tankdyn_fmu::model::load`), so an FMU that would not instantiate is never written; then
//! `modelDescription.xml`, the binary (`libtankdyn_fmu.so`, next to this executable or
//! `TANKDYN_FMU_BINARY`) as `binaries/linux64/tankdyn.so`, and `resources/` are zipped.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args as ClapArgs;
use tankdyn_fmu::model;
use tankdyn_sim::files;

use crate::error::input;

#[derive(ClapArgs)]
pub struct Args {
    /// A built-in scenario name or a scenario file.
    pub scenario: String,
    /// The FMU file to write (`.fmu`).
    #[arg(long)]
    pub out: PathBuf,
    /// Override a scenario (`duration=10`) or vehicle (`vehicle.hull.mass=23000`) parameter:
    /// PATH=VALUE, repeatable; stored in the FMU and applied at every instantiation.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// A scenario or vehicle path with a number in the files
    /// (`vehicle.armament.stabiliser.elevation.rate_kp`) as a parameter of the FMU (fixed:
    /// set before initialization; start value: the files'), repeatable.
    #[arg(long = "param", value_name = "PATH")]
    pub params: Vec<String>,
}

/// The environment variable that names the FMU binary to pack.
const BINARY_ENV: &str = "TANKDYN_FMU_BINARY";

/// The built `libtankdyn_fmu.so`: `TANKDYN_FMU_BINARY`, else next to this executable.
fn binary() -> anyhow::Result<PathBuf> {
    let path = match std::env::var_os(BINARY_ENV) {
        Some(p) => PathBuf::from(p),
        None => std::env::current_exe()
            .context("locating the tankdyn executable")?
            .with_file_name("libtankdyn_fmu.so"),
    };
    if !path.is_file() {
        return Err(input(format!(
            "the FMU binary {} is missing: build it with `cargo build --release --workspace` \
             (it is crates/tankdyn-fmu, written next to the tankdyn executable) or name it with \
             {BINARY_ENV}",
            path.display()
        )));
    }
    Ok(path)
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    if a.out.extension().is_none_or(|e| e != "fmu") {
        return Err(input(format!(
            "--out {}: an FMU file name ends in .fmu",
            a.out.display()
        )));
    }
    let bin = binary()?;
    let sc = files::scenario(Some(&a.scenario), &a.sets)?;
    let work = std::env::temp_dir().join(format!("tankdyn-fmu-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let res = work.join("resources");
    let r = (|| {
        model::write_resources(&sc, &a.sets, &a.params, &res)?;
        let l = model::load(&res)?;
        let xml = model::model_description(&l);
        write_fmu(&a.out, &xml, &bin, &res)?;
        Ok::<_, anyhow::Error>(l)
    })();
    let _ = std::fs::remove_dir_all(&work);
    let l = r?;
    let count = |c| l.vars.iter().filter(|v| v.causality == c).count();
    println!(
        "{}: FMI 2.0 co-simulation FMU of {} ({} model, {} inputs, {} outputs, {} parameters, \
         {} tunable parameters, step {} s, {} s)",
        a.out.display(),
        l.scenario.spec.name,
        l.sim.kind(),
        count(model::Causality::Input),
        count(model::Causality::Output),
        count(model::Causality::Parameter),
        count(model::Causality::Tunable),
        l.sim.interval(),
        l.sim.duration()
    );
    Ok(())
}

/// Zips the FMU: `modelDescription.xml`, `binaries/linux64/tankdyn.so`, `resources/...`.
fn write_fmu(out: &Path, xml: &str, bin: &Path, res: &Path) -> anyhow::Result<()> {
    use zip::write::SimpleFileOptions;
    let f = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut z = zip::ZipWriter::new(f);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let w = |e: zip::result::ZipError| anyhow::anyhow!("writing {}: {e}", out.display());
    z.start_file("modelDescription.xml", opts).map_err(w)?;
    z.write_all(xml.as_bytes())?;
    z.start_file(
        format!("binaries/linux64/{}.so", model::MODEL_IDENTIFIER),
        opts.unix_permissions(0o755),
    )
    .map_err(w)?;
    let bytes = std::fs::read(bin).with_context(|| format!("reading {}", bin.display()))?;
    z.write_all(&bytes)?;
    let mut stack = vec![res.to_path_buf()];
    let mut files = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.sort();
    for p in files {
        let rel = p.strip_prefix(res.parent().unwrap_or(res)).unwrap_or(&p);
        let name = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/");
        z.start_file(name, opts).map_err(w)?;
        z.write_all(&std::fs::read(&p)?)?;
    }
    z.finish().map_err(w)?;
    Ok(())
}
