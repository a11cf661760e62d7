//! `tankdyn compare`: measured versus simulated channels — peak, RMS and natural frequency
//! with signed errors (seed 001's Table 3), time and PSD overlays, offset by
//! cross-correlation (the work is `tankdyn_sim::compare`; this parses and prints).

use std::path::PathBuf;

use clap::Args as ClapArgs;

use crate::error::input;

#[derive(ClapArgs, Debug, Clone)]
pub struct Args {
    /// Measured data: CSV with a header row and a time column (or --fs).
    #[arg(
        long,
        value_name = "MEASURED.csv",
        required_unless_present = "table",
        conflicts_with = "table"
    )]
    pub test: Option<PathBuf>,
    /// Instead of a measured record, the test's figures as a table (peak, RMS, natural
    /// frequency of one channel with their provenance, e.g. examples/measured/seed001_table3.toml):
    /// the simulation's figures are computed and the errors against the table's.
    #[arg(long, value_name = "TABLE.toml")]
    pub table: Option<PathBuf>,
    /// Simulation: a results folder (its timeseries.csv) or a CSV file with a `time` column.
    #[arg(long, value_name = "RESULTS_DIR|CSV")]
    pub sim: PathBuf,
    /// Channel pairs TESTCOL=SIMCOL (repeatable or several values).
    /// With --table: at most one pair, TABLE=SIMCOL, to compare another simulation column than
    /// the table's channel.
    #[arg(long = "map", value_name = "TESTCOL=SIMCOL", required_unless_present = "table", num_args = 1..)]
    pub map: Vec<String>,
    /// Output folder for compare.csv / .md / .json and the plots.
    #[arg(long, value_name = "DIR", default_value = "compare")]
    pub out: PathBuf,
    /// Time column of the measured file; default `time` or `t`.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Sample rate of the measured file [Hz] when it has no time column.
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Band searched for the natural frequency, LOW:HIGH [Hz].
    #[arg(long, value_name = "LOW:HIGH", default_value = "0.5:10")]
    pub band: String,
    /// Welch segment duration [s], the same for both records; default a quarter of the shorter record.
    #[arg(long, value_name = "SECONDS")]
    pub segment: Option<f64>,
    /// Largest time offset searched by cross-correlation [s]; default half the shorter record.
    #[arg(long, value_name = "SECONDS")]
    pub max_offset: Option<f64>,
    /// Do not estimate a time offset (overlay on the files' own time bases).
    #[arg(long)]
    pub no_align: bool,
    /// Analyse only from this time on [s], on the measured file's time base (the simulation
    /// window is shifted by the estimated offset).
    #[arg(long, value_name = "SECONDS")]
    pub from: Option<f64>,
    /// Analyse only up to this time [s], on the measured file's time base.
    #[arg(long, value_name = "SECONDS")]
    pub to: Option<f64>,
    /// Plot format: png or svg.
    #[arg(long, default_value = "png")]
    pub plot_format: String,
}

pub fn parse_band(s: &str) -> anyhow::Result<(f64, f64)> {
    let bad = || {
        input(format!(
            "--band must be LOW:HIGH in Hz with 0 <= LOW < HIGH (got `{s}`)"
        ))
    };
    let (a, b) = s
        .split_once(':')
        .or_else(|| s.split_once(','))
        .ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok((lo, hi))
}

pub fn parse_map(m: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    m.iter()
        .map(|s| {
            s.split_once('=')
                .map(|(a, b)| (a.trim().to_string(), b.trim().to_string()))
                .filter(|(a, b)| !a.is_empty() && !b.is_empty())
                .ok_or_else(|| input(format!("--map expects TESTCOL=SIMCOL (got `{s}`)")))
        })
        .collect()
}

pub fn run(a: &Args) -> anyhow::Result<()> {
    if let Some(table) = &a.table {
        let map = parse_map(&a.map)?;
        if map.len() > 1 {
            return Err(input(format!(
                "--table compares one channel: give at most one --map TABLE=SIMCOL (got {})",
                map.len()
            )));
        }
        let settings = tankdyn_sim::compare::TableSettings {
            table: table.clone(),
            sim: a.sim.clone(),
            sim_column: map.first().map(|m| m.1.clone()),
            out: a.out.clone(),
            band: parse_band(&a.band)?,
            segment: a.segment,
            from: a.from,
            to: a.to,
        };
        let (report, md) = tankdyn_sim::compare::run_table(&settings)?;
        println!("{md}");
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
        eprintln!(
            "wrote compare.csv, compare.md and compare.json in {}",
            a.out.display()
        );
        return Ok(());
    }
    let Some(test) = &a.test else {
        return Err(input("give --test MEASURED.csv or --table TABLE.toml"));
    };
    let settings = tankdyn_sim::compare::Settings {
        test: test.clone(),
        sim: a.sim.clone(),
        map: parse_map(&a.map)?,
        out: a.out.clone(),
        time_column: a.time_column.clone(),
        fs: a.fs,
        band: parse_band(&a.band)?,
        segment: a.segment,
        max_offset: a.max_offset,
        no_align: a.no_align,
        from: a.from,
        to: a.to,
        plot_format: a.plot_format.clone(),
    };
    let (report, tables) = tankdyn_sim::compare::run(&settings)?;
    for n in &report.notes {
        eprintln!("note: {n}");
    }
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    for t in tables {
        println!("{t}");
    }
    eprintln!(
        "wrote compare.csv, compare.md, compare.json and plots in {}",
        a.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse() {
        assert_eq!(parse_band("0.5:10").unwrap(), (0.5, 10.0));
        assert!(parse_band("10:1").is_err());
        assert!(parse_map(&["a".into()]).is_err());
        assert_eq!(
            parse_map(&["a=b".into()]).unwrap(),
            vec![("a".into(), "b".into())]
        );
    }
}
