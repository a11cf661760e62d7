//! `tankdyn gltf RESULTS`: a multibody run as an animated glTF 2.0 binary (`.glb`), from its
//! poses.bin (the work is `tankdyn_report::gltf::write_glb`; this prints).

use std::path::PathBuf;

use clap::Args as ClapArgs;

#[derive(ClapArgs)]
pub struct Args {
    /// The results folder of a multibody run (with poses.bin).
    #[arg(value_name = "RESULTS")]
    pub results: PathBuf,
    /// The .glb file to write; default `vehicle.glb` in RESULTS.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.results.join("vehicle.glb"));
    let i = tankdyn_report::gltf::write_glb(&a.results, &out)?;
    println!(
        "glTF: {} ({:.1} MB: {} bodies, {} meshes, {} frames of animation)",
        out.display(),
        i.bytes as f64 / 1e6,
        i.bodies,
        i.meshes,
        i.frames
    );
    Ok(())
}
