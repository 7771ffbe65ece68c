//! Sanity checks of a log against the site and the options, before any alignment: user
//! mistakes (axes, units, time stamps, latitude sign, a wrong `--attitude`) that would
//! otherwise give a confident wrong answer.
//!
//! Each finding has a stable code and a sentence naming the fix. Where the answer would be
//! meaningless it is an error ([`AlignError::Implausible`]); otherwise a warning
//! ([`AlignWarning`]). Conventions: body FRD, navigation NED, so at rest the mean specific
//! force is `f̄ = C_nᵇ (0, 0, −g)` (f_z ≈ −g when level) and `ω̄·f̄ / (|ω̄||f̄|) = sin L`
//! for a good gyro (the Earth rate `(Ω cos L, 0, −Ω sin L)` against `(0, 0, −g)`).
//! Thresholds and their reasons: docs/real-logs.md.

use nalgebra::Vector3;
use taraz_earth::{Earth, Geodetic};
use taraz_imu::streaming::StreamSummary;
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MILLI_G};
use taraz_imu::{Grade, ImuLog};

use crate::config::Mode;
use crate::error::AlignError;
use crate::policy::{estimate_grade, estimate_grade_summary, GradeEstimate};
use crate::result::AlignWarning;

/// What the checks compare the log with.
#[derive(Debug, Clone, PartialEq)]
pub struct SanityContext {
    /// Site given by the user.
    pub position: Geodetic,
    /// Earth model.
    pub earth: Earth,
    /// Alignment mode (a known attitude is checked against the accelerometers).
    pub mode: Mode,
    /// Accelerometer-bias prior 1σ the filter will use, m/s² (tilt tolerance).
    pub prior_accel_bias: f64,
}

/// Plausible IMU sample rates (Hz) when judging time-stamp units: 5 Hz .. 100 kHz.
const RATE_RANGE: (f64, f64) = (5.0, 1.0e5);

/// Relative tolerance on |ω̄|/Ω when matching a unit factor (deg/s read as rad/s, ...).
const UNIT_TOLERANCE: f64 = 0.15;

/// Runs every check on `log`: `Err` with the first error-level finding, else the
/// warnings (possibly none).
pub fn check_log(log: &ImuLog, ctx: &SanityContext) -> Result<Vec<AlignWarning>, AlignError> {
    time_units(log)?;
    let (Some(w), Some(f)) = (log.mean_gyro(), log.mean_accel()) else {
        return Ok(Vec::new());
    };
    let g = ctx.earth.gravity(ctx.position.lat, ctx.position.height);
    let grade = estimate_grade(log, ctx.earth.omega_ie, g);
    checks_from(&w, &f, log.dt, log.len(), log.duration(), &grade, ctx)
}

/// [`check_log`] from a one-pass [`StreamSummary`] of the log (interval `dt`, s): the
/// same findings (means, first-difference noise and grade are bit-identical).
pub fn check_summary(
    summary: &StreamSummary,
    dt: f64,
    ctx: &SanityContext,
) -> Result<Vec<AlignWarning>, AlignError> {
    let (n, duration) = (
        summary.len(),
        summary.total().map_or(0.0, |t| t.t[1] - t.t[0] + dt),
    );
    time_units_of(dt, duration, n)?;
    let Some((w, f)) = summary.means() else {
        return Ok(Vec::new());
    };
    let g = ctx.earth.gravity(ctx.position.lat, ctx.position.height);
    let grade = estimate_grade_summary(summary, dt, ctx.earth.omega_ie, g);
    checks_from(&w, &f, dt, n, duration, &grade, ctx)
}

fn checks_from(
    w: &Vector3<f64>,
    f: &Vector3<f64>,
    dt: f64,
    n: usize,
    duration: f64,
    grade: &GradeEstimate,
    ctx: &SanityContext,
) -> Result<Vec<AlignWarning>, AlignError> {
    let mut out = Vec::new();
    let g = ctx.earth.gravity(ctx.position.lat, ctx.position.height);
    out.extend(gravity_magnitude(f.norm(), g, dt, n)?);
    out.extend(gravity_axis(f));
    out.extend(gyro_checks(w, f, ctx, grade, duration)?);
    if let Mode::KnownAttitude { reference, sigma } = &ctx.mode {
        attitude_tilt(f, reference, *sigma, ctx.prior_accel_bias, g)?;
    }
    Ok(out)
}

fn implausible(code: &'static str, message: String) -> AlignError {
    AlignError::Implausible { code, message }
}

/// Time stamps in ms, µs or ns: a nominal interval giving < 5 Hz while the same numbers
/// in a smaller unit give a plausible IMU rate (5 Hz .. 100 kHz).
pub fn time_units(log: &ImuLog) -> Result<(), AlignError> {
    time_units_of(log.dt, log.duration(), log.len())
}

fn time_units_of(dt: f64, duration: f64, n: usize) -> Result<(), AlignError> {
    if !(dt.is_finite() && dt > 0.0) || 1.0 / dt >= RATE_RANGE.0 {
        return Ok(());
    }
    for (unit, factor) in [
        ("milliseconds", 1e-3),
        ("microseconds", 1e-6),
        ("nanoseconds", 1e-9),
    ] {
        let rate = 1.0 / (dt * factor);
        if (RATE_RANGE.0..=RATE_RANGE.1).contains(&rate) {
            return Err(implausible(
                "time-units",
                format!(
                    "the time stamps give a {:.3} Hz log of {:.1} h ({} samples, interval {dt} s); \
                     an IMU is not sampled that slowly, and read as {unit} they give {rate:.1} Hz \
                     and {:.1} s: the time column is probably in {unit} — convert it to seconds \
                     (divide by {:.0})",
                    1.0 / dt,
                    duration / 3600.0,
                    n,
                    duration * factor,
                    1.0 / factor
                ),
            ));
        }
    }
    Ok(())
}

/// The unit mistake a ratio of |f̄| to gravity points at, if any.
fn accel_unit_hint(mean_f: f64, g: f64, dt: f64) -> &'static str {
    let near = |x: f64, target: f64, rel: f64| (x - target).abs() <= rel * target;
    if near(mean_f, 1.0, 0.1) {
        "the accelerometer is probably in g: read it with accel unit 'g' (--accel-units g)"
    } else if near(mean_f, 1000.0, 0.1) {
        "the accelerometer is probably in mg: convert it to m/s² (or g, then --accel-units g)"
    } else if near(mean_f, g * g, 0.1) {
        "the accelerometer is probably in m/s² but was read as g: use --accel-units m/s2"
    } else if near(mean_f, g * dt, 0.3) {
        "the columns look like velocity increments read as rates: use --increments"
    } else {
        "check the accelerometer units and columns (or the IMU is not at rest)"
    }
}

/// |f̄| (mean over `n` samples) against normal gravity g(L, h): an error beyond 5 %
/// (units, columns), a warning beyond 2.5 % (25 mg: above the bias repeatability of
/// industrial MEMS, 16 mg for the ADIS16488A preset — a scale-factor error or a wrong
/// --height).
pub fn gravity_magnitude(
    mean_f: f64,
    g: f64,
    dt: f64,
    n: usize,
) -> Result<Option<AlignWarning>, AlignError> {
    let rel = mean_f / g - 1.0;
    if !rel.is_finite() || rel.abs() > 0.05 {
        return Err(implausible(
            "gravity-magnitude",
            format!(
                "mean |f| over the {n} samples = {mean_f:.4} m/s² at rest, normal gravity \
                 here is {g:.4} m/s² ({:+.1} %): {}",
                100.0 * rel,
                accel_unit_hint(mean_f, g, dt)
            ),
        ));
    }
    Ok((rel.abs() > 0.025).then(|| AlignWarning {
        code: "gravity-magnitude",
        message: format!(
            "mean |f| = {mean_f:.4} m/s² differs from normal gravity {g:.4} m/s² by {:+.2} % \
             ({:+.1} mg): an accelerometer scale-factor error or bias of that size, or a wrong \
             --height/--lat; the accelerometer-bias prior covers it, calibrate for better",
            100.0 * rel,
            (mean_f - g) / MILLI_G
        ),
    }))
}

/// Gravity on +z: in FRD the accelerometers at rest read f_z ≈ −g; a mean f_z > 0 (and
/// most of |f̄|) means up-pointing z axes (RFU, FLU) or an IMU mounted upside down.
pub fn gravity_axis(f: &Vector3<f64>) -> Option<AlignWarning> {
    (f[2] > 0.5 * f.norm()).then(|| AlignWarning {
        code: "gravity-up",
        message: format!(
            "the mean specific force points along +z ({:.3} m/s² of {:.3}): in FRD body axes \
             z points down and reads −g at rest; the log's z axis probably points up — use \
             --axes rfu or --axes flu (if the IMU really is upside down, roll ≈ 180° is right)",
            f[2],
            f.norm()
        ),
    })
}

/// Latitude (rad) implied by the mean rates: `asin(ω̄·f̄ / (|ω̄||f̄|))` (NED/FRD: north
/// positive). Meaningful only when the gyro bias is small against the Earth rate.
pub fn implied_latitude(w: &Vector3<f64>, f: &Vector3<f64>) -> f64 {
    (w.dot(f) / (w.norm() * f.norm())).clamp(-1.0, 1.0).asin()
}

fn grade_bias(g: Grade) -> f64 {
    crate::policy::grade_bias_sigma(&g.spec().gyro)
}

/// The gyro checks: unit factors (|ω̄| a unit factor times Ω and pointing like the Earth
/// rate), a steady turn (|ω̄| far above what a gyro of this noise class has as a bias),
/// and the implied latitude against `--lat` when the gyro is good enough to tell.
fn gyro_checks(
    w: &Vector3<f64>,
    f: &Vector3<f64>,
    ctx: &SanityContext,
    grade: &GradeEstimate,
    duration: f64,
) -> Result<Vec<AlignWarning>, AlignError> {
    let omega = ctx.earth.omega_ie;
    let rate = w.norm();
    let lat = ctx.position.lat;
    let lat_d = implied_latitude(w, f);
    let ratio = rate / omega;
    // unit slips: the Earth rate's direction is kept, its size scaled by the factor
    for (factor, what, fix) in [
        (1.0 / DEG, "deg/s read as rad/s", "--gyro-units deg/s"),
        (DEG, "rad/s read as deg/s", "--gyro-units rad/s"),
        (3600.0, "deg/h read as deg/s", "--gyro-units deg/h"),
        (3600.0 / DEG, "deg/h read as rad/s", "--gyro-units deg/h"),
    ] {
        if (ratio / factor - 1.0).abs() <= UNIT_TOLERANCE && (lat_d - lat).abs() <= 10.0 * DEG {
            return Err(implausible(
                "gyro-units",
                format!(
                    "|mean ω| is {ratio:.1} × the Earth rate and points like it (implied latitude \
                     {:.1}°): the gyro is probably in {what} — use {fix}",
                    lat_d / DEG
                ),
            ));
        }
    }
    // a gyro whose noise is navigation or tactical grade has a bias of at most a few °/h
    let good = matches!(grade.by_noise, Grade::Navigation | Grade::Tactical);
    // the largest bias a gyro of this noise class plausibly has: navigation-class noise
    // (RLG, FOG) max(10 Ω, 100 σ_b) ≈ 150 °/h; tactical-class noise also covers high-end
    // MEMS (ARW ≈ 0.1 °/√h, initial bias up to ≈ 0.05-0.1 °/s): 1 °/s
    let bias_bound = match grade.by_noise {
        Grade::Navigation => (100.0 * grade_bias(Grade::Navigation)).max(10.0 * omega),
        _ => DEG,
    };
    if good && rate - omega > bias_bound {
        let turn = 360.0 / (rate / DEG);
        return Err(implausible(
            "rotating",
            format!(
                "the gyros read a steady {:.3} °/s ({:.0} °/h, {ratio:.0} × the Earth rate; one turn \
                 per {turn:.1} s) while their noise (ARW {:.4} °/√h) is that of a {} gyro, whose \
                 bias is far smaller: the IMU is turning (turntable, vehicle) — a moving base needs \
                 --method inertial (or check --gyro-units)",
                rate / DEG,
                rate / DEG_PER_H,
                grade.arw / DEG_PER_SQRT_H,
                grade.by_noise.name()
            ),
        ));
    }
    // implied latitude: error ≈ (|ω̄| − Ω, the grade's bias, the mean's noise) / Ω
    let noise = grade.arw / duration.max(1e-9).sqrt();
    let slack = ((rate - omega).abs() + 3.0 * grade_bias(grade.by_noise) + 3.0 * noise) / omega;
    let mut out = Vec::new();
    if !good || slack >= 0.5 {
        return Ok(out);
    }
    let tol = slack.asin() + 1.0 * DEG;
    if (lat_d - lat).abs() > tol {
        let hemisphere = lat_d * lat < 0.0 && (lat_d + lat).abs() <= tol;
        let msg = format!(
            "the data imply latitude {:.2}° (Earth-rate component along gravity, tolerance \
             ±{:.2}°), --lat says {:.4}°",
            lat_d / DEG,
            tol / DEG,
            lat / DEG
        );
        if hemisphere {
            return Err(implausible(
                "wrong-hemisphere",
                format!("{msg}: wrong hemisphere — use --lat {:.4}", -lat / DEG),
            ));
        }
        out.push(AlignWarning {
            code: "latitude-mismatch",
            message: format!("{msg}: check --lat and the gyro axes/units"),
        });
    }
    Ok(out)
}

/// A known attitude's gravity direction `C_nᵇ (0, 0, −1)` against the accelerometers':
/// an error beyond 5σ, σ = √(σ_att² + (σ_ba/g)²) per tilt axis.
pub fn attitude_tilt(
    f: &Vector3<f64>,
    reference: &nalgebra::Matrix3<f64>,
    sigma: f64,
    prior_accel_bias: f64,
    g: f64,
) -> Result<(), AlignError> {
    let expected = reference.transpose() * Vector3::new(0.0, 0.0, -1.0);
    let angle = f.angle(&expected);
    let s = (sigma * sigma + (prior_accel_bias / g).powi(2)).sqrt();
    if angle > 5.0 * s {
        let roll = (-f[1]).atan2(-f[2]);
        let pitch = f[0].atan2((f[1] * f[1] + f[2] * f[2]).sqrt());
        return Err(implausible(
            "attitude-tilt",
            format!(
                "the given --attitude tilts gravity {:.3}° away from what the accelerometers read \
                 ({:.0} σ; σ {:.4}° from --attitude-sigma and the accelerometer-bias prior): the \
                 accelerometers say roll {:.3}°, pitch {:.3}° — check --attitude and --axes, or \
                 raise --attitude-sigma / --prior-accel-bias",
                angle / DEG,
                angle / s,
                s / DEG,
                roll / DEG,
                pitch / DEG
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use taraz_imu::ImuSample;
    use taraz_sins::Attitude;

    const LAT: f64 = 34.246;

    fn ctx(mode: Mode) -> SanityContext {
        SanityContext {
            position: Geodetic::from_degrees(LAT, 58.0, 380.0),
            earth: Earth::default(),
            mode,
            prior_accel_bias: 2000.0 * taraz_imu::units::MICRO_G,
        }
    }

    /// Noise-free samples of an IMU at rest at `att` on the site (exact Earth rate and
    /// gravity), `n` samples at `dt`, with a gyro bias, then `map` applied.
    fn rest(att: &Attitude, n: usize, dt: f64, bias: Vector3<f64>) -> ImuLog {
        let c = ctx(Mode::UnknownAttitude);
        let (lat, h) = (c.position.lat, c.position.height);
        let om = c.earth.omega_ie;
        let wn = Vector3::new(om * lat.cos(), 0.0, -om * lat.sin());
        let fnav = Vector3::new(0.0, 0.0, -c.earth.gravity(lat, h));
        let cbn = att.c_b_n();
        let (w, f) = (cbn.transpose() * wn + bias, cbn.transpose() * fnav);
        // tiny deterministic dither so first differences see a nonzero white noise
        let samples = (0..n)
            .map(|k| {
                let d = if k % 2 == 0 { 1.0 } else { -1.0 };
                ImuSample::new(
                    k as f64 * dt,
                    w + Vector3::repeat(d * 1e-7),
                    f + Vector3::repeat(d * 1e-4),
                )
            })
            .collect();
        ImuLog::new(samples, dt).unwrap()
    }

    fn level() -> Attitude {
        Attitude::from_euler(0.36 * DEG, 0.92 * DEG, 90.66 * DEG)
    }

    fn code(e: AlignError) -> &'static str {
        match e {
            AlignError::Implausible { code, .. } => code,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_good_log_passes_clean() {
        let log = rest(&level(), 2000, 0.01, Vector3::zeros());
        assert_eq!(
            check_log(&log, &ctx(Mode::UnknownAttitude)).unwrap(),
            vec![]
        );
    }

    /// ms time stamps: 100 Hz data stamped in ms has dt = 10 "s".
    #[test]
    fn millisecond_stamps_are_an_error_naming_the_unit() {
        let mut log = rest(&level(), 300, 0.01, Vector3::zeros());
        for s in &mut log.samples {
            s.t *= 1000.0;
        }
        log.dt = 10.0;
        let e = check_log(&log, &ctx(Mode::UnknownAttitude)).unwrap_err();
        assert!(e.to_string().contains("milliseconds"), "{e}");
        assert_eq!(code(e), "time-units");
        log.dt = 1e4; // µs stamps of 100 Hz data
        assert!(time_units(&log)
            .unwrap_err()
            .to_string()
            .contains("microseconds"));
        log.dt = 0.1; // a genuine 10 Hz log is fine
        assert!(time_units(&log).is_ok());
    }

    #[test]
    fn gravity_on_plus_z_warns_with_the_axes_fix() {
        let flipped = Attitude::from_euler(180.0 * DEG, 0.0, 0.0);
        let log = rest(&flipped, 2000, 0.01, Vector3::zeros());
        let w = check_log(&log, &ctx(Mode::UnknownAttitude)).unwrap();
        let up = w
            .iter()
            .find(|w| w.code == "gravity-up")
            .expect("gravity-up");
        assert!(up.message.contains("--axes rfu"));
        // a level FRD log has f_z < 0: no warning
        assert!(gravity_axis(&Vector3::new(0.1, 0.0, -9.8)).is_none());
    }

    /// |f| in g: error naming --accel-units g; 3 % off: a warning; 2 % (an 18-mg MEMS
    /// bias): nothing.
    #[test]
    fn gravity_magnitude_names_the_units_or_scale_factor() {
        let g = 9.79;
        let e = gravity_magnitude(1.0, g, 0.01, 100).unwrap_err();
        assert!(e.to_string().contains("--accel-units g"), "{e}");
        let w = gravity_magnitude(g * 1.03, g, 0.01, 100).unwrap().unwrap();
        assert_eq!(w.code, "gravity-magnitude");
        assert!(w.message.contains("scale-factor"));
        assert!(gravity_magnitude(g * 1.02, g, 0.01, 100).unwrap().is_none());
    }

    /// deg/s read as rad/s: |ω̄| = 57.3 Ω along the Earth rate → error naming the flag.
    #[test]
    fn gyro_in_deg_s_read_as_rad_s_is_an_error() {
        let mut log = rest(&level(), 2000, 0.01, Vector3::zeros());
        for s in &mut log.samples {
            s.gyro /= DEG;
        }
        let e = check_log(&log, &ctx(Mode::UnknownAttitude)).unwrap_err();
        assert!(e.to_string().contains("--gyro-units deg/s"), "{e}");
        assert_eq!(code(e), "gyro-units");
    }

    /// The sign of --lat: good gyros tell the hemisphere.
    #[test]
    fn wrong_hemisphere_is_an_error_and_a_latitude_offset_a_warning() {
        let log = rest(&level(), 2000, 0.01, Vector3::zeros());
        let mut c = ctx(Mode::UnknownAttitude);
        c.position.lat = -c.position.lat;
        let e = check_log(&log, &c).unwrap_err();
        assert!(e.to_string().contains(&format!("--lat {:.4}", LAT)), "{e}");
        assert_eq!(code(e), "wrong-hemisphere");
        c.position.lat = (LAT - 20.0) * DEG;
        let w = check_log(&log, &c).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].code, "latitude-mismatch");
        // a MEMS-size gyro bias (1500 °/h): cannot tell, no finding
        let mut mems = rest(
            &level(),
            2000,
            0.01,
            Vector3::new(1500.0, -900.0, 400.0) * DEG_PER_H,
        );
        // MEMS white noise: ≈ 2 °/√h at 100 Hz is ≈ 6e-3 rad/s per sample
        for (k, s) in mems.samples.iter_mut().enumerate() {
            s.gyro += Vector3::repeat(if k % 2 == 0 { 5e-3 } else { -5e-3 });
        }
        c.position.lat = -LAT * DEG;
        assert!(check_log(&mems, &c).unwrap().is_empty());
    }

    /// A good (low-noise) gyro reading 10 °/s steady is turning, not biased.
    #[test]
    fn a_steady_turn_of_a_good_gyro_is_an_error_naming_inertial() {
        let log = rest(&level(), 2000, 0.01, Vector3::new(0.0, 0.0, 10.0 * DEG));
        let e = check_log(&log, &ctx(Mode::UnknownAttitude)).unwrap_err();
        assert!(e.to_string().contains("--method inertial"), "{e}");
        assert!(e.to_string().contains("36.0 s"), "{e}");
        assert_eq!(code(e), "rotating");
    }

    /// Tactical-class noise (≈ 0.05 °/√h: 1.45e-4 rad/s per sample at 100 Hz): a 0.1 °/s
    /// bias (high-end MEMS) is not a turn, 10 °/s is.
    #[test]
    fn a_tactical_noise_gyro_may_have_a_mems_bias_but_not_a_turn() {
        let dither = |log: &mut ImuLog| {
            for (k, s) in log.samples.iter_mut().enumerate() {
                s.gyro += Vector3::repeat(if k % 2 == 0 { 1.45e-4 } else { -1.45e-4 });
            }
        };
        let c = ctx(Mode::UnknownAttitude);
        let mut biased = rest(&level(), 2000, 0.01, Vector3::new(0.1, -0.05, 0.0) * DEG);
        dither(&mut biased);
        let g = c.earth.gravity(c.position.lat, c.position.height);
        assert_eq!(
            estimate_grade(&biased, c.earth.omega_ie, g).by_noise,
            Grade::Tactical
        );
        assert!(check_log(&biased, &c).is_ok());
        let mut turning = rest(&level(), 2000, 0.01, Vector3::new(0.0, 0.0, 10.0) * DEG);
        dither(&mut turning);
        assert_eq!(code(check_log(&turning, &c).unwrap_err()), "rotating");
    }

    /// `--attitude 180,0,0` on a level log: error; the true attitude passes.
    #[test]
    fn a_given_attitude_off_the_accelerometers_is_an_error() {
        let log = rest(&level(), 2000, 0.01, Vector3::zeros());
        let known = |a: &Attitude| Mode::KnownAttitude {
            reference: a.c_b_n(),
            sigma: 0.01 * DEG,
        };
        let wrong = Attitude::from_euler(180.0 * DEG, 0.0, 0.0);
        let e = check_log(&log, &ctx(known(&wrong))).unwrap_err();
        assert!(e.to_string().contains("roll 0.360"), "{e}");
        assert_eq!(code(e), "attitude-tilt");
        assert!(check_log(&log, &ctx(known(&level()))).is_ok());
        // 1° off with σ 0.01° and a 2 mg prior (σ ≈ 0.117°): 8.5 σ → refused
        let off = Attitude::from_euler(1.36 * DEG, 0.92 * DEG, 90.66 * DEG);
        assert!(check_log(&log, &ctx(known(&off))).is_err());
    }
}
