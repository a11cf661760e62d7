//! Runs a plain mechanism file (numbers without provenance) and writes all channels to CSV —
//! the library side of `tankdyn mbd run MODEL.toml`. The shipped `examples/mbd` files carry
//! provenance (`{ value, status, source }`), which only `tankdyn mbd run` reads.
//!
//! cargo run --release -p tankdyn-mbd --example run_mechanism -- MODEL.toml \
//!     [--out results.csv] [--analysis dynamics|kinematics|statics|modes]
//!
//! Exit codes: 0 ok, 1 run failed, 2 bad input.

use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::Path;
use tankdyn_mbd::*;

struct CsvRecorder<W: Write> {
    out: W,
    error: Option<std::io::Error>,
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn begin(&mut self, channels: &[Channel]) {
        let mut line = String::from("time [s]");
        for c in channels {
            line.push_str(&format!(",{} [{}]", c.name, c.unit));
        }
        if let Err(e) = writeln!(self.out, "{line}") {
            self.error = Some(e);
        }
    }
    fn record(&mut self, time: f64, values: &[f64]) -> ControlFlow<()> {
        let mut line = format!("{time:.6}");
        for v in values {
            line.push_str(&format!(",{v:.9e}"));
        }
        match writeln!(self.out, "{line}") {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.error = Some(e);
                ControlFlow::Break(())
            }
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!(
            "usage: run_mechanism MODEL.toml [--out FILE.csv] [--analysis dynamics|kinematics|statics|modes]"
        );
        std::process::exit(2);
    };
    let get = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {path}: {e}");
            std::process::exit(2);
        }
    };
    let dir = Path::new(path)
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let resolver = move |f: &str| std::fs::read_to_string(dir.join(f)).map_err(|e| e.to_string());
    let model = match load_mechanism_with(&text, Some(&resolver)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error in {path}: {e}");
            std::process::exit(if e.is_bad_input() { 2 } else { 1 });
        }
    };
    for r in &model.redundant {
        eprintln!(
            "note: redundant constraint removed: joint `{}` equation {}",
            r.joint, r.equation
        );
    }
    eprintln!(
        "{}: {} bodies, {} constraint equations, {} DOF",
        model.name,
        model.n_bodies(),
        model.n_constraints(),
        model.dof()
    );
    let out: Box<dyn Write> = match get("--out") {
        Some(f) => Box::new(BufWriter::new(
            std::fs::File::create(f).expect("create output"),
        )),
        None => Box::new(BufWriter::new(std::io::stdout())),
    };
    let mut rec = CsvRecorder { out, error: None };
    let mut data = Data::new(&model);
    let analysis = get("--analysis").unwrap_or_else(|| "dynamics".into());
    let res = match analysis.as_str() {
        "kinematics" => kinematic_analysis(
            &model,
            &mut data,
            model.solver.t_end,
            (model.solver.t_end / model.solver.h / model.solver.output_every as f64).round()
                as usize,
            &mut rec,
        ),
        "statics" | "modes" => static_equilibrium(&model, &mut data, 1e-6, 200).and_then(|st| {
            eprintln!(
                "static equilibrium in {} iterations (residual {:.2e})",
                st.iterations, st.force_residual
            );
            let mut buf = Vec::new();
            rec.begin(&channels(&model));
            sample(&model, &data, &data.last_step.clone(), &mut buf);
            let _ = rec.record(data.time, &buf);
            if analysis == "modes" {
                let lin = linearize(&model, &mut data)?;
                for (k, m) in modes(&lin)?.iter().enumerate().take(20) {
                    eprintln!(
                        "mode {k}: f = {:.4} Hz, ζ = {:.4}",
                        m.frequency, m.damping_ratio
                    );
                }
            }
            Ok(())
        }),
        _ => run(&model, &mut data, &mut rec, None).map(|s| {
            eprintln!(
                "t_end {:.4} s, {} steps ({} rejected), {} Newton iterations, {} factorisations, {} samples, {:.3} s wall",
                s.t_end, s.steps, s.rejected_steps, s.newton_iterations, s.factorizations, s.samples, s.wall_seconds
            );
        }),
    };
    let _ = rec.out.flush();
    if let Some(e) = rec.error {
        eprintln!("error: writing results: {e}");
        std::process::exit(1);
    }
    if let Err(e) = res {
        eprintln!("error: {e}");
        std::process::exit(if e.is_bad_input() { 2 } else { 1 });
    }
}
