//! Static intervals, the threshold scan, the accelerometer and gyro fits.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use taraz_imu::detect::{detect_static, DetectorOptions, Interval, ThresholdSource, Thresholds};
use taraz_imu::ImuLog;

use crate::model::{Calibration, InputUnits, TriadCalibration};
use crate::nlls::{self, Residuals};
use crate::{CalibError, Sensor};

/// Accelerometer parameters in fit order: T₀₁, T₀₂, T₁₂, K₀, K₁, K₂, b₀, b₁, b₂.
pub const ACCEL_PARAMS: [&str; 9] = [
    "accel.misalignment[0][1]",
    "accel.misalignment[0][2]",
    "accel.misalignment[1][2]",
    "accel.scale[0]",
    "accel.scale[1]",
    "accel.scale[2]",
    "accel.bias[0]",
    "accel.bias[1]",
    "accel.bias[2]",
];

/// Gyro parameters in fit order: T₀₁, T₀₂, T₁₀, T₁₂, T₂₀, T₂₁, K₀, K₁, K₂.
pub const GYRO_PARAMS: [&str; 9] = [
    "gyro.misalignment[0][1]",
    "gyro.misalignment[0][2]",
    "gyro.misalignment[1][0]",
    "gyro.misalignment[1][2]",
    "gyro.misalignment[2][0]",
    "gyro.misalignment[2][1]",
    "gyro.scale[0]",
    "gyro.scale[1]",
    "gyro.scale[2]",
];

/// Entries (row, column) of T for the accelerometer and gyro misalignment parameters.
const ACCEL_T: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
const GYRO_T: [(usize, usize); 6] = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];

/// Options of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct CalibOptions {
    /// Local gravity (m/s²); see [`CalibOptions::at_site`]. A wrong g is a scale error of
    /// the same relative size.
    pub gravity: f64,
    /// Length of the initial static interval (s) at the start of the log: gives the gyro
    /// bias and the noise level the detector thresholds are multiples of. The first static
    /// interval found must start the log and reach at least `init_static − window` (the
    /// detector trims up to one window where the first turn begins). Default 10 s (Tedaldi
    /// et al. use 50 s).
    pub init_static: f64,
    /// Units of the log.
    pub units: InputUnits,
    /// Detector window (s), default 1 s.
    pub window: f64,
    /// Detector hop (s), default 0.25 s.
    pub hop: f64,
    /// Threshold multipliers scanned: a window is static when its Σ-axes accelerometer and
    /// gyro variances stay below k × their mean over the initial static interval. The k
    /// with the smallest accelerometer residual RMS is kept. Default 1.5, 2, 3, 4, 6, 8, 10.
    pub multipliers: Vec<f64>,
    /// Quiet intervals shorter than this (s) are not used (reported as rejected); default
    /// 1 s.
    pub min_interval: f64,
    /// Rank tolerance τ of the degeneracy check (relative singular value of the
    /// dimensionless design), default 0.02 (see `docs/calibration.md`).
    pub rank_tolerance: f64,
    /// Geodetic latitude (rad) for the Earth rate in the gyro fit: `Some` models
    /// ω_ie (vertical part from the gravity direction, horizontal part through a fitted
    /// north angle of the first pose); `None` leaves it out (a consumer gyro cannot see it;
    /// a tactical one is biased without it, see `docs/calibration.md`).
    pub latitude: Option<f64>,
}

impl CalibOptions {
    /// Options with gravity `g` (m/s²) and the defaults.
    pub fn new(gravity: f64) -> Self {
        CalibOptions {
            gravity,
            init_static: 10.0,
            units: InputUnits::Si,
            window: 1.0,
            hop: 0.25,
            multipliers: vec![1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0],
            min_interval: 1.0,
            rank_tolerance: 0.02,
            latitude: None,
        }
    }

    /// Options with WGS-84 normal gravity at latitude `lat` (rad) and height `h` (m).
    pub fn at_site(lat: f64, h: f64) -> Self {
        let mut o = Self::new(taraz_earth::normal_gravity(lat, h));
        o.latitude = Some(lat);
        o
    }

    fn validate(&self) -> Result<(), CalibError> {
        let bad = |name: &str, value: f64, expected: &str| {
            Err(CalibError::InvalidOption {
                name: name.to_string(),
                value,
                expected: expected.to_string(),
            })
        };
        if !(self.gravity.is_finite() && self.gravity > 1.0 && self.gravity < 30.0) {
            return bad(
                "gravity",
                self.gravity,
                "local gravity in m/s² (9.78..9.84 on Earth); give --gravity or --lat/--height",
            );
        }
        for (n, v) in [
            ("init_static", self.init_static),
            ("window", self.window),
            ("hop", self.hop),
            ("min_interval", self.min_interval),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(n, v, "a finite duration > 0 s");
            }
        }
        if self.init_static < self.window {
            return bad(
                "init_static",
                self.init_static,
                "at least one detector window (init_static >= window)",
            );
        }
        if self.multipliers.is_empty() {
            return bad("multipliers", 0.0, "at least one threshold multiplier");
        }
        for &m in &self.multipliers {
            if !(m.is_finite() && m >= 1.0) {
                return bad("multipliers", m, "finite multipliers >= 1");
            }
        }
        if let Some(lat) = self.latitude {
            if !(lat.is_finite() && lat.abs() <= std::f64::consts::FRAC_PI_2) {
                return bad("latitude", lat, "a latitude in −π/2..=π/2 rad");
            }
        }
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return bad("rank_tolerance", self.rank_tolerance, "a value in (0, 1)");
        }
        let (a, g) = self.units.nominal();
        if !(a.is_finite() && a > 0.0) {
            return bad(
                "accel_per_count",
                a,
                "a nominal sensitivity > 0 (m/s² per count)",
            );
        }
        if !(g.is_finite() && g > 0.0) {
            return bad(
                "gyro_per_count",
                g,
                "a nominal sensitivity > 0 (rad/s per count)",
            );
        }
        Ok(())
    }
}

/// One threshold multiplier of the scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanEntry {
    /// Multiplier k.
    pub multiplier: f64,
    /// Static intervals used at this k.
    pub intervals: usize,
    /// Accelerometer residual RMS (m/s²), `None` when the fit was not possible.
    pub accel_rms: Option<f64>,
}

/// Result of [`calibrate`].
#[derive(Debug, Clone)]
pub struct CalibrationReport {
    /// The calibration (what [`crate::apply`] uses and the file holds).
    pub calibration: Calibration,
    /// Covariance of [`ACCEL_PARAMS`] (output units: K and b in raw units).
    pub accel_covariance: DMatrix<f64>,
    /// Covariance of [`GYRO_PARAMS`] (output units).
    pub gyro_covariance: DMatrix<f64>,
    /// Static intervals used (the first one holds the initial static interval).
    pub intervals: Vec<Interval>,
    /// Quiet intervals dropped as shorter than `min_interval`.
    pub rejected: Vec<Interval>,
    /// Disturbed intervals (motion) found by the detector.
    pub disturbed: Vec<Interval>,
    /// The threshold multiplier kept.
    pub multiplier: f64,
    /// Every multiplier tried.
    pub scan: Vec<ScanEntry>,
    /// Accelerometer fit residuals ‖a‖ − g per interval (m/s²).
    pub accel_residuals: Vec<f64>,
    /// The same with the nominal model, ‖nominal·f̃‖ − g per interval (m/s²).
    pub accel_residuals_before: Vec<f64>,
    /// Gyro fit residual angles per transition (rad).
    pub gyro_residuals: Vec<f64>,
    /// χ² of the accelerometer fit: Σ_j (‖a_j‖ − g)²/σ_j², σ_j the white-noise σ of
    /// interval j's mean along gravity from the measured within-interval noise. Expect
    /// χ²(`accel_dof`) when the model fits and the noise is white.
    pub accel_chi2: f64,
    /// Residual degrees of freedom of the accelerometer fit, m − 9.
    pub accel_dof: usize,
    /// Factor applied to the known-noise accelerometer covariance: 1, or χ²/dof when χ²
    /// exceeds its 99 % quantile (see `docs/calibration.md`).
    pub accel_covariance_scale: f64,
    /// Per-sample accelerometer white noise measured within the static intervals, per axis
    /// (m/s², SI-scaled).
    pub accel_noise_sd: Vector3<f64>,
    /// Gyro σ̂² (rad², per residual component): sum of squares / (2(m − 1) − 9).
    pub gyro_residual_variance: f64,
}

// ---- accelerometer -------------------------------------------------------------------

struct AccelProblem {
    means: Vec<Vector3<f64>>,
    weights: Vec<f64>,
    g: f64,
}

fn accel_model(x: &DVector<f64>) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut t = Matrix3::identity();
    for (p, &(i, j)) in ACCEL_T.iter().enumerate() {
        t[(i, j)] = x[p];
    }
    (
        t,
        Vector3::new(x[3], x[4], x[5]),
        Vector3::new(x[6], x[7], x[8]),
    )
}

impl Residuals for AccelProblem {
    fn residuals(&self, x: &DVector<f64>) -> DVector<f64> {
        let (t, k, b) = accel_model(x);
        DVector::from_iterator(
            self.means.len(),
            self.means
                .iter()
                .zip(&self.weights)
                .map(|(s, w)| w * ((t * (s - b).component_mul(&k)).norm() - self.g)),
        )
    }

    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        let (t, k, b) = accel_model(x);
        let mut j = DMatrix::zeros(self.means.len(), 9);
        for (r, (s, w)) in self.means.iter().zip(&self.weights).enumerate() {
            let d = s - b;
            let v = d.component_mul(&k);
            let a = t * v;
            let u = a / a.norm();
            // ∂a/∂T_ij = e_i v_j; ∂a/∂K_j = T e_j d_j; ∂a/∂b_j = −T e_j K_j.
            for (p, &(i, c)) in ACCEL_T.iter().enumerate() {
                j[(r, p)] = w * u[i] * v[c];
            }
            for c in 0..3 {
                let col = t.column(c);
                j[(r, 3 + c)] = w * u.dot(&col) * d[c];
                j[(r, 6 + c)] = -w * u.dot(&col) * k[c];
            }
        }
        j
    }
}

/// Dimensionless accelerometer design at the nominal point a = s: columns u_i u_j (T),
/// u_j² (K), −u_j (b), with u = s/‖s‖, rows weighted like the fit.
fn accel_design(means: &[Vector3<f64>], weights: &[f64]) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(means.len(), 9);
    for (r, (s, w)) in means.iter().zip(weights).enumerate() {
        let u = s / s.norm();
        for (p, &(i, c)) in ACCEL_T.iter().enumerate() {
            g[(r, p)] = w * u[i] * u[c];
        }
        for c in 0..3 {
            g[(r, 3 + c)] = w * u[c] * u[c];
            g[(r, 6 + c)] = -w * u[c];
        }
    }
    g
}

struct AccelFit {
    sol: nlls::Solution,
    rms: f64,
}

fn fit_accel(
    means: &[Vector3<f64>],
    weights: &[f64],
    g: f64,
    tau: f64,
) -> Result<AccelFit, CalibError> {
    let m = means.len();
    let (rank, und) = nlls::undetermined(&accel_design(means, weights), tau);
    if rank < 9 || m < 9 {
        return Err(CalibError::Degenerate {
            sensor: Sensor::Accelerometer,
            undetermined: und.iter().map(|&i| ACCEL_PARAMS[i].to_string()).collect(),
            rank,
            needed: 9,
            n_intervals: m,
            hint: "use at least 9 (better 20-50) poses with gravity along every accelerometer \
                   axis, both signs, and between axes, not rotations about one axis"
                .to_string(),
        });
    }
    let problem = AccelProblem {
        means: means.to_vec(),
        weights: weights.to_vec(),
        g,
    };
    let x0 = DVector::from_vec(vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    let dof = if m > 9 { m - 9 } else { 1 };
    let sol = nlls::solve(&problem, x0, dof).map_err(|reason| CalibError::NoConvergence {
        sensor: Sensor::Accelerometer,
        reason,
    })?;
    let (t, k, b) = accel_model(&sol.x);
    let rms = rms(means
        .iter()
        .map(|s| (t * (s - b).component_mul(&k)).norm() - g));
    Ok(AccelFit { sol, rms })
}

fn rms(it: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in it {
        s += v * v;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

// ---- gyro ----------------------------------------------------------------------------

struct Transition {
    /// Bias-corrected rates (SI-scaled raw), one per sample.
    rates: Vec<Vector3<f64>>,
    /// Gravity direction (calibrated accelerometer) before and after.
    from: Vector3<f64>,
    to: Vector3<f64>,
}

struct GyroProblem {
    transitions: Vec<Transition>,
    dt: f64,
    earth: Option<EarthRate>,
}

/// The Earth rate in the gyro fit: ω_ie^b = Ω cos L · N^b + Ω sin L · U^b with U^b the
/// measured up direction and N^b = cos α h₁ + sin α h₂ north in the first pose (α the
/// 10th parameter), carried through the turns.
#[derive(Clone, Copy)]
struct EarthRate {
    horizontal: f64,
    vertical: f64,
    h1: Vector3<f64>,
    h2: Vector3<f64>,
}

impl EarthRate {
    fn new(lat: f64, up0: &Vector3<f64>) -> Self {
        let pick = if up0.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let h1 = (pick - up0 * up0.dot(&pick)).normalize();
        EarthRate {
            horizontal: taraz_earth::OMEGA_IE * lat.cos(),
            vertical: taraz_earth::OMEGA_IE * lat.sin(),
            h1,
            h2: up0.cross(&h1),
        }
    }

    fn north0(&self, alpha: f64) -> Vector3<f64> {
        self.h1 * alpha.cos() + self.h2 * alpha.sin()
    }

    /// ω_ie in the first pose's body axes.
    fn w0(&self, alpha: f64, up0: &Vector3<f64>) -> Vector3<f64> {
        self.north0(alpha) * self.horizontal + up0 * self.vertical
    }
}

fn gyro_model(x: &DVector<f64>) -> Matrix3<f64> {
    let mut t = Matrix3::identity();
    for (p, &(i, j)) in GYRO_T.iter().enumerate() {
        t[(i, j)] = x[p];
    }
    t * Matrix3::from_diagonal(&Vector3::new(x[6], x[7], x[8]))
}

impl GyroProblem {
    /// Predicted gravity direction at the end of each transition: q = Π exp(ω_nb,k dt) is
    /// C_{b_end}^{b_start} (exact for piecewise-constant rates), u_end = q⁻¹ u_start. The
    /// rates are raw − (initial-interval mean), so ω_ib = T K (raw − mean) + ω_ie^{b₀}, and
    /// ω_nb = ω_ib − ω_ie^b(t) (both Earth terms only with `earth`).
    fn predicted(&self, x: &DVector<f64>) -> Vec<Vector3<f64>> {
        let tk = gyro_model(x);
        let Some(e) = self.earth else {
            return self
                .transitions
                .iter()
                .map(|tr| {
                    let mut q = UnitQuaternion::identity();
                    for w in &tr.rates {
                        q *= UnitQuaternion::from_scaled_axis(tk * w * self.dt);
                    }
                    q.inverse_transform_vector(&tr.from)
                })
                .collect();
        };
        let Some(first) = self.transitions.first() else {
            return Vec::new();
        };
        let alpha = x[9];
        let w0 = e.w0(alpha, &first.from);
        let mut north = e.north0(alpha);
        let mut out = Vec::with_capacity(self.transitions.len());
        for tr in &self.transitions {
            let up = tr.from;
            north = (north - up * up.dot(&north)).normalize();
            let w_ie_k = north * e.horizontal + up * e.vertical;
            let mut q = UnitQuaternion::identity();
            for w in &tr.rates {
                let w_nb = tk * w + w0 - q.inverse_transform_vector(&w_ie_k);
                q *= UnitQuaternion::from_scaled_axis(w_nb * self.dt);
            }
            out.push(q.inverse_transform_vector(&tr.from));
            north = q.inverse_transform_vector(&north);
        }
        out
    }

    fn angles(&self, x: &DVector<f64>) -> Vec<f64> {
        self.predicted(x)
            .iter()
            .zip(&self.transitions)
            .map(|(p, tr)| p.cross(&tr.to).norm().atan2(p.dot(&tr.to)))
            .collect()
    }
}

impl Residuals for GyroProblem {
    fn residuals(&self, x: &DVector<f64>) -> DVector<f64> {
        let p = self.predicted(x);
        let mut r = DVector::zeros(3 * p.len());
        for (i, (p, tr)) in p.iter().zip(&self.transitions).enumerate() {
            r.fixed_rows_mut::<3>(3 * i).copy_from(&(tr.to - p));
        }
        r
    }

    /// Central differences, step 1e-6 (parameters are O(1); truncation ~1e-12, rounding
    /// ~1e-10 of a residual that is noise-limited at ~1e-5).
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        let h = 1e-6;
        let mut j = DMatrix::zeros(3 * self.transitions.len(), x.len());
        for c in 0..x.len() {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[c] += h;
            xm[c] -= h;
            let d = (self.residuals(&xp) - self.residuals(&xm)) / (2.0 * h);
            j.set_column(c, &d);
        }
        j
    }
}

// ---- driver --------------------------------------------------------------------------

fn mean_of(log: &ImuLog, iv: &Interval, accel: bool) -> Vector3<f64> {
    let s = &log.samples[iv.first..iv.end];
    s.iter()
        .map(|x| if accel { x.accel } else { x.gyro })
        .sum::<Vector3<f64>>()
        / s.len() as f64
}

struct Candidate {
    multiplier: f64,
    intervals: Vec<Interval>,
    rejected: Vec<Interval>,
    disturbed: Vec<Interval>,
    means: Vec<Vector3<f64>>,
    fit: AccelFit,
    /// Pooled per-sample accelerometer noise covariance ((m/s²)², SI-scaled).
    noise: Matrix3<f64>,
}

/// Per-sample noise covariance pooled over the static intervals: Σ (x_i − s_j)(x_i − s_j)ᵀ
/// / Σ (N_j − 1), x_i the samples and s_j the mean of interval j. Unbiased for white
/// noise; a motion left in an interval inflates it (then the σ's are conservative).
fn within_interval_covariance(
    log: &ImuLog,
    intervals: &[Interval],
    means: &[Vector3<f64>],
) -> Matrix3<f64> {
    let mut sum = Matrix3::zeros();
    let mut dof = 0usize;
    for (iv, m) in intervals.iter().zip(means) {
        for x in &log.samples[iv.first..iv.end] {
            let d = x.accel - m;
            sum += d * d.transpose();
        }
        dof += (iv.end - iv.first).saturating_sub(1);
    }
    sum / dof.max(1) as f64
}

/// Calibrates accelerometer and gyro from a multi-position log (see the crate docs).
///
/// Errors: bad options ([`CalibError::InvalidOption`]); a log that does not start with
/// `init_static` quiet seconds ([`CalibError::InitialNotStatic`]); poses that leave
/// parameters undetermined ([`CalibError::Degenerate`], naming them); a fit that does not
/// converge.
pub fn calibrate(log: &ImuLog, opts: &CalibOptions) -> Result<CalibrationReport, CalibError> {
    opts.validate()?;
    if !log.samples.iter().all(|s| s.is_finite()) {
        return Err(CalibError::InvalidOption {
            name: "log".to_string(),
            value: f64::NAN,
            expected: "finite samples only (check the reader's report)".to_string(),
        });
    }
    log.require_duration(opts.init_static + opts.window, "multi-position calibration")?;
    let (na, ng) = opts.units.nominal();
    // SI-scaled copy: raw × nominal sensitivity. The fit then works with K ≈ 1.
    let mut si = log.clone();
    for s in &mut si.samples {
        s.accel *= na;
        s.gyro *= ng;
    }
    let t_start = si.samples[0].t - si.dt;
    let init = si.slice_time(si.samples[0].t, t_start + opts.init_static + 0.5 * si.dt);
    let init_report = detect_static(
        &init,
        &DetectorOptions {
            window: opts.window,
            hop: opts.hop,
            thresholds: ThresholdSource::Fixed(Thresholds {
                gyro_var: f64::INFINITY,
                accel_var: f64::INFINITY,
                gyro_mean: f64::INFINITY,
                accel_mean: f64::INFINITY,
            }),
        },
    )?;
    let nw = init_report.windows.len() as f64;
    let var_a = init_report.windows.iter().map(|w| w.accel_var).sum::<f64>() / nw;
    let var_g = init_report.windows.iter().map(|w| w.gyro_var).sum::<f64>() / nw;

    let mut scan = Vec::new();
    let mut best: Option<Candidate> = None;
    let mut last_err: Option<(usize, CalibError)> = None;
    for &k in &opts.multipliers {
        let rep = detect_static(
            &si,
            &DetectorOptions {
                window: opts.window,
                hop: opts.hop,
                thresholds: ThresholdSource::Fixed(Thresholds {
                    gyro_var: k * var_g,
                    accel_var: k * var_a,
                    gyro_mean: f64::INFINITY,
                    accel_mean: f64::INFINITY,
                }),
            },
        )?;
        let (intervals, rejected): (Vec<Interval>, Vec<Interval>) = rep
            .quiet
            .iter()
            .partition(|q| q.duration() >= opts.min_interval - 0.5 * si.dt);
        let first_ok = intervals.first().is_some_and(|f| {
            f.first == 0 && f.stop >= t_start + opts.init_static - opts.window - 0.5 * si.dt
        });
        if !first_ok {
            let found = intervals.first().map_or("none".to_string(), |f| {
                format!("[{:.3} s, {:.3} s)", f.start, f.stop)
            });
            let e = CalibError::InitialNotStatic {
                start: t_start,
                end: t_start + opts.init_static,
                init_static: opts.init_static,
                found,
            };
            scan.push(ScanEntry {
                multiplier: k,
                intervals: intervals.len(),
                accel_rms: None,
            });
            if last_err.as_ref().is_none_or(|(n, _)| intervals.len() >= *n) {
                last_err = Some((intervals.len(), e));
            }
            continue;
        }
        let means: Vec<Vector3<f64>> = intervals.iter().map(|iv| mean_of(&si, iv, true)).collect();
        let noise = within_interval_covariance(&si, &intervals, &means);
        // w_j = 1/σ_j, σ_j² = u_jᵀ Σ u_j / N_j the white-noise variance of ‖s_j‖ (first
        // order, u_j = s_j/‖s_j‖): the weighted residuals have unit variance.
        let weights: Vec<f64> = intervals
            .iter()
            .zip(&means)
            .map(|(iv, s)| {
                let u = s / s.norm();
                let v = (u.transpose() * noise * u)[(0, 0)] / (iv.end - iv.first) as f64;
                if v > 0.0 {
                    1.0 / v.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        match fit_accel(&means, &weights, opts.gravity, opts.rank_tolerance) {
            Ok(fit) => {
                scan.push(ScanEntry {
                    multiplier: k,
                    intervals: intervals.len(),
                    accel_rms: Some(fit.rms),
                });
                if best.as_ref().is_none_or(|b| fit.rms < b.fit.rms) {
                    best = Some(Candidate {
                        multiplier: k,
                        intervals,
                        rejected,
                        disturbed: rep.disturbed,
                        means,
                        fit,
                        noise,
                    });
                }
            }
            Err(e) => {
                scan.push(ScanEntry {
                    multiplier: k,
                    intervals: intervals.len(),
                    accel_rms: None,
                });
                if last_err.as_ref().is_none_or(|(n, _)| intervals.len() >= *n) {
                    last_err = Some((intervals.len(), e));
                }
            }
        }
    }
    let Some(best) = best else {
        return Err(last_err
            .map(|(_, e)| e)
            .unwrap_or(CalibError::InvalidOption {
                name: "multipliers".to_string(),
                value: 0.0,
                expected: "at least one multiplier".to_string(),
            }));
    };

    // Accelerometer result (SI-scaled).
    let (ta, ka, ba) = accel_model(&best.fit.sol.x);
    let accel_residuals_before: Vec<f64> =
        best.means.iter().map(|s| s.norm() - opts.gravity).collect();
    let accel_before = rms(accel_residuals_before.iter().copied());
    let accel_residuals: Vec<f64> = best
        .means
        .iter()
        .map(|s| (ta * (s - ba).component_mul(&ka)).norm() - opts.gravity)
        .collect();

    // Gyro bias from the initial static interval.
    let first = best.intervals[0];
    let n_init = init.len().min(first.end - first.first);
    let init_slice = &si.samples[first.first..first.first + n_init];
    let bg = init_slice.iter().map(|s| s.gyro).sum::<Vector3<f64>>() / n_init as f64;
    let bg_sd = Vector3::from_fn(|i, _| {
        let v = init_slice
            .iter()
            .map(|s| (s.gyro[i] - bg[i]).powi(2))
            .sum::<f64>()
            / (n_init.max(2) - 1) as f64;
        (v / n_init as f64).sqrt()
    });

    // Gravity directions from the calibrated accelerometer, and the transitions.
    let dirs: Vec<Vector3<f64>> = best
        .means
        .iter()
        .map(|s| (ta * (s - ba).component_mul(&ka)).normalize())
        .collect();
    let raw_dirs: Vec<Vector3<f64>> = best.means.iter().map(|s| s.normalize()).collect();
    let make = |dirs: &[Vector3<f64>], bias: Vector3<f64>, earth: bool| GyroProblem {
        transitions: best
            .intervals
            .windows(2)
            .enumerate()
            .map(|(i, w)| Transition {
                rates: si.samples[w[0].end..w[1].first]
                    .iter()
                    .map(|s| s.gyro - bias)
                    .collect(),
                from: dirs[i],
                to: dirs[i + 1],
            })
            .collect(),
        dt: si.dt,
        earth: if earth {
            opts.latitude.map(|lat| EarthRate::new(lat, &dirs[0]))
        } else {
            None
        },
    };
    let gp = make(&dirs, bg, true);
    let n_tr = gp.transitions.len();
    let x0 = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let (rank, und) =
        nlls::undetermined(&make(&dirs, bg, false).jacobian(&x0), opts.rank_tolerance);
    if rank < 9 {
        return Err(CalibError::Degenerate {
            sensor: Sensor::Gyro,
            undetermined: und.iter().map(|&i| GYRO_PARAMS[i].to_string()).collect(),
            rank,
            needed: 9,
            n_intervals: best.intervals.len(),
            hint: "turn about every gyro axis between poses, with gravity not along the turn \
                   axis (a turn about the vertical does not move gravity)"
                .to_string(),
        });
    }
    // With the Earth rate the north angle α of the first pose is a 10th parameter; the
    // cost is periodic in α, so the fit starts from four α and keeps the best.
    let n_par = if gp.earth.is_some() { 10 } else { 9 };
    let dof = (2 * n_tr).saturating_sub(n_par).max(1);
    let starts: Vec<DVector<f64>> = if gp.earth.is_some() {
        (0..4)
            .map(|i| {
                let mut x = DVector::zeros(10);
                x.rows_mut(0, 9).copy_from(&x0);
                x[9] = i as f64 * std::f64::consts::FRAC_PI_2;
                x
            })
            .collect()
    } else {
        vec![x0.clone()]
    };
    let mut gsol: Option<nlls::Solution> = None;
    let mut gerr = String::new();
    for start in starts {
        match nlls::solve(&gp, start, dof) {
            Ok(sol) => {
                if gsol.as_ref().is_none_or(|g| sol.rss < g.rss) {
                    gsol = Some(sol);
                }
            }
            Err(e) => gerr = e,
        }
    }
    let gsol = gsol.ok_or(CalibError::NoConvergence {
        sensor: Sensor::Gyro,
        reason: gerr,
    })?;
    let gyro_residuals = gp.angles(&gsol.x);

    // Accelerometer covariance (SI-scaled): the known-noise (JᵀJ)⁻¹ of the unit-variance
    // residuals, scaled by the reduced χ² only when the fit rejects the white-noise model
    // at 1 % (motion left in the intervals, correlated noise, a model misfit).
    let accel_dof = best.means.len().saturating_sub(9).max(1);
    let accel_chi2 = best.fit.sol.rss;
    let accel_crit = taraz_filter::chi2_quantile(0.99, accel_dof as f64).unwrap_or(f64::INFINITY);
    let accel_scale = if accel_chi2 > accel_crit {
        accel_chi2 / accel_dof as f64
    } else {
        1.0
    };
    let accel_cov_si = &best.fit.sol.jtj_inv * accel_scale;
    // Gyro covariance: σ̂²(JᵀJ)⁻¹ from the angle residuals, plus the accelerometer
    // parameters' error carried by the gravity directions: x̂_g moves by
    // S δx_a, S = −(J_gᵀJ_g)⁻¹ J_gᵀ ∂r_g/∂x_a (central differences, step 1e-6).
    let jg = gp.jacobian(&gsol.x);
    let h = 1e-6;
    let mut dr_dxa = DMatrix::zeros(jg.nrows(), 9);
    for c in 0..9 {
        let mut xp = best.fit.sol.x.clone();
        let mut xm = xp.clone();
        xp[c] += h;
        xm[c] -= h;
        let dirs_of = |x: &DVector<f64>| -> Vec<Vector3<f64>> {
            let (t, k, b) = accel_model(x);
            best.means
                .iter()
                .map(|s| (t * (s - b).component_mul(&k)).normalize())
                .collect()
        };
        let rp = make(&dirs_of(&xp), bg, true).residuals(&gsol.x);
        let rm = make(&dirs_of(&xm), bg, true).residuals(&gsol.x);
        dr_dxa.set_column(c, &((rp - rm) / (2.0 * h)));
    }
    let sens = -(&gsol.jtj_inv * jg.transpose() * &dr_dxa);
    let gyro_cov_full = &gsol.jtj_inv * gsol.s2() + &sens * &accel_cov_si * sens.transpose();
    let gyro_cov_si = gyro_cov_full.view((0, 0), (9, 9)).into_owned();
    // The bias: the initial-interval mean less the Earth rate there, b = m₀ − (T K)⁻¹ ω_ie^{b₀}
    // (with the Earth rate), its σ the standard error of m₀ and the α uncertainty.
    let (bg_out, bg_sd_out) = match (&gp.earth, (gyro_model(&gsol.x)).try_inverse()) {
        (Some(e), Some(tk_inv)) => {
            let alpha = gsol.x[9];
            let b = bg - tk_inv * e.w0(alpha, &dirs[0]);
            let db = -(tk_inv * (e.h2 * alpha.cos() - e.h1 * alpha.sin()) * e.horizontal);
            let var_a = gyro_cov_full[(9, 9)].max(0.0);
            let sd = Vector3::from_fn(|i, _| (bg_sd[i].powi(2) + db[i].powi(2) * var_a).sqrt());
            (b, sd)
        }
        _ => (bg, bg_sd),
    };
    let gyro_before = rms(make(&raw_dirs, Vector3::zeros(), false)
        .angles(&x0)
        .into_iter());

    // To output units: K_raw = nominal K, b_raw = b / nominal.
    let da = DVector::from_vec(vec![
        1.0,
        1.0,
        1.0,
        na,
        na,
        na,
        1.0 / na,
        1.0 / na,
        1.0 / na,
    ]);
    let dg = DVector::from_vec(vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, ng, ng, ng]);
    let scale_cov = |c: &DMatrix<f64>, d: &DVector<f64>| {
        let dm = DMatrix::from_diagonal(d);
        &dm * c * &dm
    };
    let accel_cov = scale_cov(&accel_cov_si, &da);
    let gyro_cov = scale_cov(&gyro_cov_si, &dg);
    let corr = |c: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..c.nrows())
            .map(|i| (0..c.ncols()).map(|j| c[(i, j)]).collect())
            .collect()
    };
    let sig = |c: &DMatrix<f64>, i: usize| c[(i, i)].max(0.0).sqrt();
    let mut accel = TriadCalibration::nominal(na);
    accel.misalignment = ta;
    accel.scale = ka * na;
    accel.bias = ba / na;
    for (p, &(i, j)) in ACCEL_T.iter().enumerate() {
        accel.misalignment_sigma[(i, j)] = sig(&accel_cov, p);
    }
    accel.scale_sigma = Vector3::from_fn(|i, _| sig(&accel_cov, 3 + i));
    accel.bias_sigma = Vector3::from_fn(|i, _| sig(&accel_cov, 6 + i));
    accel.parameters = ACCEL_PARAMS.iter().map(|s| s.to_string()).collect();
    accel.correlation = corr(&nlls::correlation(&accel_cov_si));
    accel.residual_rms = best.fit.rms;
    accel.residual_rms_before = accel_before;

    let mut gyro = TriadCalibration::nominal(ng);
    let mut tg = Matrix3::identity();
    for (p, &(i, j)) in GYRO_T.iter().enumerate() {
        tg[(i, j)] = gsol.x[p];
        gyro.misalignment_sigma[(i, j)] = sig(&gyro_cov, p);
    }
    gyro.misalignment = tg;
    gyro.scale = Vector3::new(gsol.x[6], gsol.x[7], gsol.x[8]) * ng;
    gyro.scale_sigma = Vector3::from_fn(|i, _| sig(&gyro_cov, 6 + i));
    gyro.bias = bg_out / ng;
    gyro.bias_sigma = bg_sd_out / ng;
    gyro.parameters = GYRO_PARAMS.iter().map(|s| s.to_string()).collect();
    gyro.correlation = corr(&nlls::correlation(&gyro_cov_si));
    gyro.residual_rms = rms(gyro_residuals.iter().copied());
    gyro.residual_rms_before = gyro_before;

    Ok(CalibrationReport {
        calibration: Calibration {
            accel,
            gyro,
            units: opts.units,
            gravity: opts.gravity,
            static_intervals: best.intervals.iter().map(|i| [i.start, i.stop]).collect(),
        },
        accel_covariance: accel_cov,
        gyro_covariance: gyro_cov,
        intervals: best.intervals,
        rejected: best.rejected,
        disturbed: best.disturbed,
        multiplier: best.multiplier,
        scan,
        accel_residuals,
        accel_residuals_before,
        gyro_residuals,
        accel_chi2,
        accel_dof,
        accel_covariance_scale: accel_scale,
        accel_noise_sd: Vector3::from_fn(|i, _| best.noise[(i, i)].sqrt()),
        gyro_residual_variance: gsol.s2(),
    })
}
