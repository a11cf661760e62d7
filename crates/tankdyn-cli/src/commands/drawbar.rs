//! `tankdyn drawbar`: the drawbar-pull rig of a scenario (the work is
//! `tankdyn_sim::drawbar`; this parses arguments, writes `drawbar.csv` and prints the table).

use std::path::PathBuf;

use clap::Args as ClapArgs;
use tankdyn_sim::{drawbar, files};

#[derive(ClapArgs)]
pub struct Args {
    /// A scenario with `[drawbar]` slips and a `[[course.soil]]` region (built-in name or
    /// file), e.g. `t72_drawbar_dry_sand`.
    pub scenario: String,
    /// Folder for `drawbar.csv`; default `results/<scenario name>_drawbar`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario parameter: PATH=VALUE (repeatable), e.g. `drawbar.slips=[0.1,0.3]`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let sc = files::scenario(Some(&a.scenario), &a.sets)?;
    let t = drawbar::drawbar(&sc)?;
    let stem = std::path::Path::new(&a.scenario)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "drawbar".into());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{stem}_drawbar")));
    std::fs::create_dir_all(&out)
        .map_err(|e| tankdyn_sim::SimError::io(format!("creating {}", out.display()), e))?;
    let csv = out.join("drawbar.csv");
    drawbar::write_csv(&t, &csv)?;
    println!(
        "{}: drawbar-pull rig, one track on {} (b {} m, l {} m, W {:.1} kN, track speed {} m/s)",
        t.vehicle,
        t.soil,
        t.width,
        t.length,
        1e-3 * t.load,
        t.track_speed
    );
    println!(
        "  {:>6} {:>16} {:>16} {:>10} {:>20} {:>8}",
        "slip", "sinkage mm", "R_c N", "thrust kN", "drawbar pull kN", "eff."
    );
    println!(
        "  {:>6} {:>16} {:>16} {:>10} {:>20} {:>8}",
        "", "rig / Wong", "rig / Wong", "rig", "rig / Wong", "rig"
    );
    for r in &t.rows {
        let m = &r.measured;
        println!(
            "  {:>6.3} {:>7.2} / {:<6.2} {:>7.0} / {:<6.0} {:>10.2} {:>9.2} / {:<8.2} {:>8.3}",
            m.slip,
            1e3 * m.sinkage,
            1e3 * r.wong_sinkage,
            m.compaction_resistance,
            r.wong_compaction_resistance,
            1e-3 * m.thrust,
            1e-3 * m.drawbar_pull,
            1e-3 * r.wong_drawbar_pull,
            m.tractive_efficiency
        );
    }
    println!("  table: {}", csv.display());
    Ok(())
}
