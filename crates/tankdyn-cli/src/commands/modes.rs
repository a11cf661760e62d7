//! `tankdyn modes`: natural frequencies, damping and mode shapes of the hull ride model.

use clap::Args as ClapArgs;
use tankdyn_spec::builtin;

use super::vehicle::Format;
use serde_json::json;
use tankdyn_ride::RideModel;
use tankdyn_sim::files as load;

#[derive(ClapArgs)]
pub struct Args {
    /// Built-in name (t72, marder, m113) or a vehicle file.
    #[arg(long, default_value = builtin::DEFAULT_VEHICLE)]
    pub vehicle: String,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Override a vehicle parameter: PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    let v = load::vehicle(&a.vehicle, &a.sets)?;
    let (ride, _) = v.spec.ride3();
    let model = RideModel::new(ride)?;
    match a.format {
        Format::Json => {
            let out = json!({
                "vehicle": v.spec.name,
                "model": "ride3",
                "modes": tankdyn_sim::modes::modes_json(&model),
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        }
        Format::Text => {
            println!(
                "{}: modes of the hull ride model (bounce, pitch, roll)",
                v.spec.name
            );
            println!(
                "  {:<8} {:>12} {:>10} {:>8}   shape [z m, pitch rad, roll rad] (mass-normalised)   energy share b/p/r",
                "mode", "undamped Hz", "damped Hz", "zeta"
            );
            for m in model.modes() {
                println!(
                    "  {:<8} {:>12.4} {:>10.4} {:>8.4}   [{:+.3e}, {:+.3e}, {:+.3e}]   {:.2}/{:.2}/{:.2}",
                    m.dominant.name(),
                    m.undamped_hz,
                    m.damped_hz,
                    m.damping_ratio,
                    m.shape[0],
                    m.shape[1],
                    m.shape[2],
                    m.energy_share[0],
                    m.energy_share[1],
                    m.energy_share[2]
                );
            }
            if let Some(f) = v.spec.reference.bounce_hz {
                println!("  reference: measured vertical natural frequency {f} Hz");
            }
        }
    }
    Ok(())
}
