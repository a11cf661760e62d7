//! `tankdyn drawbar`: the drawbar-pull rig (`tankdyn_tracked::drawbar`, as Project Chrono's
//! trafficability test) of a scenario's vehicle — one track, rigid, of the vehicle file's
//! width and contact length, carrying half the vehicle's weight — on the soil of the
//! scenario's first `[[course.soil]]` region, at the slips of `[drawbar]`. Each slip is one
//! rig run (in parallel); the table gives sinkage, compaction resistance, rebound, thrust,
//! drawbar pull and tractive efficiency against slip, beside Wong's closed forms for the same
//! track (`docs/soil.md`).

use std::io::Write;
use std::path::Path;

use tankdyn_core::Channel;
use tankdyn_spec::LoadedScenario;
use tankdyn_terrain::soil::wong;
use tankdyn_tracked::drawbar::{DrawbarResult, DrawbarRig};

use crate::channels::header;
use crate::{Result, SimError};

/// One slip of the table: what the rig measured and Wong's closed forms.
#[derive(Debug, Clone, Copy)]
pub struct DrawbarRow {
    pub measured: DrawbarResult,
    /// Wong: sinkage z0 [m], compaction resistance R_c [N], thrust F [N], drawbar pull [N].
    pub wong_sinkage: f64,
    pub wong_compaction_resistance: f64,
    pub wong_thrust: f64,
    pub wong_drawbar_pull: f64,
}

/// The rig's table and what it was run for.
#[derive(Debug, Clone)]
pub struct DrawbarTable {
    pub vehicle: String,
    pub soil: String,
    /// Track width b [m], contact length l [m], load W on the track [N], track speed [m/s].
    pub width: f64,
    pub length: f64,
    pub load: f64,
    pub track_speed: f64,
    pub rows: Vec<DrawbarRow>,
}

/// The columns of `drawbar.csv` (names and units of the one channel vocabulary).
pub fn columns() -> Vec<Channel> {
    vec![
        Channel::new("slip", "-", "imposed slip 1 - v/v_t"),
        Channel::new("sinkage", "m", "depth of the track's flat bottom"),
        Channel::new(
            "compaction_resistance",
            "N",
            "minus the pressure forces along x (entry and flat)",
        ),
        Channel::new("rebound", "N", "elastic rebound's push at the rear"),
        Channel::new("thrust", "N", "soil shear forces along x"),
        Channel::new("drawbar_pull", "N", "pull on the drawbar"),
        Channel::new(
            "tractive_efficiency",
            "-",
            "drawbar pull x speed / belt drive power",
        ),
        Channel::new("wong.sinkage", "m", "Wong: (p/(k_c/b + k_phi))^(1/n)"),
        Channel::new(
            "wong.compaction_resistance",
            "N",
            "Wong: b (k_c/b + k_phi) z0^(n+1)/(n+1)",
        ),
        Channel::new(
            "wong.thrust",
            "N",
            "Wong: (A c + W tan phi)[1 - K/(i l)(1 - e^(-i l/K))]",
        ),
        Channel::new("wong.drawbar_pull", "N", "Wong: thrust - R_c"),
    ]
}

impl DrawbarRow {
    fn values(&self) -> [f64; 11] {
        let m = &self.measured;
        [
            m.slip,
            m.sinkage,
            m.compaction_resistance,
            m.rebound,
            m.thrust,
            m.drawbar_pull,
            m.tractive_efficiency,
            self.wong_sinkage,
            self.wong_compaction_resistance,
            self.wong_thrust,
            self.wong_drawbar_pull,
        ]
    }
}

/// Runs the rig of the scenario's `[drawbar]` (bad input: no `[drawbar]`, no soil).
pub fn drawbar(sc: &LoadedScenario) -> Result<DrawbarTable> {
    let spec = &sc.spec;
    let Some(d) = &spec.drawbar else {
        return Err(SimError::at(
            &sc.doc,
            "drawbar",
            "is missing: `tankdyn drawbar` needs a [drawbar] table with the slips to run",
        ));
    };
    let region = spec.course.soils.first().ok_or_else(|| {
        SimError::at(
            &sc.doc,
            "course.soil",
            "is missing: the rig runs on the soil of the first [[course.soil]] region",
        )
    })?;
    let table = tankdyn_spec::builtin_soils();
    let soil = table.soil(&region.name).ok_or_else(|| {
        SimError::at(
            &sc.doc,
            "course.soil[0].name",
            format!(
                "names no soil of the table (known: {})",
                table.names().join(", ")
            ),
        )
    })?;
    let v = &sc.vehicle.spec;
    let load = 0.5 * v.total_mass() * tankdyn_core::STANDARD_GRAVITY;
    let rig = |slip: f64| DrawbarRig {
        width: v.track.width,
        length: v.track.contact_length,
        load,
        track_speed: d.track_speed,
        ..DrawbarRig::t72_track(soil, slip)
    };
    use rayon::prelude::*;
    let rows: Vec<Result<DrawbarRow>> = d
        .slips
        .par_iter()
        .map(|&slip| {
            let r = rig(slip);
            let measured = r
                .run()
                .map_err(|e| SimError::run(format!("drawbar rig at slip {slip}: {e}")))?;
            let z0 = wong::sinkage(&soil, r.width, r.load / (r.width * r.length));
            let rc = wong::compaction_resistance(&soil, r.width, z0);
            let f = wong::thrust(&soil, r.width * r.length, r.load, slip, r.length);
            Ok(DrawbarRow {
                measured,
                wong_sinkage: z0,
                wong_compaction_resistance: rc,
                wong_thrust: f,
                wong_drawbar_pull: f - rc,
            })
        })
        .collect();
    Ok(DrawbarTable {
        vehicle: v.name.clone(),
        soil: region.name.clone(),
        width: v.track.width,
        length: v.track.contact_length,
        load,
        track_speed: d.track_speed,
        rows: rows.into_iter().collect::<Result<_>>()?,
    })
}

/// Writes the table as CSV (`name [unit]` headers) to `path`.
pub fn write_csv(t: &DrawbarTable, path: &Path) -> Result<()> {
    let io = |e| SimError::io(format!("writing {}", path.display()), e);
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    let head: Vec<String> = columns().iter().map(header).collect();
    writeln!(f, "{}", head.join(",")).map_err(io)?;
    for r in &t.rows {
        let cells: Vec<String> = r.values().iter().map(|x| format!("{x:.9e}")).collect();
        writeln!(f, "{}", cells.join(",")).map_err(io)?;
    }
    f.flush().map_err(io)
}
