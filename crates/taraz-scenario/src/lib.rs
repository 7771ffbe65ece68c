//! Simulated alignment scenarios and their Monte-Carlo statistics: the paper's scenario
//! (simulated by `taraz_imu::sim`) and the statistics of the reproduction.
//!
//! The paper gives no site, attitude, rate, duration or noise; the project fixes them
//! (docs/paper-reproduction.md): latitude 34.35° N, longitude 58.68° E, height 1000 m,
//! roll 1°, pitch −2°, yaw 30°, 100 Hz, 600 s, true biases b_a = [250, −200, −250] µg and
//! b_g = [2, 1.5, 2.5] °/h (the printed third gyro value 2 contradicts the paper's
//! tables), white noise of the chosen grade (default tactical: ARW 0.05 °/√h, VRW
//! 0.05 m/s/√h). Biases are constant and the noise white, as the paper's method assumes
//! (the grade presets' bias instability is not simulated).

#![warn(missing_docs)]

pub mod field;

use nalgebra::{Matrix3, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_imu::sim::{reference_attitude, Scenario as ImuScenario, SimIter};
use taraz_imu::units::{ARCSEC, DEG, DEG_PER_H, MICRO_G as UG};
use taraz_imu::{Grade, ImuErrorSpec};
use taraz_sins::error_model::ImuNoise;
use taraz_sins::Attitude;

pub use taraz_align::config::white_noise;
use taraz_align::{AlignConfig, AlignError, AlignResult, Mode, Priors};

/// Published values of the paper's Table 2 (traditional) and Table 3 (proposed):
/// (gyro °/h, accelerometer µg), body x, y, z.
pub const PAPER_TABLE2: ([f64; 3], [f64; 3]) =
    ([1.9439, 1.5188, 2.5972], [506.7384, -220.5678, -247.6113]);
/// See [`PAPER_TABLE2`].
pub const PAPER_TABLE3: ([f64; 3], [f64; 3]) = ([2.0003, 1.4999, 2.4994], [257.0, -228.0, -242.0]);

/// Mode of a scenario run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScenarioMode {
    /// Reference attitude = truth rotated by a random constant ν ~ N(0, σ²) per axis
    /// (drawn per run) plus a fixed `offset` (rad, NED) the filter is not told about.
    KnownAttitude {
        /// Stated 1σ accuracy of the reference, rad.
        sigma: f64,
        /// Extra, unmodelled reference error, rad (NED).
        offset: Vector3<f64>,
    },
    /// Position and zero velocity only.
    UnknownAttitude,
}

/// A static-alignment scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Site.
    pub position: Geodetic,
    /// True Euler angles [roll, pitch, yaw], rad.
    pub euler: Vector3<f64>,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Duration, s.
    pub duration: f64,
    /// True accelerometer bias, body, m/s².
    pub accel_bias: Vector3<f64>,
    /// True gyro bias, body, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// IMU white noise (isotropic).
    pub noise: ImuNoise,
    /// Grade name (for output).
    pub grade: String,
    /// Mode.
    pub mode: ScenarioMode,
    /// Filter priors.
    pub priors: Priors,
    /// Earth model.
    pub earth: Earth,
}

/// Parse a grade name (`navigation`, `tactical`, `industrial-mems`, `consumer-mems`).
pub fn grade_from_name(name: &str) -> Option<Grade> {
    Grade::ALL.into_iter().find(|g| g.name() == name)
}

/// White-noise densities of a grade preset (no bias random walk: the paper's constant
/// biases).
pub fn grade_noise(grade: Grade) -> Result<ImuNoise, AlignError> {
    let s = grade.spec();
    white_noise(s.gyro.white, s.accel.white)
}

impl Scenario {
    /// The paper's scenario, tactical white noise, known attitude to 0.01″, 600 s.
    pub fn paper() -> Self {
        let tactical = Grade::Tactical.spec();
        Self {
            position: Geodetic::from_degrees(34.35, 58.68, 1000.0),
            euler: Vector3::new(1.0 * DEG, -2.0 * DEG, 30.0 * DEG),
            rate_hz: 100.0,
            duration: 600.0,
            accel_bias: Vector3::new(250.0, -200.0, -250.0) * UG,
            gyro_bias: Vector3::new(2.0, 1.5, 2.5) * DEG_PER_H,
            noise: ImuNoise::isotropic(tactical.accel.white, tactical.gyro.white, 0.0, 0.0)
                .unwrap_or_else(|_| unreachable!("the tactical preset's densities are valid")),
            grade: Grade::Tactical.name().to_string(),
            mode: ScenarioMode::KnownAttitude {
                sigma: 0.01 * ARCSEC,
                offset: Vector3::zeros(),
            },
            priors: Priors::default(),
            earth: Earth::default(),
        }
    }

    /// Same scenario with another grade's white noise.
    pub fn with_grade(mut self, grade: Grade) -> Result<Self, AlignError> {
        self.noise = grade_noise(grade)?;
        self.grade = grade.name().to_string();
        Ok(self)
    }

    /// True attitude.
    pub fn truth(&self) -> Attitude {
        Attitude::from_euler(self.euler[0], self.euler[1], self.euler[2])
    }

    /// True C_b^n.
    pub fn truth_c_b_n(&self) -> Matrix3<f64> {
        self.truth().c_b_n()
    }

    /// Number of samples: `duration · rate + 1` (both ends included, so the span is
    /// exactly `duration`).
    pub fn samples(&self) -> usize {
        (self.duration * self.rate_hz).round() as usize + 1
    }

    /// White-noise bounds on the bias std after T: (VRW/√T m/s², ARW/√T rad/s), largest
    /// axis.
    pub fn bounds(&self) -> (f64, f64) {
        (
            self.noise.accel_vrw().max() / self.duration.sqrt(),
            self.noise.gyro_arw().max() / self.duration.sqrt(),
        )
    }

    /// Reference attitude of run `seed` (known mode) with its stated σ: the truth rotated
    /// by a random constant ν ~ N(0, σ²) per axis plus the fixed `offset`
    /// (`taraz_imu::sim::reference_attitude`).
    pub fn reference(&self, seed: u64) -> Option<(Attitude, f64)> {
        match self.mode {
            ScenarioMode::KnownAttitude { sigma, offset } => Some((
                reference_attitude(&self.truth(), sigma, &offset, seed),
                sigma,
            )),
            ScenarioMode::UnknownAttitude => None,
        }
    }

    /// Aligner configuration of run `seed`.
    pub fn config(&self, seed: u64) -> AlignConfig {
        let mode = match self.reference(seed) {
            Some((reference, sigma)) => Mode::KnownAttitude {
                reference: reference.c_b_n(),
                sigma,
            },
            None => Mode::UnknownAttitude,
        };
        let mut cfg = AlignConfig::new(self.position, mode, self.noise);
        cfg.earth = self.earth;
        cfg.priors = self.priors;
        cfg
    }

    /// The IMU scenario of run `seed` for `taraz_imu`'s simulator: at rest, constant
    /// biases, white noise of [`Self::noise`].
    pub fn imu_scenario(&self, seed: u64) -> ImuScenario {
        let spec = ImuErrorSpec::white_noise(
            self.noise.gyro_arw().max() / taraz_imu::units::DEG_PER_SQRT_H,
            self.noise.accel_vrw().max() / taraz_imu::units::MPS_PER_SQRT_H,
        )
        .with_accel_bias(self.accel_bias)
        .with_gyro_bias(self.gyro_bias);
        let mut s = ImuScenario::new(
            self.position,
            self.truth(),
            self.samples() as f64 / self.rate_hz,
            self.rate_hz,
            spec,
            seed,
        );
        s.earth = self.earth;
        s
    }

    /// The simulated IMU stream of run `seed` (constant memory).
    pub fn stream(&self, seed: u64) -> Result<SimIter, AlignError> {
        self.imu_scenario(seed)
            .iter()
            .map_err(|e| AlignError::Config(format!("scenario: {e}")))
    }

    /// One run of both aligners.
    pub fn run(&self, seed: u64) -> Result<RunOutcome, AlignError> {
        self.run_with(seed, &self.config(seed))
    }

    /// One run of both aligners with a given configuration.
    pub fn run_with(&self, seed: u64, cfg: &AlignConfig) -> Result<RunOutcome, AlignError> {
        let (traditional, proposed) = taraz_align::align_both(self.stream(seed)?, cfg)?;
        let truth = self.truth();
        Ok(RunOutcome {
            traditional: MethodOutcome::new(
                traditional,
                cfg,
                &truth,
                &self.accel_bias,
                &self.gyro_bias,
            ),
            proposed: MethodOutcome::new(proposed, cfg, &truth, &self.accel_bias, &self.gyro_bias),
        })
    }
}

/// One aligner's result with its errors against the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodOutcome {
    /// The aligner's result.
    pub result: AlignResult,
    /// Euler errors [roll, pitch, yaw] (estimate − truth), rad.
    pub euler_error: Vector3<f64>,
    /// NEES of the observable bias components and its dimension.
    pub nees: Option<(f64, usize)>,
    /// What the method's report claims (`taraz_align::report::MethodReport`, the rule
    /// every output follows: no heading above `HEADING_SIGMA_LIMIT` or with the gyro-bias
    /// limit at the Earth rate).
    pub claims: field::Claims,
    /// NEES of the attitude error over the claimed components and its dimension
    /// ([`field::claimed_attitude_nees`]: tilt with roll and pitch, heading only where
    /// claimed).
    pub attitude_nees: Option<(f64, usize)>,
}

impl MethodOutcome {
    fn new(
        result: AlignResult,
        cfg: &AlignConfig,
        truth: &Attitude,
        ba: &Vector3<f64>,
        bg: &Vector3<f64>,
    ) -> Self {
        let euler_error = result.attitude.euler_error_against(truth);
        let nees = result.bias_nees(ba, bg);
        let claims = field::Claims::of(&result, cfg);
        let attitude_nees = field::claimed_attitude_nees(&result, &claims, truth);
        Self {
            result,
            euler_error,
            nees,
            claims,
            attitude_nees,
        }
    }
}

/// Both aligners' outcomes of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Traditional 15-state EKF.
    pub traditional: MethodOutcome,
    /// Proposed method.
    pub proposed: MethodOutcome,
}

/// Mean and std (N−1) per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat3 {
    /// Mean.
    pub mean: Vector3<f64>,
    /// Sample standard deviation.
    pub std: Vector3<f64>,
}

fn stat3(v: &[Vector3<f64>]) -> Stat3 {
    let n = v.len().max(1) as f64;
    let mean = v.iter().fold(Vector3::zeros(), |a, b| a + b) / n;
    let var = v.iter().fold(Vector3::zeros(), |a, b| {
        a + (b - mean).component_mul(&(b - mean))
    }) / (n - 1.0).max(1.0);
    Stat3 {
        mean,
        std: var.map(f64::sqrt),
    }
}

/// Monte-Carlo statistics of one method (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct MethodStats {
    /// Accelerometer-bias estimates, m/s².
    pub accel_bias: Stat3,
    /// Gyro-bias estimates, rad/s.
    pub gyro_bias: Stat3,
    /// Mean of the reported 1σ, [b_a (m/s²); b_g (rad/s)].
    pub mean_sigma: [f64; 6],
    /// Euler errors [roll, pitch, yaw], rad.
    pub euler_error: Stat3,
    /// Mean NEES over runs (observable components).
    pub nees_mean: f64,
    /// Mean NEES dimension.
    pub nees_dim: f64,
    /// 95 % band of the mean NEES for this number of runs.
    pub nees_band: (f64, f64),
    /// Fraction of runs flagging each bias component unobservable.
    pub unobservable_fraction: [f64; 6],
    /// Mean attitude NEES over runs (the claimed components, see
    /// [`MethodOutcome::attitude_nees`]).
    pub attitude_nees_mean: f64,
    /// Mean attitude-NEES dimension.
    pub attitude_nees_dim: f64,
    /// 95 % band of the mean attitude NEES for this number of runs.
    pub attitude_nees_band: (f64, f64),
    /// Mean reported 1σ of the attitude error ε [N, E, D], rad, over the runs that claim
    /// the component (N, E with roll and pitch, D with the heading); `None` when none does.
    pub attitude_sigma: [Option<f64>; 3],
    /// Runs.
    pub runs: usize,
    /// Runs whose report claims the heading.
    pub heading_claimed: usize,
}

/// Mean of per-run NEES values `(nees, dim)` and the 95 % two-sided band of that mean:
/// the sum over N runs is χ²(Σ dim), so the band is χ²₀.₀₂₅,₀.₉₇₅(Σ dim)/N. Returns
/// (mean, mean dimension, band); NaN when there are no runs.
pub fn nees_summary(nees: &[(f64, usize)]) -> (f64, f64, (f64, f64)) {
    let runs = nees.len();
    if runs == 0 {
        return (f64::NAN, 0.0, (f64::NAN, f64::NAN));
    }
    let n = runs as f64;
    let m = nees.iter().map(|x| x.0).sum::<f64>() / n;
    let dof: usize = nees.iter().map(|x| x.1).sum();
    let q = |p: f64| taraz_filter::chi2_quantile(p, dof as f64).unwrap_or(f64::NAN) / n;
    (m, dof as f64 / n, (q(0.025), q(0.975)))
}

/// Across-run traces of the bias errors of one method, per update time (from the
/// recorded histories; the shortest history sets the length).
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryTrace {
    /// Update times, s (of the first run).
    pub t: Vec<f64>,
    /// Per bias component [b_a; b_g]: across-run std (N−1) of the error, SI.
    pub spread: [Vec<f64>; 6],
    /// Per bias component: mean reported 1σ, SI.
    pub mean_sigma: [Vec<f64>; 6],
    /// Mean over the N runs of Σ_c ((b̂_c − b_c)/σ_c)² (divided by N): a χ²(6)/N-mean
    /// when the σ are honest and the biases uncorrelated.
    pub nees: Vec<f64>,
    /// Number of runs.
    pub runs: usize,
}

/// Bias-error traces over runs from their histories against the true `[b_a; b_g]`. The
/// NEES uses the marginal variances (the diagonal the history keeps), so its χ²(6) band
/// is exact only for uncorrelated biases. Errors when there are fewer than 2 runs.
pub fn history_trace(
    histories: &[&[taraz_align::HistoryRow]],
    truth: &nalgebra::Vector6<f64>,
) -> Result<HistoryTrace, AlignError> {
    let runs = histories.len();
    if runs < 2 {
        return Err(AlignError::Config(format!(
            "history_trace needs at least 2 runs (got {runs})"
        )));
    }
    let n = runs as f64;
    let len = histories.iter().map(|h| h.len()).min().unwrap_or(0);
    let t: Vec<f64> = histories[0].iter().take(len).map(|r| r.t).collect();
    let mut spread: [Vec<f64>; 6] = Default::default();
    let mut mean_sigma: [Vec<f64>; 6] = Default::default();
    let mut nees = vec![0.0; len];
    for k in 0..len {
        for c in 0..6 {
            let e: Vec<f64> = histories.iter().map(|h| h[k].bias[c] - truth[c]).collect();
            let m = e.iter().sum::<f64>() / n;
            let var = e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
            spread[c].push(var.sqrt());
            mean_sigma[c].push(histories.iter().map(|h| h[k].bias_sigma[c]).sum::<f64>() / n);
        }
        nees[k] = histories
            .iter()
            .map(|h| {
                (0..6)
                    .map(|c| ((h[k].bias[c] - truth[c]) / h[k].bias_sigma[c]).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n;
    }
    Ok(HistoryTrace {
        t,
        spread,
        mean_sigma,
        nees,
        runs,
    })
}

/// Statistics over runs for one method.
pub fn method_stats(outcomes: &[&MethodOutcome]) -> MethodStats {
    let ba: Vec<_> = outcomes.iter().map(|o| o.result.accel_bias).collect();
    let bg: Vec<_> = outcomes.iter().map(|o| o.result.gyro_bias).collect();
    let ee: Vec<_> = outcomes.iter().map(|o| o.euler_error).collect();
    let n = outcomes.len().max(1) as f64;
    let mut mean_sigma = [0.0; 6];
    let mut unobs = [0.0; 6];
    for o in outcomes {
        let s = o.result.bias_sigma();
        for i in 0..6 {
            mean_sigma[i] += s[i] / n;
            if !o.result.observability[i].observable {
                unobs[i] += 1.0 / n;
            }
        }
    }
    let nees: Vec<(f64, usize)> = outcomes.iter().filter_map(|o| o.nees).collect();
    let (nees_mean, nees_dim, nees_band) = nees_summary(&nees);
    let att: Vec<(f64, usize)> = outcomes.iter().filter_map(|o| o.attitude_nees).collect();
    let (attitude_nees_mean, attitude_nees_dim, attitude_nees_band) = nees_summary(&att);
    let claimed = |i: usize, o: &&MethodOutcome| {
        let c = o.claims.attitude;
        if i < 2 {
            c[0] && c[1]
        } else {
            c[2]
        }
    };
    let attitude_sigma = std::array::from_fn(|i| {
        let s: Vec<f64> = outcomes
            .iter()
            .filter(|o| claimed(i, o))
            .map(|o| o.result.attitude.sigma()[i])
            .collect();
        (!s.is_empty()).then(|| s.iter().sum::<f64>() / s.len() as f64)
    });
    let heading_claimed = outcomes.iter().filter(|o| claimed(2, o)).count();
    MethodStats {
        accel_bias: stat3(&ba),
        gyro_bias: stat3(&bg),
        mean_sigma,
        euler_error: stat3(&ee),
        nees_mean,
        nees_dim,
        nees_band,
        unobservable_fraction: unobs,
        attitude_nees_mean,
        attitude_nees_dim,
        attitude_nees_band,
        attitude_sigma,
        runs: outcomes.len(),
        heading_claimed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;
    use taraz_align::HistoryRow;

    fn row(t: f64, bias: Vector6<f64>, sigma: f64) -> HistoryRow {
        HistoryRow {
            t,
            euler: Vector3::zeros(),
            attitude_sigma: Vector3::repeat(1e-3),
            bias,
            bias_sigma: Vector6::repeat(sigma),
        }
    }

    /// Three runs (so /N, /(N−1) and no normalisation all differ) with per-run NEES
    /// 6, 24 and 54 at σ = 1 (errors 1, 2, 3 on every component): mean 28.
    #[test]
    fn history_trace_nees_is_the_mean_over_runs() {
        let truth = Vector6::repeat(5.0);
        let runs: Vec<Vec<HistoryRow>> = [1.0, 2.0, 3.0]
            .iter()
            .map(|e| vec![row(1.0, truth.add_scalar(*e), 1.0), row(2.0, truth, 0.5)])
            .collect();
        let refs: Vec<&[HistoryRow]> = runs.iter().map(Vec::as_slice).collect();
        let tr = history_trace(&refs, &truth).unwrap();
        assert_eq!(tr.runs, 3);
        assert_eq!(tr.t, vec![1.0, 2.0]);
        assert!((tr.nees[0] - 28.0).abs() < 1e-12, "{}", tr.nees[0]);
        assert_eq!(tr.nees[1], 0.0);
        // across-run std of errors 1, 2, 3 (N−1): 1; mean σ 1 then 0.5
        for c in 0..6 {
            assert!((tr.spread[c][0] - 1.0).abs() < 1e-12);
            assert_eq!(tr.mean_sigma[c], vec![1.0, 0.5]);
        }
        assert!(history_trace(&refs[..1], &truth).is_err());
    }

    #[test]
    fn nees_summary_is_the_mean_with_the_chi2_band_of_the_mean() {
        let (m, dim, (lo, hi)) = nees_summary(&[(6.0, 6), (3.0, 6), (9.0, 3)]);
        assert!((m - 6.0).abs() < 1e-12, "{m}");
        assert!((dim - 5.0).abs() < 1e-12);
        let q = |p| taraz_filter::chi2_quantile(p, 15.0).unwrap() / 3.0;
        assert!((lo - q(0.025)).abs() < 1e-12 && (hi - q(0.975)).abs() < 1e-12);
        assert!(nees_summary(&[]).0.is_nan());
    }

    /// A short unknown-attitude Monte-Carlo: the attitude NEES statistics come from
    /// `MethodOutcome::attitude_nees` (mean over runs) and the mean σ from the results.
    #[test]
    fn method_stats_carries_the_attitude_nees() {
        let mut s = Scenario::paper();
        s.duration = 20.0;
        s.mode = ScenarioMode::UnknownAttitude;
        let outs: Vec<RunOutcome> = (1..4).map(|k| s.run(k).unwrap()).collect();
        let p: Vec<&MethodOutcome> = outs.iter().map(|o| &o.proposed).collect();
        let st = method_stats(&p);
        let att: Vec<(f64, usize)> = p.iter().filter_map(|o| o.attitude_nees).collect();
        assert_eq!(att.len(), 3);
        let mean = att.iter().map(|x| x.0).sum::<f64>() / 3.0;
        assert!((st.attitude_nees_mean - mean).abs() < 1e-12 * mean.max(1.0));
        for i in 0..2 {
            let sig = p.iter().map(|o| o.result.attitude.sigma()[i]).sum::<f64>() / 3.0;
            assert!((st.attitude_sigma[i].unwrap() - sig).abs() < 1e-15);
        }
        assert!(st.attitude_nees_band.0 < st.attitude_nees_band.1);
    }

    /// The attitude NEES counts what the report claims (one rule with the field Monte
    /// Carlo and the `align` output): unknown attitude over 20 s leaves the heading σ at
    /// tens of degrees — above `HEADING_SIGMA_LIMIT` (10°) but below the old 90° cut — so
    /// no run claims the heading and the NEES has the tilt's 2 dof; with the attitude
    /// given, every run claims it (3 dof).
    #[test]
    fn attitude_nees_counts_only_the_claimed_heading() {
        use taraz_align::report::{MethodReport, HEADING_SIGMA_LIMIT};
        let mut s = Scenario::paper();
        s.duration = 20.0;
        for (mode, claimed) in [(ScenarioMode::UnknownAttitude, false), (s.mode, true)] {
            s.mode = mode;
            let outs: Vec<RunOutcome> = (1..4).map(|k| s.run(k).unwrap()).collect();
            for o in outs.iter().flat_map(|o| [&o.traditional, &o.proposed]) {
                let sd = o.result.attitude.sigma()[2];
                if !claimed {
                    // the case the old σ < 90° rule got wrong
                    assert!(sd > HEADING_SIGMA_LIMIT && sd < std::f64::consts::FRAC_PI_2);
                }
                // the same verdict as the report the user reads
                let rep = MethodReport::new(&o.result, &s.config(1));
                assert_eq!(rep.attitude_sigma()[2].is_some(), claimed);
                assert_eq!(o.claims.attitude, [true, true, claimed]);
                assert_eq!(o.attitude_nees.unwrap().1, 2 + claimed as usize);
            }
            for m in ["traditional", "proposed"] {
                let p: Vec<&MethodOutcome> = outs
                    .iter()
                    .map(|o| {
                        if m == "proposed" {
                            &o.proposed
                        } else {
                            &o.traditional
                        }
                    })
                    .collect();
                let st = method_stats(&p);
                assert_eq!(st.runs, 3);
                assert_eq!(st.heading_claimed, if claimed { 3 } else { 0 }, "{m}");
                assert_eq!(st.attitude_nees_dim, 2.0 + claimed as u8 as f64, "{m}");
                assert_eq!(st.attitude_sigma[2].is_some(), claimed, "{m}");
            }
        }
    }
}
