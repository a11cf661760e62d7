//! Progress bars (indicatif) for the library's progress reports, and the Ctrl-C / SIGTERM
//! handler that turns a signal into the library's stop request.

use tankdyn_sim::progress::{Progress, ProgressFactory, Stop};

/// A bar in simulated milliseconds, with the phase and the real-time factor as its message.
pub struct Bar(pub indicatif::ProgressBar);

impl Bar {
    pub fn new(duration: f64, label: &str) -> Self {
        let b = indicatif::ProgressBar::new((duration * 1000.0) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} simulated {pos:>6}/{len} ms [{bar:30}] {msg} {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_prefix(label.to_string());
        Bar(b)
    }

    fn spinner(label: &str) -> Self {
        let s = indicatif::ProgressBar::new_spinner();
        s.set_message(label.to_string());
        s.enable_steady_tick(std::time::Duration::from_millis(500));
        Bar(s)
    }
}

impl Progress for Bar {
    fn phase(&mut self, message: &str) {
        self.0.set_message(message.to_string());
    }
    fn update(&mut self, t: f64, _total: f64, rtf: Option<f64>) {
        self.0.set_position((t * 1000.0) as u64);
        if let Some(r) = rtf {
            self.0.set_message(format!("real-time factor {r:.3}"));
        }
    }
    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}

/// A bar per job of a study, in one multi-bar display (nothing when quiet).
pub struct Bars(pub Option<indicatif::MultiProgress>);

impl ProgressFactory for Bars {
    fn job(&self, label: &str, total: f64) -> Box<dyn Progress> {
        match &self.0 {
            None => Box::new(tankdyn_sim::progress::NoProgress),
            Some(m) if total > 0.0 => {
                let b = Bar::new(total, label);
                Box::new(Bar(m.add(b.0)))
            }
            Some(m) => {
                let s = Bar::spinner(label);
                Box::new(Bar(m.add(s.0)))
            }
        }
    }
}

/// One bar, or none when `quiet`.
pub fn bar(quiet: bool, duration: f64, label: &str) -> Box<dyn Progress> {
    if quiet {
        Box::new(tankdyn_sim::progress::NoProgress)
    } else {
        Box::new(Bar::new(duration, label))
    }
}

/// The stop request that Ctrl-C (SIGINT) and SIGTERM set: a run then ends at its next
/// sample, writes what it has with status `interrupted`, and the process exits 130. The
/// handler is installed once per process; every call returns the same flag.
pub fn stop_on_signals() -> Stop {
    static STOP: std::sync::OnceLock<Stop> = std::sync::OnceLock::new();
    STOP.get_or_init(|| {
        let stop = Stop::new();
        let s = stop.clone();
        if let Err(e) = ctrlc::set_handler(move || s.request()) {
            eprintln!(
                "note: no Ctrl-C handler ({e}); an interrupted run will not keep its summary"
            );
        }
        stop
    })
    .clone()
}

/// A bar in cases (studies), or none when `quiet`.
pub fn cases_bar(quiet: bool, cases: usize) -> Box<dyn Progress> {
    if quiet {
        return Box::new(tankdyn_sim::progress::NoProgress);
    }
    let b = indicatif::ProgressBar::new(cases as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} case {pos}/{len} [{bar:40}] {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    Box::new(CaseBar(b))
}

struct CaseBar(indicatif::ProgressBar);

impl Progress for CaseBar {
    fn update(&mut self, done: f64, _total: f64, _rtf: Option<f64>) {
        self.0.set_position(done as u64);
    }
    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}
