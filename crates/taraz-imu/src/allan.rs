//! Overlapping Allan deviation and noise-parameter extraction (IEEE Std 952 reading).
//!
//! For rate samples x_k at interval dt, with θ_j = dt Σ_{k<j} x_k (j = 0..n), cluster size
//! m and τ = m dt:
//!
//! σ²(τ) = Σ_{j=0}^{n−2m} (θ_{j+2m} − 2θ_{j+m} + θ_j)² / (2 τ² (n + 1 − 2m)),
//!
//! one O(n) pass per τ using the cumulative sums. The mean is removed first (it does not
//! change σ² and keeps the cumulative sums small).
//!
//! Reading the curve ([`AllanCurve::noise_fit`]):
//! - white noise N (ARW/VRW density): from the points on the −1/2 slope, N = σ(τ)√τ, i.e.
//!   the −1/2 line read at τ = 1 s; when the curve has a −1 region (≥ 3 points; angle or
//!   velocity quantisation, e.g. RLG pulse counts, Q = step/√12 undithered), quantisation
//!   Q and N together: σ²(τ) = 3Q²/τ² + N²/τ fitted (least squares on σ², relative
//!   residuals weighted by 1/δ²) over the first run of reliable points falling at least as
//!   steeply as −1/2, so that the −1 tail does not inflate N (Q = σ(τ)·τ/√3 on the −1
//!   slope);
//! - a periodic component (a vibration: σ(τ) = A sin²(πfτ)/(πfτ) for a tone of rate
//!   amplitude A, with nulls at τ = k/f and a 1/τ envelope that mimics quantisation):
//!   no noise term falls faster than −1, so a reliable point significantly steeper than
//!   −1 − 2·tol marks one ([`AllanCurve::oscillation_cutoff`]); the white (and
//!   quantisation) reading uses only later points where σ(τ)·τ is ≥ 3× its largest
//!   value up to there (the tone's 1/τ envelope then holds ≤ 11 % of σ²), and when no
//!   −1/2 point is left the white noise is not resolved (`white: None`) rather than read
//!   off the tone's tail;
//! - bias instability B: flat minimum σ_min = 0.664 B ([`crate::spec::FLICKER_FLOOR`]),
//!   where the curve first stops falling;
//! - random walk K: from the points on the +1/2 slope, K = σ(τ)√(3/τ), i.e. the +1/2
//!   line read at τ = 3 s.
//!
//! Confidence of σ(τ) ([`AllanCurve::ci_fraction`]): the simple approximation
//! δ(τ) = 1/√(2(n/m − 1)) of the relative 1σ error (El-Sheimy, Hou, Niu, "Analysis and
//! modeling of inertial sensors using Allan variance", IEEE Trans. Instrum. Meas. 57(1),
//! 2008, eq. 13; n samples, m the cluster size). It ignores the overlap's gain, so it is
//! conservative for the overlapping estimator.

use crate::error::{ImuError, Loc};
use crate::sample::ImuLog;
use crate::spec::FLICKER_FLOOR;

/// Options of the Allan-deviation computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllanOptions {
    /// τ points per decade (log spaced cluster sizes, duplicates removed); default 10.
    pub points_per_decade: usize,
    /// Largest cluster size as a fraction of the sample count; default 0.25 (at most
    /// (n − 1)/2 in any case).
    pub max_fraction: f64,
    /// Slope tolerance for the −1/2 and +1/2 regions of the fit; default 0.12.
    pub slope_tolerance: f64,
}

impl Default for AllanOptions {
    fn default() -> Self {
        AllanOptions {
            points_per_decade: 10,
            max_fraction: 0.25,
            slope_tolerance: 0.12,
        }
    }
}

/// An Allan-deviation curve of one sensor axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanCurve {
    /// Averaging times τ (s), increasing.
    pub tau: Vec<f64>,
    /// Overlapping Allan deviation σ(τ) (units of the input, e.g. rad/s).
    pub adev: Vec<f64>,
    /// Cluster sizes m (τ = m dt).
    pub m: Vec<usize>,
    /// Number of input samples.
    pub n: usize,
}

/// Bias instability read from the flat minimum of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasInstability {
    /// B = σ_min / 0.664 (units of the input).
    pub value: f64,
    /// τ of the minimum (s).
    pub tau: f64,
}

/// Noise parameters read from an Allan curve (`None` where the curve has no such region).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseFit {
    /// White-noise density N (input units × √s; rad/√s for gyros = ARW, m/s/√s for
    /// accelerometers = VRW).
    pub white: Option<f64>,
    /// Bias instability from the flat minimum.
    pub bias_instability: Option<BiasInstability>,
    /// Random walk K (input units / √s).
    pub random_walk: Option<f64>,
    /// Quantisation noise Q (input units × s: rad for gyros, m/s for accelerometers), when
    /// the curve has a −1 slope region.
    pub quantization: Option<f64>,
    /// Relative 1σ uncertainty of [`Self::white`]: the mean δ(τ)
    /// ([`AllanCurve::ci_fraction`]) of the points it rests on (the −1/2 points, or those
    /// where the white term dominates the joint fit) — an upper bound for their average.
    pub white_ci_fraction: Option<f64>,
}

impl NoiseFit {
    /// Upper bound on the random walk K when the curve shows no +1/2 slope: the +1/2 line
    /// cannot lie above the last point, K ≤ σ(τ_max)·√(3/τ_max). `None` for an empty
    /// curve. Use [`Self::random_walk`] when it is resolved.
    pub fn random_walk_bound(curve: &AllanCurve) -> Option<f64> {
        let (t, a) = (curve.tau.last()?, curve.adev.last()?);
        Some(a * (3.0 / t).sqrt())
    }
}

/// Cluster sizes 1..=m_max, log spaced with `ppd` points per decade.
fn cluster_sizes(m_max: usize, ppd: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let ppd = ppd.max(1) as f64;
    let mut k = 0u32;
    loop {
        let m = 10f64.powf(f64::from(k) / ppd).round() as usize;
        if m > m_max {
            break;
        }
        if out.last() != Some(&m) {
            out.push(m);
        }
        k += 1;
    }
    out
}

/// Independent partial sums in [`second_difference_sumsq`] (one or two SIMD registers).
const LANES: usize = 8;

/// Σ_{j<terms} (θ_{j+2m} − 2θ_{j+m} + θ_j)², the Allan sum of cluster size `m`
/// (`2m + terms ≤ θ.len()`).
///
/// The terms are summed in [`LANES`] interleaved partial sums, added at the end, so that
/// the loop vectorises (a single running sum is a serial chain of additions that
/// the compiler may not reorder); compiled for AVX2 as well as the baseline, chosen at run
/// time. The result differs from the sequential sum only by rounding (≈ 1e-16 relative
/// per term, fewer roundings in a row than the sequential sum), docs/imu-data.md.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn second_difference_sumsq(theta: &[f64], m: usize, terms: usize) -> f64 {
    let a = &theta[..terms];
    let b = &theta[m..m + terms];
    let c = &theta[2 * m..2 * m + terms];
    let mut acc = [0.0f64; LANES];
    let ((ac, ar), (bc, br), (cc, cr)) = (
        a.as_chunks::<LANES>(),
        b.as_chunks::<LANES>(),
        c.as_chunks::<LANES>(),
    );
    for ((p, q), r) in ac.iter().zip(bc).zip(cc) {
        // differences first, then the squares: this shape vectorises to whole registers
        let mut d = [0.0f64; LANES];
        for k in 0..LANES {
            d[k] = r[k] - 2.0 * q[k] + p[k];
        }
        for k in 0..LANES {
            acc[k] += d[k] * d[k];
        }
    }
    let mut tail = 0.0;
    for ((&p, &q), &r) in ar.iter().zip(br).zip(cr) {
        let d = r - 2.0 * q + p;
        tail += d * d;
    }
    acc.iter().sum::<f64>() + tail
}

/// Overlapping Allan deviation of rate samples `x` (one axis) at interval `dt` (s).
///
/// Errors: fewer than 5 samples (`TooLittleData`), a non-finite sample (`NonFinite`, naming
/// the sample index), or a bad `dt`.
pub fn allan_deviation(x: &[f64], dt: f64, opts: &AllanOptions) -> Result<AllanCurve, ImuError> {
    allan_curve(x, dt, opts, false)
}

/// [`allan_deviation`] restricted to the points the white-noise reading uses: the
/// reliable cluster sizes (m ≤ n/20) and the next one (the central slope of the last
/// reliable point reads it). Each σ(τ) is computed as in the full curve, so
/// [`NoiseFit::white`], [`NoiseFit::quantization`], [`NoiseFit::white_ci_fraction`] and
/// [`AllanCurve::oscillation_cutoff`] are bit-identical to the full curve's; bias
/// instability and random walk are not (they read the longer τ). Errors as
/// [`allan_deviation`].
pub fn allan_deviation_white(
    x: &[f64],
    dt: f64,
    opts: &AllanOptions,
) -> Result<AllanCurve, ImuError> {
    allan_curve(x, dt, opts, true)
}

/// The curve of [`allan_deviation`], or of [`allan_deviation_white`] when `white_only`.
fn allan_curve(
    x: &[f64],
    dt: f64,
    opts: &AllanOptions,
    white_only: bool,
) -> Result<AllanCurve, ImuError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ImuError::param("dt", dt, "a finite interval > 0 s"));
    }
    let n = x.len();
    if n < 5 {
        return Err(ImuError::TooLittleData {
            loc: Loc::Sample(n),
            what: "the Allan deviation".to_string(),
            need: "5 samples".to_string(),
            have: format!("{n} samples"),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(ImuError::NonFinite {
            loc: Loc::Sample(i),
            column: "Allan input".to_string(),
            value: x[i],
        });
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut theta = Vec::with_capacity(n + 1);
    let mut acc = 0.0f64;
    theta.push(0.0);
    for v in x {
        acc += v - mean;
        theta.push(acc);
    }
    // θ in units of (x · dt) is applied at the end: σ² scales with dt² / τ² = 1 / m².
    let frac = if opts.max_fraction.is_finite() && opts.max_fraction > 0.0 {
        opts.max_fraction.min(0.5)
    } else {
        0.25
    };
    let m_max = (((n as f64) * frac) as usize).min((n - 1) / 2).max(1);
    let mut ms = cluster_sizes(m_max, opts.points_per_decade);
    if white_only {
        // the reliable points (m ≤ n/20, as `noise_fit`) and the first one past them
        let reliable = ms.iter().take_while(|&&m| m * 20 <= n).count();
        ms.truncate(reliable + 1);
    }
    let mut tau = Vec::with_capacity(ms.len());
    let mut adev = Vec::with_capacity(ms.len());
    for &m in &ms {
        let terms = n + 1 - 2 * m;
        let s = second_difference_sumsq(&theta, m, terms);
        let mf = m as f64;
        let var = s / (2.0 * mf * mf * terms as f64);
        tau.push(mf * dt);
        adev.push(var.sqrt());
    }
    Ok(AllanCurve {
        tau,
        adev,
        m: ms,
        n,
    })
}

impl AllanCurve {
    /// Local log-log slope at each point (central difference; one-sided at the ends).
    pub fn slopes(&self) -> Vec<f64> {
        let k = self.tau.len();
        (0..k)
            .map(|i| {
                let (a, b) = if k < 2 {
                    (0, 0)
                } else if i == 0 {
                    (0, 1)
                } else if i == k - 1 {
                    (k - 2, k - 1)
                } else {
                    (i - 1, i + 1)
                };
                if a == b || self.adev[a] <= 0.0 || self.adev[b] <= 0.0 {
                    0.0
                } else {
                    (self.adev[b] / self.adev[a]).ln() / (self.tau[b] / self.tau[a]).ln()
                }
            })
            .collect()
    }

    /// Relative 1σ error of each σ(τ): δ = 1/√(2(n/m − 1)) (module docs); infinite when
    /// n/m ≤ 1.
    pub fn ci_fraction(&self) -> Vec<f64> {
        self.m
            .iter()
            .map(|&m| {
                let k = self.n as f64 / m as f64 - 1.0;
                if k > 0.0 {
                    1.0 / (2.0 * k).sqrt()
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// Joint fit σ² = a/τ² + b/τ over the points `idx` (a = 3Q², b = N²), minimising the
    /// relative residuals weighted by the point's 1/δ²; a clipped at 0 (then b alone).
    fn fit_quantization_white(&self, idx: &[usize]) -> Option<(f64, f64)> {
        let ci = self.ci_fraction();
        // rows: (x1, x2) = (1/τ², 1/τ)/σ², target 1, weight 1/δ²
        let (mut s11, mut s12, mut s22, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &i in idx {
            let v = self.adev[i] * self.adev[i];
            let w = 1.0 / (ci[i] * ci[i]);
            let x1 = 1.0 / (self.tau[i] * self.tau[i] * v);
            let x2 = 1.0 / (self.tau[i] * v);
            s11 += w * x1 * x1;
            s12 += w * x1 * x2;
            s22 += w * x2 * x2;
            t1 += w * x1;
            t2 += w * x2;
        }
        let det = s11 * s22 - s12 * s12;
        let white_only = || (s22 > 0.0).then(|| (0.0, t2 / s22));
        if idx.len() < 2 || det <= 1e-12 * s11 * s22 {
            return white_only();
        }
        let a = (t1 * s22 - t2 * s12) / det;
        let b = (s11 * t2 - s12 * t1) / det;
        if a <= 0.0 {
            return white_only();
        }
        if b <= 0.0 {
            return (s11 > 0.0).then(|| (t1 / s11, 0.0));
        }
        Some((a, b))
    }

    /// τ (s) of the last reliable point (m ≤ n/20) whose local slope is significantly
    /// steeper than quantisation, the steepest noise term: below −1 − 2·`slope_tolerance`
    /// by more than 3σ of the slope (σ from the two neighbours' [`Self::ci_fraction`]).
    /// Such a point is the side of a tone's null (a vibration). `None` when there is none.
    pub fn oscillation_cutoff(&self, slope_tolerance: f64) -> Option<f64> {
        self.steep_point(slope_tolerance).map(|i| self.tau[i])
    }

    /// Index of [`Self::oscillation_cutoff`].
    fn steep_point(&self, slope_tolerance: f64) -> Option<usize> {
        let slopes = self.slopes();
        let ci = self.ci_fraction();
        let k = self.tau.len();
        (1..k.saturating_sub(1))
            .filter(|&i| self.m[i] * 20 <= self.n)
            .rfind(|&i| {
                let sd = (ci[i - 1].powi(2) + ci[i + 1].powi(2)).sqrt()
                    / (self.tau[i + 1] / self.tau[i - 1]).ln();
                slopes[i] < -1.0 - 2.0 * slope_tolerance - 3.0 * sd
            })
    }

    /// The points past a tone's reach: after the last steep point (see
    /// [`Self::oscillation_cutoff`]), where σ(τ)·τ is at least 3× the largest σ·τ up to
    /// it. A tone's σ(τ) = A sin²(πfτ)/(πfτ) lies under the −1 line E/τ with E that
    /// largest σ·τ, so at such a point it is at most 1/3 of σ (≤ 11 % of σ²). All points
    /// when there is no steep point.
    fn past_tones(&self, slope_tolerance: f64) -> Vec<bool> {
        match self.steep_point(slope_tolerance) {
            None => vec![true; self.tau.len()],
            Some(s) => {
                let e = (0..=s)
                    .map(|i| self.adev[i] * self.tau[i])
                    .fold(0.0, f64::max);
                (0..self.tau.len())
                    .map(|i| i > s && self.adev[i] * self.tau[i] >= 3.0 * e)
                    .collect()
            }
        }
    }

    /// Reads white noise, bias instability and random walk (see the module docs).
    ///
    /// Only points with at least 20 clusters (m ≤ n/20) are used for N and B, so that each
    /// σ(τ) is known to roughly ±10 % or better; K may use all points. White noise and
    /// quantisation are read only past a tone's reach (module docs).
    pub fn noise_fit(&self, slope_tolerance: f64) -> NoiseFit {
        let slopes = self.slopes();
        let past = self.past_tones(slope_tolerance);
        let reliable = |i: usize| self.m[i] * 20 <= self.n;
        let usable = |i: usize| reliable(i) && past[i];
        let geo_mean = |vals: &[f64]| -> Option<f64> {
            (!vals.is_empty())
                .then(|| (vals.iter().map(|v| v.ln()).sum::<f64>() / vals.len() as f64).exp())
        };
        // Quantisation + white: the first run of reliable points that fall at least as
        // steeply as −1/2 (a flat floor or a rise ends it), the −1 region included.
        let falling: Vec<usize> = (0..self.tau.len())
            .filter(|&i| usable(i) && self.adev[i] > 0.0)
            .skip_while(|&i| slopes[i] > -0.5 + slope_tolerance) // e.g. an anti-alias filter
            .take_while(|&i| slopes[i] <= -0.5 + slope_tolerance)
            .collect();
        let has_white_pt = falling
            .iter()
            .any(|&i| (slopes[i] + 0.5).abs() <= slope_tolerance);
        // a quantisation region: the curve *starts* on −1 ± 2·tol for at least 3 points
        // (quantisation dominates the shortest τ; a steep stretch later in the curve, e.g.
        // a decimation filter's or a vibration's shape, is not one)
        let quant_pts = (0..self.tau.len())
            .skip_while(|&i| reliable(i) && !usable(i))
            .take_while(|&i| usable(i) && (slopes[i] + 1.0).abs() <= 2.0 * slope_tolerance)
            .count();
        let ci = self.ci_fraction();
        // N's relative 1σ: the mean δ of the points it rests on — the sd of an average of
        // correlated estimates is at most the average sd (exact when fully correlated)
        let mean_of = |it: &mut dyn Iterator<Item = f64>| -> Option<f64> {
            let (mut s, mut k) = (0.0, 0usize);
            for v in it {
                s += v;
                k += 1;
            }
            (k > 0).then(|| s / k as f64)
        };
        let (white, quantization, white_ci_fraction) = if quant_pts >= 3 {
            match self.fit_quantization_white(&falling) {
                Some((a, b)) => {
                    let white = (has_white_pt && b > 0.0).then(|| b.sqrt());
                    // δ: mean over the points where the white term dominates σ²
                    let d = white.and_then(|_| {
                        mean_of(
                            &mut falling
                                .iter()
                                .filter(|&&i| b / self.tau[i] >= a / (self.tau[i] * self.tau[i]))
                                .map(|&i| ci[i]),
                        )
                    });
                    (white, (a > 0.0).then(|| (a / 3.0).sqrt()), d)
                }
                None => (None, None, None),
            }
        } else {
            // no quantisation: N from the points on the −1/2 slope (geometric mean)
            let idx: Vec<usize> = (0..self.tau.len())
                .filter(|&i| usable(i) && (slopes[i] + 0.5).abs() <= slope_tolerance)
                .filter(|&i| self.adev[i] > 0.0)
                .collect();
            let pts: Vec<f64> = idx
                .iter()
                .map(|&i| self.adev[i] * self.tau[i].sqrt())
                .collect();
            let d = mean_of(&mut idx.iter().map(|&i| ci[i]));
            (geo_mean(&pts), None, d)
        };

        // Flat minimum: the curve falls (white, quantisation) until it stops falling; the
        // floor is the smallest σ among the reliable points up to just past the first point
        // whose local slope is ≥ 0. Without such a point the floor is not resolved. The
        // floor lies at or after the end of the fitted quantisation/white run (a bump at
        // short τ, e.g. undithered quantisation, is not a bias-instability floor).
        // (past a tone's reach: its ripple minima are no floor)
        let first = falling
            .last()
            .copied()
            .unwrap_or_else(|| past.iter().position(|p| *p).unwrap_or(self.tau.len()));
        let rel: Vec<usize> = (first..self.tau.len()).filter(|&i| reliable(i)).collect();
        let bias_instability = rel
            .iter()
            .position(|&i| i > 0 && slopes[i] >= 0.0)
            .and_then(|p| {
                rel[..=(p + 1).min(rel.len() - 1)]
                    .iter()
                    .copied()
                    .filter(|&i| self.adev[i] > 0.0)
                    .min_by(|&a, &b| self.adev[a].total_cmp(&self.adev[b]))
            })
            .map(|i| BiasInstability {
                value: self.adev[i] / FLICKER_FLOOR,
                tau: self.tau[i],
            });

        let i_min = (0..self.tau.len())
            .filter(|&i| self.adev[i] > 0.0)
            .min_by(|&a, &b| self.adev[a].total_cmp(&self.adev[b]))
            .unwrap_or(0);
        let rw_pts: Vec<f64> = (i_min..self.tau.len())
            .filter(|&i| (slopes[i] - 0.5).abs() <= slope_tolerance && self.adev[i] > 0.0)
            .map(|i| self.adev[i] * (3.0 / self.tau[i]).sqrt())
            .collect();
        let random_walk = geo_mean(&rw_pts);
        NoiseFit {
            white,
            bias_instability,
            random_walk,
            quantization,
            white_ci_fraction,
        }
    }
}

/// Allan curves of all six axes of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuAllan {
    /// Gyro x, y, z (rad/s).
    pub gyro: [AllanCurve; 3],
    /// Accelerometer x, y, z (m/s²).
    pub accel: [AllanCurve; 3],
}

/// Allan deviation of every axis of a log (uses the nominal interval `log.dt`).
pub fn allan_log(log: &ImuLog, opts: &AllanOptions) -> Result<ImuAllan, ImuError> {
    let g = |k: usize| allan_deviation(&log.gyro_axis(k), log.dt, opts);
    let a = |k: usize| allan_deviation(&log.accel_axis(k), log.dt, opts);
    Ok(ImuAllan {
        gyro: [g(0)?, g(1)?, g(2)?],
        accel: [a(0)?, a(1)?, a(2)?],
    })
}
