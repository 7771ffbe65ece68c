//! Plots (plotters): alignment time histories, Monte-Carlo spread and NEES, Allan
//! deviation. PNG or SVG is chosen by the file extension; every function takes plain data
//! so any subcommand can call it. `plot_*` write one file; `stage_*` stage it into an
//! [`Outputs`] with the command's other outputs (all or nothing, no partial file).

use std::path::Path;
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::cli_error::{require_extension, CliError};
use super::outputs::Outputs;

/// Pixel size of the alignment plot (width, height).
pub const ALIGN_SIZE: (u32, u32) = (1500, 1100);

/// Pixel size of the Monte-Carlo plot.
pub const MC_SIZE: (u32, u32) = (1500, 1100);
/// Pixel size of the Allan-deviation plot.
pub const ALLAN_SIZE: (u32, u32) = (1400, 650);

static FONT: Once = Once::new();

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` (ab_glyph backend).
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // A failure here only means text is not drawn; the bundled font is valid.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// One panel of the alignment plot: a quantity against time with its ±3σ band.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Panel title, e.g. "roll error" or "accel bias x".
    pub title: String,
    /// Unit of `center` and `sigma`, e.g. "arcsec", "µg".
    pub unit: String,
    /// Estimate (or estimation error when `center_is_error`) at each time.
    pub center: Vec<f64>,
    /// 1σ at each time (drawn as ±3σ around the estimate, or around 0 for errors).
    pub sigma: Vec<f64>,
    /// Truth (constant) if known; for errors this is 0.
    pub truth: Option<f64>,
    /// `center` is an error against the truth (band drawn around 0).
    pub center_is_error: bool,
    /// Why the value is not claimed (the report's reason, e.g. an unobservable heading):
    /// then no ±3σ band and no end at a printed value; the filter's raw trace is drawn
    /// faded and the legend says "not claimed". `None` for a claimed value.
    pub not_claimed: Option<String>,
}

/// Sets the last point of a panel to `center` (when given) and `sigma`: the value and σ
/// the text report prints, so the band ends where the report does.
pub fn end_at(s: &mut Series, center: Option<f64>, sigma: f64) {
    if let Some(c) = center {
        if let Some(last) = s.center.last_mut() {
            *last = c;
        }
    }
    if let Some(last) = s.sigma.last_mut() {
        *last = sigma;
    }
}

/// The ±3σ band of a panel: (upper, lower), around the estimate, or around 0 for errors;
/// empty when the value is not claimed ([`Series::not_claimed`]).
pub fn band(s: &Series) -> (Vec<f64>, Vec<f64>) {
    if s.not_claimed.is_some() {
        return (Vec::new(), Vec::new());
    }
    let n = s.center.len().min(s.sigma.len());
    let base = |i: usize| if s.center_is_error { 0.0 } else { s.center[i] };
    (
        (0..n).map(|i| base(i) + 3.0 * s.sigma[i]).collect(),
        (0..n).map(|i| base(i) - 3.0 * s.sigma[i]).collect(),
    )
}

/// Data of the alignment plot: attitude panels then bias panels.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignPlot {
    /// Figure title (names the log and the method).
    pub title: String,
    /// Time of each row, s (`taraz align`: the log's time stamps).
    pub t: Vec<f64>,
    /// Panels, drawn row-wise three per row.
    pub panels: Vec<Series>,
}

/// One component of the Monte-Carlo plot.
#[derive(Debug, Clone, PartialEq)]
pub struct McComponent {
    /// Name, e.g. "accel bias x".
    pub name: String,
    /// Unit of every series, e.g. "µg".
    pub unit: String,
    /// Sample standard deviation of the error across runs at each time.
    pub spread: Vec<f64>,
    /// Mean filter-reported 1σ at each time (may be empty).
    pub mean_sigma: Vec<f64>,
    /// White-noise bound at each time (e.g. VRW/√t; may be empty).
    pub bound: Vec<f64>,
}

/// Data of the Monte-Carlo plot.
#[derive(Debug, Clone, PartialEq)]
pub struct McPlot {
    /// Figure title (scenario, method, number of runs).
    pub title: String,
    /// Time axis, s.
    pub t: Vec<f64>,
    /// Components (drawn three per row).
    pub components: Vec<McComponent>,
    /// Average NEES over the runs at each time.
    pub nees: Vec<f64>,
    /// Two-sided χ² band of the average NEES (lo, hi).
    pub nees_band: (f64, f64),
    /// NEES dimension (the expected value of the NEES).
    pub nees_dof: f64,
}

/// One Allan-deviation curve with its fitted terms.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanSeries {
    /// Axis name, e.g. "x".
    pub name: String,
    /// τ (s).
    pub tau: Vec<f64>,
    /// σ(τ) in the panel's unit.
    pub adev: Vec<f64>,
    /// White-noise coefficient N in unit·√s (the −1/2 line σ = N/√τ), if fitted.
    pub white: Option<f64>,
    /// Random-walk coefficient K in unit/√s (the +1/2 line σ = K√(τ/3)), if fitted.
    pub random_walk: Option<f64>,
    /// Bias-instability floor value σ_min = 0.664·B and its τ, if fitted.
    pub floor: Option<(f64, f64)>,
    /// Legend text of the white-noise fit (e.g. "N = 0.0508 °/√h"); default: N in plot units.
    pub white_label: Option<String>,
    /// Legend text of the random-walk fit.
    pub random_walk_label: Option<String>,
}

/// Data of the Allan plot: one gyro and one accelerometer panel.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanPlot {
    /// Figure title (names the log).
    pub title: String,
    /// Unit of the gyro curves, e.g. "°/h".
    pub gyro_unit: String,
    /// Unit of the accelerometer curves, e.g. "µg".
    pub accel_unit: String,
    /// Gyro curves (x, y, z).
    pub gyro: Vec<AllanSeries>,
    /// Accelerometer curves.
    pub accel: Vec<AllanSeries>,
}

type DrawErr = String;

fn de<E: std::fmt::Debug>(e: E) -> DrawErr {
    format!("{e:?}")
}

/// Stages a drawing with `f` on a PNG or SVG area for `path` in `out` (see
/// [`Outputs`]): nothing reaches `path` before `out` is committed.
macro_rules! with_area {
    ($out:expr, $path:expr, $size:expr, $f:expr) => {{
        let out: &mut Outputs = $out;
        let path: &Path = $path;
        let ext = require_extension(path, &["png", "svg"])?.to_ascii_lowercase();
        register_font();
        out.stage(path, &format!(".{ext}"), |tmp| {
            let tmp = tmp.path().to_path_buf();
            let result: Result<(), DrawErr> = if ext == "svg" {
                let root = SVGBackend::new(&tmp, $size).into_drawing_area();
                ($f)(&root).and_then(|()| root.present().map_err(de))
            } else {
                let root = BitMapBackend::new(&tmp, $size).into_drawing_area();
                ($f)(&root).and_then(|()| root.present().map_err(de))
            };
            result.map_err(|e| super::cli_error::draw_error(path, &e))
        })
    }};
}

/// Stages with `stage` into a fresh [`Outputs`] and commits it: one output on its own.
fn write_one(stage: impl FnOnce(&mut Outputs) -> Result<(), CliError>) -> Result<(), CliError> {
    let mut out = Outputs::new();
    stage(&mut out)?;
    out.commit()
}

fn range_of<'a>(vals: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in vals {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08)
        .max(hi.abs().max(lo.abs()) * 1e-6)
        .max(1e-12);
    (lo - pad, hi + pad)
}

const PALETTE: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

/// A time-series chart on `area` titled and labelled from `s`, over the given x (s) and
/// y ranges: the axes every alignment panel shares.
fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    s: &Series,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawErr> {
    let mut chart = ChartBuilder::on(area)
        .caption(&s.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(s.unit.as_str())
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)?;
    Ok(chart)
}

fn draw_series_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &[f64],
    s: &Series,
) -> Result<(), DrawErr> {
    let (upper, lower) = band(s);
    // no band when not claimed: the trace alone sets the length
    let n = t.len().min(s.center.len());
    let n = if s.not_claimed.is_some() {
        n
    } else {
        n.min(upper.len())
    };
    // Scale the y axis to the estimate and the band after the first quarter (the early
    // band is the prior and would flatten everything else), plus the truth.
    let skip = n / 4;
    let mut ys: Vec<f64> = s.center[..n].to_vec();
    ys.extend_from_slice(upper.get(skip..).unwrap_or(&[]));
    ys.extend_from_slice(lower.get(skip..).unwrap_or(&[]));
    if let Some(tv) = s.truth {
        ys.push(tv);
    }
    let (y0, y1) = range_of(ys.iter());
    let (x0, x1) = range_of(t[..n].iter());
    let mut chart = time_chart(area, s, (x0, x1), (y0, y1))?;
    if !upper.is_empty() {
        let band: Vec<(f64, f64)> = (0..n)
            .map(|i| (t[i], upper[i].min(y1).max(y0)))
            .chain((0..n).rev().map(|i| (t[i], lower[i].min(y1).max(y0))))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.15).filled())))
            .map_err(de)?
            .label("±3σ")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 18, y + 5)], BLUE.mix(0.15).filled())
            });
    }
    let label = match (s.center_is_error, s.not_claimed.is_some()) {
        (true, false) => "error",
        (false, false) => "estimate",
        (true, true) => "raw error (not claimed, no σ)",
        (false, true) => "raw estimate (not claimed, no σ)",
    };
    // a value not claimed is drawn faded and thin: the filter's trace, not a result
    let style = if s.not_claimed.is_some() {
        BLUE.mix(0.35).stroke_width(1)
    } else {
        BLUE.stroke_width(2)
    };
    chart
        .draw_series(LineSeries::new((0..n).map(|i| (t[i], s.center[i])), style))
        .map_err(de)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    if let Some(tv) = s.truth {
        let lbl = if s.center_is_error {
            "zero error"
        } else {
            "truth"
        };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, tv), (x1, tv)],
                8,
                5,
                RED.stroke_width(2),
            ))
            .map_err(de)?
            .label(lbl)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Colours of the methods overlaid in one alignment plot (estimate line, band fill).
const METHOD_COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// One panel with several methods: each method's estimate and ±3σ band in its colour.
fn draw_methods_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(&str, &[f64], &Series)],
) -> Result<(), DrawErr> {
    let Some(&(_, _, first)) = items.first() else {
        return Ok(());
    };
    let mut ys = Vec::new();
    let mut xs = Vec::new();
    // a method whose value is not claimed has no band (and its trace sets the length)
    let len = |t: &[f64], s: &Series, up: &[f64]| {
        let n = t.len().min(s.center.len());
        if s.not_claimed.is_some() {
            n
        } else {
            n.min(up.len())
        }
    };
    for (_, t, s) in items {
        let (up, lo) = band(s);
        let n = len(t, s, &up);
        let skip = n / 4;
        ys.extend_from_slice(&s.center[..n]);
        ys.extend_from_slice(up.get(skip..n).unwrap_or(&[]));
        ys.extend_from_slice(lo.get(skip..n).unwrap_or(&[]));
        xs.extend_from_slice(&t[..n]);
        if let Some(tv) = s.truth {
            ys.push(tv);
        }
    }
    let (y0, y1) = range_of(ys.iter());
    let (x0, x1) = range_of(xs.iter());
    let mut chart = time_chart(area, first, (x0, x1), (y0, y1))?;
    for (k, (name, t, s)) in items.iter().enumerate() {
        let c = METHOD_COLORS[k % METHOD_COLORS.len()];
        let (up, lo) = band(s);
        let n = len(t, s, &up);
        let (style, label) = if s.not_claimed.is_some() {
            (
                c.mix(0.35).stroke_width(1),
                format!("{name} (not claimed, no σ)"),
            )
        } else {
            let poly: Vec<(f64, f64)> = (0..n)
                .map(|i| (t[i], up[i].min(y1).max(y0)))
                .chain((0..n).rev().map(|i| (t[i], lo[i].min(y1).max(y0))))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.12).filled())))
                .map_err(de)?;
            (c.stroke_width(2), format!("{name} ±3σ"))
        };
        chart
            .draw_series(LineSeries::new((0..n).map(|i| (t[i], s.center[i])), style))
            .map_err(de)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    if let Some(tv) = first.truth {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, tv), (x1, tv)],
                8,
                5,
                RED.stroke_width(2),
            ))
            .map_err(de)?
            .label(if first.center_is_error {
                "zero error"
            } else {
                "truth"
            })
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Alignment plot of several methods (`--method all`), staged into `out`: the methods'
/// panels (same layout, as [`stage_alignment`]) overlaid, each estimate with its ±3σ band
/// in its own colour. `plots` pairs a method name with its data; one plot is
/// [`stage_alignment`].
pub fn stage_alignment_methods(
    out: &mut Outputs,
    path: &Path,
    title: &str,
    plots: &[(&str, &AlignPlot)],
) -> Result<(), CliError> {
    if plots
        .iter()
        .all(|(_, p)| p.t.is_empty() || p.panels.is_empty())
    {
        return Err(CliError::usage(
            "nothing to plot: the time history is empty",
        ));
    }
    let panels = plots.iter().map(|(_, p)| p.panels.len()).max().unwrap_or(0);
    let rows = panels.div_ceil(3);
    with_area!(out, path, ALIGN_SIZE, |root: &DrawingArea<_, Shift>| {
        let inner = titled(root, title)?;
        let cells = inner.split_evenly((rows, 3));
        for (j, cell) in cells.iter().enumerate().take(panels) {
            let items: Vec<(&str, &[f64], &Series)> = plots
                .iter()
                .filter_map(|(name, p)| p.panels.get(j).map(|s| (*name, p.t.as_slice(), s)))
                .collect();
            draw_methods_panel(cell, &items)?;
        }
        Ok(())
    })
}

fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawErr> {
    root.fill(&WHITE).map_err(de)?;
    root.titled(title, ("sans-serif", 24)).map_err(de)
}

/// Alignment plot, staged into `out`: attitude (or attitude error) and bias estimates
/// against time, each with ±3σ, truth when known. Three panels per row.
pub fn stage_alignment(out: &mut Outputs, path: &Path, data: &AlignPlot) -> Result<(), CliError> {
    if data.t.is_empty() || data.panels.is_empty() {
        return Err(CliError::usage(
            "nothing to plot: the time history is empty",
        ));
    }
    let rows = data.panels.len().div_ceil(3);
    with_area!(out, path, ALIGN_SIZE, |root: &DrawingArea<_, Shift>| {
        let inner = titled(root, &data.title)?;
        let cells = inner.split_evenly((rows, 3));
        for (cell, s) in cells.iter().zip(&data.panels) {
            draw_series_panel(cell, &data.t, s)?;
        }
        Ok(())
    })
}

fn draw_mc_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &[f64],
    c: &McComponent,
) -> Result<(), DrawErr> {
    let n = t.len().min(c.spread.len());
    let mut ys: Vec<f64> = c.spread[..n].to_vec();
    ys.extend(c.mean_sigma.iter().take(n));
    ys.extend(c.bound.iter().take(n));
    let (_, y1) = range_of(ys.iter());
    let (x0, x1) = range_of(t[..n].iter());
    let mut chart = ChartBuilder::on(area)
        .caption(&c.name, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..y1.max(1e-12))
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(format!("error σ ({})", c.unit))
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)?;
    chart
        .draw_series(LineSeries::new(
            (0..n).map(|i| (t[i], c.spread[i])),
            BLUE.stroke_width(2),
        ))
        .map_err(de)?
        .label("spread of the error (runs)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    if !c.mean_sigma.is_empty() {
        let m = n.min(c.mean_sigma.len());
        chart
            .draw_series(LineSeries::new(
                (0..m).map(|i| (t[i], c.mean_sigma[i])),
                GREEN.stroke_width(2),
            ))
            .map_err(de)?
            .label("mean filter σ")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], GREEN.stroke_width(2)));
    }
    if !c.bound.is_empty() {
        let m = n.min(c.bound.len());
        chart
            .draw_series(DashedLineSeries::new(
                (0..m).map(|i| (t[i], c.bound[i])).collect::<Vec<_>>(),
                8,
                5,
                RED.stroke_width(2),
            ))
            .map_err(de)?
            .label("white-noise bound")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(de)?;
    Ok(())
}

fn draw_nees_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &McPlot,
) -> Result<(), DrawErr> {
    let n = data.t.len().min(data.nees.len());
    let (lo, hi) = data.nees_band;
    let mut ys: Vec<f64> = data.nees[..n].to_vec();
    ys.extend([lo, hi, 0.0]);
    let (_, y1) = range_of(ys.iter());
    let (x0, x1) = range_of(data.t[..n].iter());
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("average NEES (dimension {})", data.nees_dof),
            ("sans-serif", 18),
        )
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("NEES (–)")
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)?;
    chart
        .draw_series(std::iter::once(Polygon::new(
            vec![(x0, lo), (x1, lo), (x1, hi), (x0, hi)],
            GREEN.mix(0.15).filled(),
        )))
        .map_err(de)?
        .label("χ² band")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], GREEN.mix(0.15).filled()));
    chart
        .draw_series(LineSeries::new(
            (0..n).map(|i| (data.t[i], data.nees[i])),
            BLUE.stroke_width(2),
        ))
        .map_err(de)?
        .label("average NEES")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Monte-Carlo plot: per-component error spread against time beside the mean filter σ and
/// the white-noise bound, plus the average-NEES trace with its χ² band (last panel).
pub fn plot_monte_carlo(path: &Path, data: &McPlot) -> Result<(), CliError> {
    write_one(|o| stage_monte_carlo(o, path, data))
}

/// [`plot_monte_carlo`] staged into `out`.
pub fn stage_monte_carlo(out: &mut Outputs, path: &Path, data: &McPlot) -> Result<(), CliError> {
    if data.t.is_empty() {
        return Err(CliError::usage("nothing to plot: the time axis is empty"));
    }
    let panels = data.components.len() + 1;
    let rows = panels.div_ceil(3);
    with_area!(out, path, MC_SIZE, |root: &DrawingArea<_, Shift>| {
        let inner = titled(root, &data.title)?;
        let cells = inner.split_evenly((rows, 3));
        for (cell, c) in cells.iter().zip(&data.components) {
            draw_mc_panel(cell, &data.t, c)?;
        }
        if let Some(cell) = cells.get(data.components.len()) {
            draw_nees_panel(cell, data)?;
        }
        Ok(())
    })
}

fn draw_allan_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    unit: &str,
    curves: &[AllanSeries],
) -> Result<(), DrawErr> {
    let taus = curves
        .iter()
        .flat_map(|c| c.tau.iter())
        .filter(|v| **v > 0.0);
    let (t0, t1) = taus.fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    let devs = curves
        .iter()
        .flat_map(|c| c.adev.iter())
        .filter(|v| **v > 0.0);
    let (d0, d1) = devs.fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if !(t0.is_finite() && d0.is_finite() && t1 > 0.0 && d1 > 0.0) {
        return Err("no positive Allan-deviation points to plot".into());
    }
    let (t1, d0, d1) = (t1.max(t0 * 10.0), d0 / 1.5, (d1 * 1.5).max(d0 * 10.0));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((t0..t1).log_scale(), (d0..d1).log_scale())
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("averaging time τ (s)")
        .y_desc(format!("Allan deviation σ(τ) ({unit})"))
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| sig3(*v))
        .y_label_formatter(&|v| sig3(*v))
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)?;
    for (k, c) in curves.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f64, f64)> = c
            .tau
            .iter()
            .zip(&c.adev)
            .filter(|(t, d)| **t > 0.0 && **d > 0.0)
            .map(|(t, d)| (*t, *d))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(de)?
            .label(format!("{} axis", c.name))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
            .map_err(de)?;
        if let Some(nw) = c.white {
            let line: Vec<(f64, f64)> = [t0, t1].iter().map(|&t| (t, nw / t.sqrt())).collect();
            chart
                .draw_series(DashedLineSeries::new(
                    line,
                    6,
                    4,
                    color.mix(0.7).stroke_width(1),
                ))
                .map_err(de)?
                .label(format!(
                    "{} fit: {} (slope −1/2)",
                    c.name,
                    c.white_label
                        .clone()
                        .unwrap_or_else(|| format!("N = {}", sig3(nw)))
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.mix(0.7)));
        }
        if let Some(kk) = c.random_walk {
            let line: Vec<(f64, f64)> = [t0, t1]
                .iter()
                .map(|&t| (t, kk * (t / 3.0).sqrt()))
                .collect();
            chart
                .draw_series(DashedLineSeries::new(
                    line,
                    2,
                    4,
                    color.mix(0.7).stroke_width(1),
                ))
                .map_err(de)?
                .label(format!(
                    "{} fit: {} (slope +1/2)",
                    c.name,
                    c.random_walk_label
                        .clone()
                        .unwrap_or_else(|| format!("K = {}", sig3(kk)))
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.mix(0.7)));
        }
        if let Some((floor, tau)) = c.floor {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (tau, floor),
                    7,
                    color.filled(),
                )))
                .map_err(de)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Three significant digits.
pub fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    let dec = (2 - mag).max(0) as usize;
    format!("{x:.dec$}")
}

/// Allan plot, staged into `out`: log-log deviation per axis with the fitted −1/2 and
/// +1/2 lines (dashed) and the bias-instability floor (triangle); gyro and accelerometer
/// side by side.
pub fn stage_allan(out: &mut Outputs, path: &Path, data: &AllanPlot) -> Result<(), CliError> {
    with_area!(out, path, ALLAN_SIZE, |root: &DrawingArea<_, Shift>| {
        let inner = titled(root, &data.title)?;
        let cells = inner.split_evenly((1, 2));
        draw_allan_panel(&cells[0], "gyroscopes", &data.gyro_unit, &data.gyro)?;
        draw_allan_panel(&cells[1], "accelerometers", &data.accel_unit, &data.accel)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig3_keeps_three_significant_digits() {
        assert_eq!(sig3(0.012345), "0.0123");
        assert_eq!(sig3(123.45), "123");
        assert_eq!(sig3(1.2345), "1.23");
    }

    #[test]
    fn monte_carlo_plot_is_a_png_of_the_stated_size() {
        let dir = tempfile::TempDir::new().unwrap();
        let t: Vec<f64> = (1..=50).map(f64::from).collect();
        let comp = |name: &str| McComponent {
            name: name.into(),
            unit: "µg".into(),
            spread: t.iter().map(|x| 30.0 / x.sqrt()).collect(),
            mean_sigma: t.iter().map(|x| 29.0 / x.sqrt()).collect(),
            bound: t.iter().map(|x| 28.0 / x.sqrt()).collect(),
        };
        let data = McPlot {
            title: "test — 50 runs".into(),
            t: t.clone(),
            components: vec![comp("accel bias x"), comp("accel bias y")],
            nees: t.iter().map(|x| 6.0 + (x * 0.3).sin()).collect(),
            nees_band: (5.3, 6.8),
            nees_dof: 6.0,
        };
        let p = dir.path().join("mc.png");
        plot_monte_carlo(&p, &data).unwrap();
        let b = std::fs::read(&p).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n");
        let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
        let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
        assert_eq!((w, h), MC_SIZE);
        let svg = dir.path().join("mc.svg");
        plot_monte_carlo(&svg, &data).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"));
        // Only the two plots are left (no temporary files).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // A bad extension is refused and writes nothing.
        assert!(plot_monte_carlo(&dir.path().join("mc.bmp"), &data).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn range_pads_and_survives_constant_data() {
        let (a, b) = range_of([1.0, 1.0].iter());
        assert!(a < 1.0 && b > 1.0);
        let (a, b) = range_of([f64::NAN].iter());
        assert_eq!((a, b), (-1.0, 1.0));
    }
}
