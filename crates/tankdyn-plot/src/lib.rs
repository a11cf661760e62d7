//! Report-quality line plots (PNG and SVG) of time histories and spectra.
//!
//! Pure Rust: plotters with the bitmap and SVG backends and an embedded font
//! (DejaVu Sans, `assets/LICENSE-DejaVu.txt`). The functions take slices and a path; the
//! format follows the extension (`.png` or `.svg`). Every axis is labelled with its unit by the
//! caller; spectra use logarithmic axes. Non-finite points (and non-positive ones on a log
//! axis) are left out of a line.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    #[error("unsupported plot format for {path}: use a .png or .svg file name")]
    UnknownFormat { path: String },
    #[error("nothing to plot: {0}")]
    NoData(String),
    #[error("series `{label}` has {x} x values and {y} y values")]
    LengthMismatch { label: String, x: usize, y: usize },
    #[error("drawing {path} failed: {message}")]
    Draw { path: String, message: String },
    #[error("the embedded font could not be loaded")]
    Font,
}

/// Output format, from the file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    pub fn from_path(path: &Path) -> Result<Format, PlotError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::UnknownFormat {
                path: path.display().to_string(),
            }),
        }
    }
}

/// One line: `y(x)` with a legend label.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Panel caption (may be empty).
    pub title: String,
    /// Axis labels with units, e.g. `time [s]`, `a_z [m/s^2]`.
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series<'a>>,
}

/// A figure: panels stacked vertically under an optional title.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    pub title: String,
    pub panels: Vec<Panel<'a>>,
    /// Pixel size; `None` → 1200 × (300 + 250 per extra panel).
    pub size: Option<(u32, u32)>,
}

/// A colour-blind-friendly palette (Okabe–Ito, without yellow), then black.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
];

fn ensure_font() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Draws `fig` to `path` (PNG or SVG by extension).
pub fn save(path: &Path, fig: &Figure) -> Result<(), PlotError> {
    let format = Format::from_path(path)?;
    check(fig)?;
    ensure_font()?;
    let size = fig
        .size
        .unwrap_or((1200, 300 + 250 * fig.panels.len().max(1) as u32));
    let err = |e: String| PlotError::Draw {
        path: path.display().to_string(),
        message: e,
    };
    match format {
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(&root, fig).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(&root, fig).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
    }
}

/// The figure as an SVG document (for tests and embedding).
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    check(fig)?;
    ensure_font()?;
    let size = fig
        .size
        .unwrap_or((1200, 300 + 250 * fig.panels.len().max(1) as u32));
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        draw(&root, fig).map_err(|m| PlotError::Draw {
            path: "<svg string>".into(),
            message: m,
        })?;
        root.present().map_err(|e| PlotError::Draw {
            path: "<svg string>".into(),
            message: e.to_string(),
        })?;
    }
    Ok(s)
}

fn check(fig: &Figure) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoData("the figure has no panels".into()));
    }
    for p in &fig.panels {
        for s in &p.series {
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    label: s.label.to_string(),
                    x: s.x.len(),
                    y: s.y.len(),
                });
            }
        }
        if points(p).next().is_none() {
            return Err(PlotError::NoData(format!(
                "panel `{}` ({}) has no plottable points",
                p.title, p.y_label
            )));
        }
    }
    Ok(())
}

fn usable(p: &Panel, x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite() && (!p.log_x || x > 0.0) && (!p.log_y || y > 0.0)
}

fn points<'p>(p: &'p Panel) -> impl Iterator<Item = (f64, f64)> + 'p {
    p.series.iter().flat_map(move |s| {
        s.x.iter()
            .zip(s.y)
            .map(|(a, b)| (*a, *b))
            .filter(move |(a, b)| usable(p, *a, *b))
    })
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if log {
        lo = lo.max(hi * 1e-12);
        if lo >= hi {
            return (lo / 10.0, hi * 10.0);
        }
        (lo / 1.25, hi * 1.25)
    } else {
        if lo >= hi {
            let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            return (lo - d, hi + d);
        }
        (lo, hi)
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let area = if fig.title.is_empty() {
        root.clone()
    } else {
        root.titled(&fig.title, (FAMILY, 26).into_font().style(FontStyle::Bold))
            .map_err(|e| e.to_string())?
    };
    let areas = area.split_evenly((fig.panels.len(), 1));
    for (panel, a) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(a, panel)?;
    }
    Ok(())
}

macro_rules! draw_with {
    ($area:expr, $p:expr, $xr:expr, $yr:expr, $ymin:expr) => {{
        let p = $p;
        let mut chart = ChartBuilder::on($area)
            .caption(&p.title, (FAMILY, 20))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d($xr, $yr)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .x_label_formatter(&|v: &f64| tick_label(*v))
            .y_label_formatter(&|v: &f64| tick_label(*v))
            .max_light_lines(4)
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, s) in p.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            // Thin lines for dense data (thick ones smear into blots).
            let width = if s.x.len() > 3000 { 1 } else { 2 };
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(s.y)
                    .map(|(a, b)| (*a, *b))
                    .filter(|(a, b)| usable(p, *a, *b))
                    .collect();
            let mut pts = decimate(pts, p.log_x, BUCKETS);
            if p.log_y {
                // Values far below the range (it spans at most 12 decades) are left out rather
                // than drawn along the bottom edge.
                pts.retain(|q| q.1 >= $ymin);
            }
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(width)))
                .map_err(|e| e.to_string())?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                });
        }
        if p.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(150, 150, 150))
                .label_font((FAMILY, 16))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }};
}

/// Number of x buckets a dense line is reduced to (about 1.7 per pixel column at 1200 px).
const BUCKETS: usize = 2000;

/// Min/max decimation of a line whose x is non-decreasing: above `4·buckets` points, each
/// of `buckets` equal intervals of x (of ln x on a log axis) keeps its first, lowest, highest
/// and last point in their original order, so the drawn envelope is unchanged and files stay
/// small. Lines whose x is not sorted are returned as they are.
pub fn decimate(pts: Vec<(f64, f64)>, log_x: bool, buckets: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 4 * buckets || buckets == 0 || pts.windows(2).any(|w| w[1].0 < w[0].0) {
        return pts;
    }
    let u = |x: f64| if log_x { x.ln() } else { x };
    let (u0, u1) = (u(pts[0].0), u(pts[pts.len() - 1].0));
    if u1 <= u0 {
        return pts;
    }
    let scale = buckets as f64 / (u1 - u0);
    let bucket = |x: f64| ((u(x) - u0) * scale).floor().min((buckets - 1) as f64);
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut i = 0;
    while i < pts.len() {
        let b = bucket(pts[i].0);
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < pts.len() && bucket(pts[j].0) == b {
            if pts[j].1 < pts[lo].1 {
                lo = j;
            }
            if pts[j].1 > pts[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut keep = [i, lo, hi, j - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(pts[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

/// Tick labels: plain decimals between 1e-3 and 1e5, otherwise `1e-7` style.
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{v:.2e}");
        // 1.00e-7 → 1e-7, 2.50e-7 → 2.5e-7
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let (x0, x1) = range(points(p).map(|q| q.0), p.log_x);
    let (y0, y1) = range(points(p).map(|q| q.1), p.log_y);
    match (p.log_x, p.log_y) {
        (false, false) => draw_with!(area, p, x0..x1, y0..y1, y0),
        (true, false) => draw_with!(area, p, (x0..x1).log_scale(), y0..y1, y0),
        (false, true) => draw_with!(area, p, x0..x1, (y0..y1).log_scale(), y0),
        (true, true) => draw_with!(area, p, (x0..x1).log_scale(), (y0..y1).log_scale(), y0),
    }
}

/// One labelled channel of a time history: `label`, unit (e.g. `m/s^2`) and samples.
#[derive(Debug, Clone, Copy)]
pub struct Trace<'a> {
    pub label: &'a str,
    pub unit: &'a str,
    pub t: &'a [f64],
    pub y: &'a [f64],
}

fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// Time histories, one panel per trace, time [s] on x.
pub fn time_histories(path: &Path, title: &str, traces: &[Trace]) -> Result<(), PlotError> {
    let panels = traces
        .iter()
        .map(|tr| Panel {
            title: String::new(),
            x_label: "time [s]".into(),
            y_label: with_unit(tr.label, tr.unit),
            log_x: false,
            log_y: false,
            series: vec![Series {
                label: tr.label,
                x: tr.t,
                y: tr.y,
            }],
        })
        .collect();
    save(
        path,
        &Figure {
            title: title.into(),
            panels,
            size: None,
        },
    )
}

/// Several time histories of one quantity overlaid on one set of axes (e.g. test and
/// simulation); `quantity` and `unit` label the y axis.
pub fn overlay_time(
    path: &Path,
    title: &str,
    quantity: &str,
    unit: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    save(
        path,
        &Figure {
            title: title.into(),
            panels: vec![Panel {
                title: String::new(),
                x_label: "time [s]".into(),
                y_label: with_unit(quantity, unit),
                log_x: false,
                log_y: false,
                series: series.to_vec(),
            }],
            size: Some((1200, 550)),
        },
    )
}

/// Power spectral densities on log–log axes: frequency [Hz] on x, `PSD [unit²/Hz]` on y
/// (`unit` is the signal's unit, e.g. `m/s^2` → `(m/s^2)^2/Hz`). The DC bin is left out.
pub fn psd(path: &Path, title: &str, unit: &str, series: &[Series]) -> Result<(), PlotError> {
    let y_label = if unit.is_empty() {
        "PSD [1/Hz]".to_string()
    } else {
        format!("PSD [({unit})²/Hz]")
    };
    save(
        path,
        &Figure {
            title: title.into(),
            panels: vec![Panel {
                title: String::new(),
                x_label: "frequency [Hz]".into(),
                y_label,
                log_x: true,
                log_y: true,
                series: series.to_vec(),
            }],
            size: Some((1200, 650)),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("tankdyn-plot-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    #[test]
    fn writes_png_and_svg_with_labels() {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
        let z: Vec<f64> = t.iter().map(|t| 0.5 * (3.0 * t).cos()).collect();
        let traces = [
            Trace {
                label: "hull_az",
                unit: "m/s^2",
                t: &t,
                y: &y,
            },
            Trace {
                label: "hull.pitch",
                unit: "rad",
                t: &t,
                y: &z,
            },
        ];
        let png = tmp("th.png");
        time_histories(&png, "Run 1", &traces).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let svg = tmp("th.svg");
        time_histories(&svg, "Run 1", &traces).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.contains("<svg") && text.contains("time [s]") && text.contains("hull_az [m/s^2]")
        );
    }

    #[test]
    fn psd_plot_uses_log_axes_and_skips_zero_and_negative() {
        let f: Vec<f64> = (0..200).map(|i| i as f64 * 0.5).collect();
        let p: Vec<f64> = f.iter().map(|f| 1.0 / (1.0 + f * f)).collect();
        let mut q = p.clone();
        q[3] = 0.0;
        q[4] = -1.0;
        let s = [
            Series {
                label: "test",
                x: &f,
                y: &p,
            },
            Series {
                label: "simulation",
                x: &f,
                y: &q,
            },
        ];
        let fig = Figure {
            title: "PSD".into(),
            panels: vec![Panel {
                title: String::new(),
                x_label: "frequency [Hz]".into(),
                y_label: "PSD [(m/s^2)²/Hz]".into(),
                log_x: true,
                log_y: true,
                series: s.to_vec(),
            }],
            size: None,
        };
        let svg = render_svg(&fig).unwrap();
        assert!(svg.contains("frequency [Hz]") && svg.contains("simulation"));
        psd(&tmp("psd.png"), "PSD", "m/s^2", &s).unwrap();
    }

    #[test]
    fn decimation_keeps_the_envelope_and_the_ends() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    i as f64,
                    if i == 54_321 {
                        9.0
                    } else {
                        (i as f64 * 0.37).sin()
                    },
                )
            })
            .collect();
        let d = decimate(pts.clone(), false, 1000);
        assert!(d.len() <= 4000 && d.len() >= 2000, "{}", d.len());
        assert_eq!(d[0], pts[0]);
        assert_eq!(*d.last().unwrap(), *pts.last().unwrap());
        assert!(d.iter().any(|p| p.1 == 9.0));
        assert!(d.windows(2).all(|w| w[1].0 >= w[0].0));
        // Small or unsorted lines are untouched.
        assert_eq!(decimate(pts[..100].to_vec(), false, 1000).len(), 100);
        let mut rev = pts.clone();
        rev.reverse();
        assert_eq!(decimate(rev, false, 10).len(), pts.len());
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.1), "0.1");
        assert_eq!(tick_label(100.0), "100");
        assert_eq!(tick_label(1e-7), "1e-7");
        assert_eq!(tick_label(2.5e-9), "2.5e-9");
        assert_eq!(tick_label(-0.25), "-0.25");
        assert_eq!(tick_label(0.0), "0");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let x = [1.0, 2.0];
        let y = [1.0];
        let s = [Series {
            label: "a",
            x: &x,
            y: &y,
        }];
        assert!(matches!(
            overlay_time(&tmp("bad.png"), "", "a", "m", &s),
            Err(PlotError::LengthMismatch { .. })
        ));
        let s = [Series {
            label: "a",
            x: &x,
            y: &x,
        }];
        assert!(matches!(
            overlay_time(&tmp("bad.pdf"), "", "a", "m", &s),
            Err(PlotError::UnknownFormat { .. })
        ));
        let nan = [f64::NAN, f64::NAN];
        let s = [Series {
            label: "a",
            x: &x,
            y: &nan,
        }];
        assert!(matches!(
            overlay_time(&tmp("nan.svg"), "", "a", "m", &s),
            Err(PlotError::NoData(_))
        ));
        // A constant signal still gets a sensible range.
        let c = [2.0, 2.0];
        let s = [Series {
            label: "c",
            x: &x,
            y: &c,
        }];
        overlay_time(&tmp("const.svg"), "", "c", "m", &s).unwrap();
    }
}
