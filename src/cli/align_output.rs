//! Output of `taraz align`: the text report, the JSON document and the time-history plot,
//! formatted from `taraz_align::report::MethodReport` (SI inside; degrees, µg and °/h
//! here only).

use std::path::Path;

use nalgebra::Matrix3;
use serde_json::{json, Value};
use taraz_align::policy::{DataNoise, GradeEstimate, NoiseOrigin};
use taraz_align::report::{euler_sigma, MethodReport, Reason};
use taraz_align::AlignWarning;
use taraz_align::{AlignError, Method};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_sins::Attitude;

use super::align::AlignArgs;
use super::cli_error::CliError;
use super::plot::{self, AlignPlot, Series};

/// Truth of a simulated log (what `taraz simulate --truth` writes).
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// Roll, pitch, yaw, degrees.
    pub attitude_deg: [f64; 3],
    /// Accelerometer bias, µg (body).
    pub accel_bias_ug: [f64; 3],
    /// Gyro bias, °/h (body).
    pub gyro_bias_deg_h: [f64; 3],
}

impl Truth {
    /// Reads a truth JSON file.
    pub fn load(path: &Path) -> Result<Truth, CliError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::usage(format!("cannot read {name}: {e}")))?;
        let v: Value = serde_json::from_str(&text)
            .map_err(|e| CliError::usage(format!("{name}: not valid JSON: {e}")))?;
        let arr = |key: &str| -> Result<[f64; 3], CliError> {
            let a = v[key].as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                CliError::usage(format!("{name}: '{key}' must be an array of 3 numbers"))
            })?;
            let mut out = [0.0; 3];
            for (o, x) in out.iter_mut().zip(a) {
                *o = x
                    .as_f64()
                    .ok_or_else(|| CliError::usage(format!("{name}: '{key}' must hold numbers")))?;
            }
            Ok(out)
        };
        let att = &v["attitude_deg"];
        let get = |k: &str| {
            att[k].as_f64().ok_or_else(|| {
                CliError::usage(format!("{name}: 'attitude_deg.{k}' must be a number"))
            })
        };
        Ok(Truth {
            attitude_deg: [get("roll")?, get("pitch")?, get("heading")?],
            accel_bias_ug: arr("accel_bias_ug")?,
            gyro_bias_deg_h: arr("gyro_bias_deg_h")?,
        })
    }
}
/// What one method gave: its judged report, or why it failed.
pub type Outcome = (Method, Result<MethodReport, AlignError>);

/// Everything the report needs besides the methods' outcomes.
pub struct Context<'a> {
    /// The options.
    pub args: &'a AlignArgs,
    /// Log file name.
    pub source: String,
    /// First and last time stamp and sample count of the whole log.
    pub full_span: (f64, f64, usize),
    /// Sample rate, Hz.
    pub rate: f64,
    /// First and last time stamp of the span used.
    pub window: (f64, f64),
    /// The spans used, (start, stop) s.
    pub used: Vec<(f64, f64)>,
    /// Every quiet span the detector found, (start, stop) s (`--auto-window`).
    pub quiet: Vec<(f64, f64)>,
    /// Sanity-check warnings on the log.
    pub sanity: Vec<AlignWarning>,
    /// The grade the data look like.
    pub grade: GradeEstimate,
    /// Samples used.
    pub samples: usize,
    /// How the span was chosen.
    pub how: &'static str,
    /// Why these methods (`--method`, or what `auto` saw).
    pub why: String,
    /// White noise seen in the span.
    pub seen: DataNoise,
    /// Filter (ARW rad/√s, VRW m/s/√s).
    pub noise: (f64, f64),
    /// Which rule set the filter noise.
    pub origin: NoiseOrigin,
    /// Given attitude, degrees.
    pub known: Option<[f64; 3]>,
    /// Truth file contents.
    pub truth: Option<Truth>,
    /// Priors (m/s², rad/s).
    pub priors: (f64, f64),
}

fn noise_how(o: &NoiseOrigin) -> String {
    match o {
        NoiseOrigin::Grade(g) => format!("grade {}", g.name()),
        NoiseOrigin::Given => "given (--arw, --vrw)".into(),
        NoiseOrigin::Allan => "from the data (Allan deviation, largest axis)".into(),
        NoiseOrigin::SampleSigma => "from the data (sample σ·√dt, largest axis)".into(),
    }
}

fn arw_h(x: f64) -> f64 {
    x / DEG_PER_SQRT_H
}

fn vrw_h(x: f64) -> f64 {
    x / MPS_PER_SQRT_H
}

fn fmt_opt(v: Option<f64>, prec: usize) -> String {
    match v {
        Some(x) => format!("{x:.prec$}"),
        None => "—".into(),
    }
}

fn scaled(v: &[Option<f64>; 3], scale: f64) -> [Option<f64>; 3] {
    v.map(|x| x.map(|x| x / scale))
}

fn deg3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v[0] / DEG, v[1] / DEG, v[2] / DEG]
}

/// Prints the text report (failed methods with their reason).
pub fn print_report(ctx: &Context, outcomes: &[Outcome]) {
    let a = ctx.args;
    let mode = if ctx.known.is_some() {
        "known attitude (calibration)"
    } else {
        "unknown attitude (field alignment)"
    };
    println!("taraz align: {} — {mode}", ctx.source);
    println!(
        "  site: lat {:.6}°, lon {:.6}°, h {:.1} m",
        a.lat, a.lon, a.height
    );
    if let Some([r, p, y]) = ctx.known {
        println!(
            "  given attitude: roll {r}°, pitch {p}°, yaw {y}° (1σ {}°)",
            a.attitude_sigma
        );
    }
    println!(
        "  log: {} samples at {:.2} Hz, t = {:.3} .. {:.3} s",
        ctx.full_span.2, ctx.rate, ctx.full_span.0, ctx.full_span.1
    );
    println!(
        "  quiet span used: t = {:.3} .. {:.3} s ({:.1} s, {} samples; {})",
        ctx.window.0,
        ctx.window.1,
        ctx.samples as f64 / ctx.rate,
        ctx.samples,
        ctx.how
    );
    if !ctx.quiet.is_empty() {
        println!(
            "  quiet spans found ({}): {}",
            ctx.quiet.len(),
            spans_text(&ctx.quiet)
        );
    }
    if ctx.used.len() > 1 {
        println!(
            "  spans used together ({}): {}",
            ctx.used.len(),
            spans_text(&ctx.used)
        );
    }
    println!("  methods: {}", ctx.why);
    let g = &ctx.grade;
    println!(
        "  grade estimated from the data: {} (noise: {}, ARW {:.4} °/√h, VRW {:.4} m/s/√h; bias: {}, gyro bias ≥ {} °/h)",
        g.grade.name(),
        g.by_noise.name(),
        arw_h(g.arw),
        vrw_h(g.vrw),
        g.by_bias.name(),
        plot::sig3(g.gyro_bias_floor / DEG_PER_H)
    );
    let (arw, vrw) = seen_noise(&ctx.seen);
    let show = |v: Option<f64>| v.map_or("unresolved".to_string(), |v| format!("{v:.4}"));
    println!(
        "  white noise seen in the data: ARW x {} y {} z {} °/√h; VRW x {} y {} z {} m/s/√h",
        show(arw[0]),
        show(arw[1]),
        show(arw[2]),
        show(vrw[0]),
        show(vrw[1]),
        show(vrw[2]),
    );
    if let Some(u) = &ctx.seen.unresolved {
        println!(
            "  (unresolved: a periodic component shapes the Allan curve up to τ = {} s and hides the white noise)",
            plot::sig3(u.tau)
        );
    }
    println!(
        "  filter noise: ARW {:.4} °/√h, VRW {:.4} m/s/√h ({}); priors: accel bias {} µg, gyro bias {} °/h",
        arw_h(ctx.noise.0),
        vrw_h(ctx.noise.1),
        noise_how(&ctx.origin),
        plot::sig3(ctx.priors.0 / MICRO_G),
        plot::sig3(ctx.priors.1 / DEG_PER_H)
    );
    for w in &ctx.sanity {
        println!("  warning [{}]: {}", w.code, w.message);
    }
    for (m, out) in outcomes {
        println!();
        println!("[{}]", m.name());
        let r = match out {
            Ok(r) => r,
            Err(e) => {
                println!("  failed: {e}");
                continue;
            }
        };
        let att = r.attitude();
        let sig = deg3(&r.euler_sigma);
        let claimed = r.attitude_sigma();
        for (i, name) in ["roll", "pitch", "heading"].iter().enumerate() {
            match (att[i], claimed[i]) {
                (Some(v), Some(_)) => {
                    let est = format!("{:>12.5}°", v / DEG);
                    println!("  {name:<8} {est}  ± {:.5}° (1σ)", sig[i]);
                }
                // not claimed: no value and no σ (taraz_align::report, one rule for every method)
                _ => {
                    let what = match r.heading_unclaimed() {
                        Some(Reason::Unreliable) => "unreliable, not claimed; see the warnings",
                        _ => "unknown, not claimed; see observability",
                    };
                    println!(
                        "  {name:<8} {:>12} ({what}; raw {:.2}°)",
                        "—",
                        r.euler[i] / DEG
                    );
                }
            }
        }
        if r.accel_bias_sigma.iter().any(Option::is_some) {
            let (ab, abs) = (
                scaled(&r.accel_bias, MICRO_G),
                scaled(&r.accel_bias_sigma, MICRO_G),
            );
            let (gb, gbs) = (
                scaled(&r.gyro_bias, DEG_PER_H),
                scaled(&r.gyro_bias_sigma, DEG_PER_H),
            );
            for (i, ax) in ["x", "y", "z"].iter().enumerate() {
                let (v, s) = (fmt_opt(ab[i], 2), fmt_opt(abs[i], 2));
                println!("  accel bias {ax}: {v:>10} µg  ± {s} µg");
            }
            for (i, ax) in ["x", "y", "z"].iter().enumerate() {
                let (v, s) = (fmt_opt(gb[i], 4), fmt_opt(gbs[i], 4));
                println!("  gyro bias {ax}:  {v:>10} °/h ± {s} °/h");
            }
        }
        println!("  observability:");
        for v in &r.verdicts {
            println!("    {}: {}", v.component.name(), v.reason);
        }
        if let Some(d) = &r.diagnostics {
            println!(
                "  filter: {} updates, mean NIS {:.3} (dof {}; 99.9 % band [{:.2}, {:.2}]), innovation lag-1 autocorrelation {:.3} (white: |ρ| < {:.3})",
                d.updates,
                d.nis_mean,
                d.nis_dof,
                d.consistency.nis_band.0,
                d.consistency.nis_band.1,
                d.consistency.whiteness_lag1,
                d.consistency.whiteness_bound()
            );
        }
        for w in &r.warnings {
            println!("  warning [{}]: {}", w.code, w.message);
        }
        if let Some(t) = &ctx.truth {
            let e = errors_against(r, t);
            println!(
                "  against the truth: attitude error [{}]°, accel bias error [{}] µg, gyro bias error [{}] °/h",
                join_opt(&e.0, 5),
                join_opt(&e.1, 2),
                join_opt(&e.2, 4)
            );
        }
    }
}

fn spans_text(spans: &[(f64, f64)]) -> String {
    spans
        .iter()
        .map(|(a, b)| format!("{a:.2} .. {b:.2} s ({:.1} s)", b - a))
        .collect::<Vec<_>>()
        .join(", ")
}

fn join_opt(v: &[Option<f64>; 3], prec: usize) -> String {
    v.iter()
        .map(|x| fmt_opt(*x, prec))
        .collect::<Vec<_>>()
        .join(", ")
}

fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

type Errors = ([Option<f64>; 3], [Option<f64>; 3], [Option<f64>; 3]);

fn errors_against(r: &MethodReport, t: &Truth) -> Errors {
    let att = r.attitude();
    let (ab, gb) = (
        scaled(&r.accel_bias, MICRO_G),
        scaled(&r.gyro_bias, DEG_PER_H),
    );
    let mut e: Errors = ([None; 3], [None; 3], [None; 3]);
    for i in 0..3 {
        e.0[i] = att[i].map(|v| wrap_deg(v / DEG - t.attitude_deg[i]));
        e.1[i] = ab[i].map(|v| v - t.accel_bias_ug[i]);
        e.2[i] = gb[i].map(|v| v - t.gyro_bias_deg_h[i]);
    }
    e
}

fn method_json(r: &MethodReport, truth: Option<&Truth>) -> Value {
    let mut obs = serde_json::Map::new();
    for v in &r.verdicts {
        obs.insert(
            v.component.name().replace(' ', "_"),
            json!({ "observable": v.observable, "reason": v.reason.to_string() }),
        );
    }
    let att = r.attitude().map(|x| x.map(|v| v / DEG));
    let sig = r.attitude_sigma().map(|x| x.map(|v| v / DEG));
    let mut out = json!({
        "method": r.method.name(),
        "attitude_deg": { "roll": att[0], "pitch": att[1], "heading": att[2] },
        "attitude_sigma_deg": { "roll": sig[0], "pitch": sig[1], "heading": sig[2] },
        "heading_raw_deg": r.euler[2] / DEG,
        "heading_unknown_reason": r.heading_unclaimed().map(|x| x.to_string()),
        "accel_bias_ug": scaled(&r.accel_bias, MICRO_G),
        "accel_bias_ug_sigma": scaled(&r.accel_bias_sigma, MICRO_G),
        "gyro_bias_deg_h": scaled(&r.gyro_bias, DEG_PER_H),
        "gyro_bias_deg_h_sigma": scaled(&r.gyro_bias_sigma, DEG_PER_H),
        "observability": Value::Object(obs),
    });
    if let Some(d) = &r.diagnostics {
        let c = &d.consistency;
        out["filter"] = json!({
            "updates": d.updates, "nis_mean": d.nis_mean, "nis_dof": d.nis_dof,
            "nis_band": [c.nis_band.0, c.nis_band.1],
            "innovation_lag1": c.whiteness_lag1,
            "innovation_lag1_bound": c.whiteness_bound(),
        });
    }
    out["warnings"] = Value::Array(
        r.warnings
            .iter()
            .map(|w| json!({ "code": w.code, "message": w.message }))
            .collect(),
    );
    if !r.positions.is_empty() {
        // two-/multi-position methods: the attitude of each static position
        out["positions"] = r
            .positions
            .iter()
            .map(|p| {
                let e = deg3(&p.attitude.euler());
                let s = deg3(&euler_sigma(&p.attitude.attitude, &p.attitude.cov));
                json!({
                    "span_s": [p.span.0, p.span.1],
                    "attitude_deg": { "roll": e[0], "pitch": e[1], "heading": e[2] },
                    "attitude_sigma_deg": { "roll": s[0], "pitch": s[1], "heading": s[2] },
                })
            })
            .collect();
    }
    if let Some(t) = truth {
        let e = errors_against(r, t);
        out["error_against_truth"] = json!({
            "attitude_deg": e.0, "accel_bias_ug": e.1, "gyro_bias_deg_h": e.2,
        });
    }
    out
}

/// The white noise seen per axis (ARW °/√h, VRW m/s/√h); `None` where a periodic
/// component hides it (the σ·√dt fallback there is the vibration, not white noise).
fn seen_noise(s: &DataNoise) -> ([Option<f64>; 3], [Option<f64>; 3]) {
    let hidden = s
        .unresolved
        .map_or(([false; 3], [false; 3]), |u| (u.gyro, u.accel));
    (
        std::array::from_fn(|k| (!hidden.0[k]).then(|| arw_h(s.arw[k]))),
        std::array::from_fn(|k| (!hidden.1[k]).then(|| vrw_h(s.vrw[k]))),
    )
}

/// The JSON document: the last successful filter method's (else the first successful)
/// report at the top level, the settings, and every method under `methods` (a failed one
/// as `{ "method", "error" }`).
pub fn to_json(ctx: &Context, outcomes: &[Outcome]) -> Value {
    let a = ctx.args;
    let s = &ctx.seen;
    let settings = json!({
        "log": ctx.source,
        "format": format!("{:?}", a.input.format).to_lowercase(),
        "columns": a.input.columns,
        "gyro_units": a.input.gyro_units,
        "accel_units": a.input.accel_units,
        "angle_units": a.input.angle_units,
        "increments": a.input.increments,
        "axes": a.input.axes,
        "lat_deg": a.lat, "lon_deg": a.lon, "height_m": a.height,
        "method": a.method,
        "mode": if ctx.known.is_some() { "known-attitude" } else { "unknown-attitude" },
        "attitude_given_deg": ctx.known,
        "attitude_sigma_deg": ctx.known.map(|_| a.attitude_sigma),
        "noise": noise_how(&ctx.origin),
        "filter_arw_deg_sqrt_h": arw_h(ctx.noise.0),
        "filter_vrw_m_s_sqrt_h": vrw_h(ctx.noise.1),
        "prior_accel_bias_ug": ctx.priors.0 / MICRO_G,
        "prior_gyro_bias_deg_h": ctx.priors.1 / DEG_PER_H,
        "window": match a.window.len() {
            0 => Value::Null,
            1 => json!(a.window[0]),
            _ => json!(a.window),
        },
        "min_quiet_s": a.min_quiet,
        "grade": a.grade,
        "auto_window": a.auto_window,
        "span_selection": ctx.how,
        "method_selection": ctx.why,
    });
    let ok: Vec<&MethodReport> = outcomes
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .collect();
    let first = ok
        .iter()
        .rev()
        .find(|r| r.method != Method::Coarse)
        .or_else(|| ok.first());
    let mut top = match first {
        Some(r) => method_json(r, ctx.truth.as_ref()),
        None => json!({}),
    };
    top["settings"] = settings;
    // log-level warnings (sanity checks) first, then the top method's
    let mut warnings: Vec<Value> = ctx
        .sanity
        .iter()
        .map(|w| json!({ "code": w.code, "message": w.message }))
        .collect();
    if let Some(Value::Array(m)) = top.get("warnings") {
        warnings.extend(m.iter().cloned());
    }
    top["warnings"] = Value::Array(warnings);
    top["log_warnings"] = Value::Array(
        ctx.sanity
            .iter()
            .map(|w| json!({ "code": w.code, "message": w.message }))
            .collect(),
    );
    top["quiet_spans_s"] = json!(ctx.quiet.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>());
    top["spans_used_s"] = json!(ctx.used.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>());
    let g = &ctx.grade;
    top["grade_estimate"] = json!({
        "grade": g.grade.name(), "by_noise": g.by_noise.name(), "by_bias": g.by_bias.name(),
        "arw_deg_sqrt_h": arw_h(g.arw), "vrw_m_s_sqrt_h": vrw_h(g.vrw),
        "gyro_bias_floor_deg_h": g.gyro_bias_floor / DEG_PER_H,
        "accel_bias_floor_ug": g.accel_bias_floor / MICRO_G,
    });
    top["window_s"] = json!([ctx.window.0, ctx.window.1]);
    top["samples_used"] = json!(ctx.samples);
    top["log_span_s"] = json!([ctx.full_span.0, ctx.full_span.1]);
    top["log_samples"] = json!(ctx.full_span.2);
    top["rate_hz"] = json!(ctx.rate);
    let (arw, vrw) = seen_noise(s);
    top["white_noise_seen"] = json!({
        "arw_deg_sqrt_h": arw,
        "vrw_m_s_sqrt_h": vrw,
        "from_allan": s.from_allan,
        "unresolved_below_tau_s": s.unresolved.map(|u| u.tau),
    });
    if let Some(t) = &ctx.truth {
        top["truth"] = json!({
            "attitude_deg": t.attitude_deg, "accel_bias_ug": t.accel_bias_ug,
            "gyro_bias_deg_h": t.gyro_bias_deg_h,
        });
    }
    let mut all = serde_json::Map::new();
    for (m, out) in outcomes {
        let v = match out {
            Ok(r) => method_json(r, ctx.truth.as_ref()),
            Err(e) => json!({ "method": m.name(), "error": e.to_string() }),
        };
        all.insert(m.name().to_string(), v);
    }
    top["methods"] = Value::Object(all);
    top
}

/// Plot data of a report's history: attitude (or its error against the truth) and the
/// six biases with ±3σ, against the log's time stamps; the last point of every panel is
/// the printed estimate and σ (the filter's running σ before it).
pub fn plot_data(ctx: &Context, rep: &MethodReport) -> Result<AlignPlot, CliError> {
    let hist = rep.history.as_deref().unwrap_or(&[]);
    if hist.is_empty() {
        return Err(CliError::usage(
            "--plot: the filter recorded no history (log shorter than one update interval)",
        ));
    }
    // absolute time: the log's time stamps (history rows count from the span's start)
    let t: Vec<f64> = hist.iter().map(|h| ctx.window.0 + h.t).collect();
    let truth = ctx.truth.as_ref();
    let mut panels = Vec::new();
    for (i, name) in ["roll", "pitch", "heading"].iter().enumerate() {
        let (values, unit, label, scale) = match truth {
            Some(tr) => (
                hist.iter()
                    .map(|h| wrap_deg(h.euler[i] / DEG - tr.attitude_deg[i]) * 3600.0)
                    .collect::<Vec<_>>(),
                "arcsec",
                format!("{name} error"),
                3600.0,
            ),
            None => (
                hist.iter().map(|h| h.euler[i] / DEG).collect(),
                "deg",
                name.to_string(),
                1.0,
            ),
        };
        // ε (NED) σ mapped to Euler σ through the Jacobian at each row's attitude.
        let sigma: Vec<f64> = hist
            .iter()
            .map(|h| {
                let cov =
                    Matrix3::from_diagonal(&h.attitude_sigma.component_mul(&h.attitude_sigma));
                let a = Attitude::from_euler(h.euler[0], h.euler[1], h.euler[2]);
                euler_sigma(&a, &cov)[i] / DEG * scale
            })
            .collect();
        let mut s = Series {
            title: label,
            unit: unit.into(),
            center: values,
            sigma,
            truth: truth.map(|_| 0.0),
            center_is_error: truth.is_some(),
            // the report's claim: an unclaimed heading gets no band and no printed end
            not_claimed: rep.attitude_sigma()[i].is_none().then(|| {
                rep.heading_unclaimed()
                    .map_or(String::new(), |r| r.to_string())
            }),
        };
        // the band ends at the printed value and σ (the result's full covariance)
        if let (Some(v), Some(sd)) = (rep.attitude()[i], rep.attitude_sigma()[i]) {
            let end = match truth {
                Some(tr) => wrap_deg(v / DEG - tr.attitude_deg[i]) * 3600.0,
                None => v / DEG,
            };
            plot::end_at(&mut s, Some(end), sd / DEG * scale);
        }
        panels.push(s);
    }
    for k in 0..6 {
        let (scale, unit, tv, kind) = if k < 3 {
            (
                MICRO_G,
                "µg",
                truth.map(|t| t.accel_bias_ug[k]),
                "accel bias",
            )
        } else {
            (
                DEG_PER_H,
                "°/h",
                truth.map(|t| t.gyro_bias_deg_h[k - 3]),
                "gyro bias",
            )
        };
        let mut s = Series {
            title: format!("{kind} {}", ["x", "y", "z"][k % 3]),
            unit: unit.into(),
            center: hist.iter().map(|h| h.bias[k] / scale).collect(),
            sigma: hist.iter().map(|h| h.bias_sigma[k] / scale).collect(),
            truth: tv,
            center_is_error: false,
            not_claimed: None,
        };
        let (b, bs) = if k < 3 {
            (rep.accel_bias[k], rep.accel_bias_sigma[k])
        } else {
            (rep.gyro_bias[k - 3], rep.gyro_bias_sigma[k - 3])
        };
        if let Some(bs) = bs {
            plot::end_at(&mut s, b.map(|v| v / scale), bs / scale);
        }
        panels.push(s);
    }
    let name = Path::new(&ctx.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| ctx.source.clone());
    let mode = if ctx.known.is_some() {
        "known attitude"
    } else {
        "unknown attitude"
    };
    Ok(AlignPlot {
        title: format!("{name} — {} method, {mode}", rep.method.name()),
        t,
        panels,
    })
}

#[cfg(test)]
mod plot_tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        a: AlignArgs,
    }

    /// The plot's band ends at the printed σ (attitude in the truth's arcsec and in
    /// degrees, biases in µg and °/h) and at the printed estimate; time is absolute.
    /// The history's own last σ differs (diagonal-only ε covariance, the proposed
    /// method's reported covariance), which is what this guards.
    #[test]
    fn plot_band_ends_at_the_printed_sigma() {
        let args = Wrap::parse_from([
            "x", "log.csv", "--lat", "34.35", "--lon", "58.68", "--height", "1000",
        ])
        .a;
        let known = taraz_scenario::Scenario::paper().mode;
        for (mode, method) in [
            (
                taraz_scenario::ScenarioMode::UnknownAttitude,
                Method::Traditional,
            ),
            (
                taraz_scenario::ScenarioMode::UnknownAttitude,
                Method::Proposed,
            ),
            (known, Method::Traditional),
            (known, Method::Proposed),
        ] {
            let mut s = taraz_scenario::Scenario::paper();
            s.duration = 30.0;
            s.rate_hz = 20.0;
            s.mode = mode;
            let mut cfg = s.config(1);
            cfg.record_history = true;
            let r = taraz_align::align(s.stream(1).unwrap(), &cfg, method).unwrap();
            let rep = MethodReport::new(&r, &cfg);
            for truth in [
                None,
                Some(Truth {
                    attitude_deg: [1.0, -2.0, 30.0],
                    accel_bias_ug: [250.0, -200.0, -250.0],
                    gyro_bias_deg_h: [2.0, 1.5, 2.5],
                }),
            ] {
                let arcsec = truth.is_some();
                let true_att = truth.as_ref().map(|t| t.attitude_deg);
                let ctx = Context {
                    args: &args,
                    source: "log.csv".into(),
                    full_span: (100.0, 130.0, 601),
                    rate: 20.0,
                    window: (100.0, 130.0),
                    used: vec![(100.0, 130.0)],
                    quiet: Vec::new(),
                    sanity: Vec::new(),
                    grade: GradeEstimate {
                        grade: taraz_imu::Grade::Tactical,
                        by_noise: taraz_imu::Grade::Tactical,
                        by_bias: taraz_imu::Grade::Tactical,
                        arw: 0.0,
                        vrw: 0.0,
                        gyro_bias_floor: 0.0,
                        accel_bias_floor: 0.0,
                    },
                    samples: 601,
                    how: "whole log",
                    why: String::new(),
                    seen: DataNoise {
                        arw: [0.0; 3],
                        vrw: [0.0; 3],
                        from_allan: true,
                        unresolved: None,
                    },
                    noise: (0.0, 0.0),
                    origin: NoiseOrigin::Given,
                    known: matches!(mode, taraz_scenario::ScenarioMode::KnownAttitude { .. })
                        .then_some([1.0, -2.0, 30.0]),
                    truth,
                    priors: (cfg.priors.accel_bias, cfg.priors.gyro_bias),
                };
                let p = plot_data(&ctx, &rep).unwrap();
                // absolute time: the window's start plus the history's offsets
                let h = rep.history.as_ref().unwrap();
                assert_eq!(p.t[0], 100.0 + h[0].t);
                let k = if arcsec { 3600.0 } else { 1.0 };
                // the unknown mode over 30 s leaves the heading σ far above 10°: not
                // claimed, so its panel must have no ±3σ band and no printed end value
                let unknown = matches!(mode, taraz_scenario::ScenarioMode::UnknownAttitude);
                assert_eq!(rep.attitude_sigma()[2].is_none(), unknown, "{method:?}");
                for i in 0..3 {
                    let s = &p.panels[i];
                    if rep.attitude_sigma()[i].is_none() {
                        let (up, lo) = plot::band(s);
                        assert!(up.is_empty() && lo.is_empty(), "{method:?} {i}: band drawn");
                        // the legend's reason is the JSON's heading_unknown_reason
                        let reason = rep.heading_unclaimed().map(|r| r.to_string());
                        assert_eq!(s.not_claimed, reason, "{method:?} {i}");
                        assert!(reason.is_some_and(|r| r.contains("heading σ")));
                        // the trace ends at the filter's own last value, not a printed one
                        let raw = h.last().unwrap().euler[i] / DEG;
                        let raw = match true_att {
                            Some(tr) => wrap_deg(raw - tr[i]) * 3600.0,
                            None => raw,
                        };
                        assert_eq!(*s.center.last().unwrap(), raw, "{method:?} {i}");
                        continue;
                    }
                    assert!(s.not_claimed.is_none(), "{method:?} {i}");
                    let printed = rep.euler_sigma[i] / DEG * k;
                    let (up, _) = plot::band(s);
                    let half = up.last().unwrap()
                        - if s.center_is_error {
                            0.0
                        } else {
                            *s.center.last().unwrap()
                        };
                    assert!(
                        (half - 3.0 * printed).abs() <= 1e-9 * printed,
                        "{method:?} {i}: {half} vs 3×{printed}"
                    );
                }
                for c in 0..6 {
                    let (sig, scale) = if c < 3 {
                        (rep.accel_bias_sigma[c], MICRO_G)
                    } else {
                        (rep.gyro_bias_sigma[c - 3], DEG_PER_H)
                    };
                    let s = &p.panels[3 + c];
                    let printed = sig.unwrap() / scale;
                    assert!(
                        (s.sigma.last().unwrap() - printed).abs() <= 1e-12 * printed,
                        "{method:?} bias {c}"
                    );
                    let est = if c < 3 {
                        rep.accel_bias[c]
                    } else {
                        rep.gyro_bias[c - 3]
                    };
                    if let Some(b) = est {
                        assert!(
                            (s.center.last().unwrap() - b / scale).abs()
                                <= 1e-9 * (b / scale).abs().max(1.0)
                        );
                    }
                }
            }
        }
    }
}
