//! Benchmark: a chain of N links swinging under gravity, joined by revolute joints or by
//! stiff 6-DOF bushings. Prints one line per repetition and a summary with the median.
//!
//! cargo run --release -p tankdyn-mbd --example bench_chain -- --kind bushing --n 100 \
//!     --t-end 1 --h 1e-3 --repeat 3 [--tip tip.csv]
//!
//! The same chain is built in `tools/mbd/bench_exudyn.py` for Exudyn.

use std::io::Write;
use std::ops::ControlFlow;
use tankdyn_mbd::*;

/// Link: 1 kg, 1 m long box of 0.1 m × 0.1 m section, along x at rest.
pub const LINK: f64 = 1.0;
pub const MASS: f64 = 1.0;
pub const K_TRANS: f64 = 1e7;
pub const K_ROT: f64 = 1e4;

fn chain(kind: &str, n: usize, h: f64, t_end: f64, rho: f64) -> MechanismSpec {
    let ixx = MASS * (0.01 + 0.01) / 12.0;
    let iyy = MASS * (1.0 + 0.01) / 12.0;
    let mut s = MechanismSpec::new(format!("{kind} chain {n}"))
        .gravity([0.0, 0.0, -9.81])
        .solver(SolverSpec {
            step: h,
            t_end,
            rho_inf: rho,
            tolerance: 1e-8,
            output_interval: Some(0.01),
            ..Default::default()
        });
    for k in 0..n {
        s.add_body(
            BodySpec::new(format!("link{k}"), MASS, [ixx, iyy, iyy]).at([
                (k as f64 + 0.5) * LINK,
                0.0,
                0.0,
            ]),
        );
        let prev = if k == 0 {
            "ground".to_string()
        } else {
            format!("link{}", k - 1)
        };
        let at = [k as f64 * LINK, 0.0, 0.0];
        match kind {
            "revolute" => {
                s.add_joint(JointSpec::revolute(
                    format!("pin{k}"),
                    prev,
                    format!("link{k}"),
                    at,
                    [0.0, 1.0, 0.0],
                ));
            }
            _ => {
                let kk = [K_TRANS, K_TRANS, K_TRANS, K_ROT, 0.0, K_ROT];
                let cc = kk.map(|v| 1e-3 * v);
                s.add_force(ForceSpec::bushing(
                    format!("bush{k}"),
                    prev,
                    format!("link{k}"),
                    at,
                    kk,
                    cc,
                ));
            }
        }
    }
    s
}

struct Tip {
    idx: [usize; 2],
    rows: Vec<(f64, f64, f64)>,
}
impl Recorder for Tip {
    fn begin(&mut self, ch: &[Channel]) {
        let n = ch
            .iter()
            .filter(|c| c.name.ends_with(".x") && c.name.starts_with("link"))
            .count();
        let name = format!("link{}", n - 1);
        self.idx = [
            ch.iter()
                .position(|c| c.name == format!("{name}.x"))
                .unwrap(),
            ch.iter()
                .position(|c| c.name == format!("{name}.z"))
                .unwrap(),
        ];
    }
    fn record(&mut self, t: f64, v: &[f64]) -> ControlFlow<()> {
        self.rows.push((t, v[self.idx[0]], v[self.idx[1]]));
        ControlFlow::Continue(())
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str, d: &str| -> String {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
            .unwrap_or_else(|| d.to_string())
    };
    let kind = get("--kind", "bushing");
    let n: usize = get("--n", "100").parse().unwrap();
    let t_end: f64 = get("--t-end", "1").parse().unwrap();
    let h: f64 = get("--h", "1e-3").parse().unwrap();
    let rho: f64 = get("--rho", "0.8").parse().unwrap();
    let repeat: usize = get("--repeat", "3").parse().unwrap();
    let tip_file = get("--tip", "");
    let mut spec = chain(&kind, n, h, t_end, rho);
    let opt = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
    };
    if let Some(v) = opt("--reuse") {
        spec.solver.reuse_jacobian = v.parse().expect("--reuse true|false");
    }
    if let Some(v) = opt("--rtol") {
        spec.solver.relative_tolerance = v.parse().expect("--rtol");
    }
    if let Some(v) = opt("--atol") {
        spec.solver.acceleration_tolerance = v.parse().expect("--atol");
    }
    if let Some(v) = opt("--refactor-ratio") {
        spec.solver.refactor_ratio = v.parse().expect("--refactor-ratio");
    }
    if let Some(v) = opt("--linear-solver") {
        spec.solver.linear_solver = match v.as_str() {
            "supernodal" => LinearSolver::Supernodal,
            "simplicial" => LinearSolver::Simplicial,
            "block" => LinearSolver::Block,
            _ => LinearSolver::Auto,
        };
    }
    if let Some(v) = opt("--convergence") {
        spec.solver.convergence = match v.as_str() {
            "increment" => Convergence::Increment,
            "contraction" => Convergence::Contraction,
            _ => Convergence::Scaled,
        };
    }
    let t0 = std::time::Instant::now();
    let model = spec.compile().expect("compile");
    let compile_s = t0.elapsed().as_secs_f64();
    let mut times = vec![];
    let mut last = None;
    for r in 0..repeat {
        let mut data = Data::new(&model);
        let mut tip = Tip {
            idx: [0, 0],
            rows: vec![],
        };
        let t = std::time::Instant::now();
        let sum = run(&model, &mut data, &mut tip, None).expect("run");
        let wall = t.elapsed().as_secs_f64();
        times.push(wall);
        eprintln!(
            "rep {r}: {kind} N={n} wall {wall:.4} s, {:.4} ms/step, steps {} iters {} facts {} rejected {}",
            1e3 * wall / sum.steps as f64,
            sum.steps,
            sum.newton_iterations,
            sum.factorizations,
            sum.rejected_steps
        );
        last = Some((tip, sum));
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let med = times[times.len() / 2];
    let (tip, sum) = last.unwrap();
    let (_, xe, ze) = *tip.rows.last().unwrap();
    println!(
        "RESULT kind={kind} n={n} h={h} t_end={t_end} steps={} wall_median_s={med:.6} ms_per_step={:.6} s_per_sim_s={:.6} iters_per_step={:.3} facts_per_step={:.3} compile_s={compile_s:.4} tip_x={xe:.9} tip_z={ze:.9}",
        sum.steps,
        1e3 * med / sum.steps as f64,
        med / t_end,
        sum.newton_iterations as f64 / sum.steps as f64,
        sum.factorizations as f64 / sum.steps as f64
    );
    if !tip_file.is_empty() {
        let mut f = std::fs::File::create(&tip_file).unwrap();
        writeln!(f, "t,x,z").unwrap();
        for (t, x, z) in tip.rows {
            writeln!(f, "{t:.6},{x:.12},{z:.12}").unwrap();
        }
    }
}
