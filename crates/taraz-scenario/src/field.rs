//! Field-mode (unknown-attitude) Monte Carlo with honest NEES: every run draws its true
//! biases from the filter's own bias prior, so the σ a method prints (which carries that
//! prior) is tested against errors of the size it claims. A Monte Carlo that keeps the
//! biases fixed while the σ carries the prior only shows that the σ is conservative.
//!
//! Per run `seed`: true b_a ~ N(0, σ_ba² I), b_g ~ N(0, σ_bg² I) (body, the simulator's
//! turn-on draw, `taraz_imu::sim::TurnOn`), white noise of the scenario, the scenario's
//! true attitude (the unknown mode claims nothing about it); the coarse, traditional and
//! proposed aligners run on the same stream. NEES are taken over the components each
//! method claims, as its report tells the user ([`Claims`], from
//! `taraz_align::report::MethodReport`): the bias components it calls observable, roll and
//! pitch, and the heading only where it is observable (σ ≤ `HEADING_SIGMA_LIMIT`, gyro-bias
//! limit below the Earth rate; the same rule for every method).
//!
//! The grid ([`FieldCell`]): grade (white noise and datasheet turn-on bias σ), prior
//! level (tight = 0.1×, default = 1×, loose = 10× the grade's turn-on σ, gyro and
//! accelerometer alike), duration. See docs/paper-reproduction.md (field-mode grid).

use nalgebra::Vector3;
use taraz_align::{AlignError, Method, Mode, Priors};
use taraz_imu::sim::Scenario as ImuScenario;
use taraz_imu::{Grade, ImuErrorSpec};

use crate::{nees_summary, MethodOutcome, Scenario, ScenarioMode};

/// The static methods the field Monte Carlo checks, in output order.
pub const FIELD_METHODS: [Method; 3] = [Method::Coarse, Method::Traditional, Method::Proposed];

/// Bias-prior level of a grid cell, relative to the grade's datasheet turn-on σ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PriorLevel {
    /// 0.1 × the datasheet σ.
    Tight,
    /// The datasheet σ.
    Default,
    /// 10 × the datasheet σ.
    Loose,
}

impl PriorLevel {
    /// Every level, in output order.
    pub const ALL: [PriorLevel; 3] = [PriorLevel::Tight, PriorLevel::Default, PriorLevel::Loose];

    /// Factor on the datasheet σ.
    pub fn factor(self) -> f64 {
        match self {
            PriorLevel::Tight => 0.1,
            PriorLevel::Default => 1.0,
            PriorLevel::Loose => 10.0,
        }
    }

    /// Name (`tight`, `default`, `loose`).
    pub fn name(self) -> &'static str {
        match self {
            PriorLevel::Tight => "tight",
            PriorLevel::Default => "default",
            PriorLevel::Loose => "loose",
        }
    }
}

/// One cell of the field-mode grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldCell {
    /// Grade: white noise and datasheet turn-on bias σ.
    pub grade: Grade,
    /// Bias-prior level.
    pub prior: PriorLevel,
    /// Duration, s.
    pub duration: f64,
    /// Sample rate, Hz (the white-noise densities make the statistics rate-independent;
    /// tests use a low rate for speed).
    pub rate_hz: f64,
}

impl FieldCell {
    /// Bias priors of the cell: the grade's turn-on σ times the level's factor (velocity
    /// prior unchanged).
    pub fn priors(&self) -> Priors {
        let spec = self.grade.spec();
        let k = self.prior.factor();
        Priors {
            accel_bias: k * spec.accel.bias_sigma,
            gyro_bias: k * spec.gyro.bias_sigma,
            ..Priors::default()
        }
    }

    /// The paper's site and attitude with the cell's grade, priors, duration and rate, in
    /// the unknown-attitude mode (the fixed biases of [`Scenario`] are not used: each run
    /// draws its own, see [`field_run`]).
    pub fn scenario(&self) -> Result<Scenario, AlignError> {
        let mut s = Scenario::paper().with_grade(self.grade)?;
        s.duration = self.duration;
        s.rate_hz = self.rate_hz;
        s.mode = ScenarioMode::UnknownAttitude;
        s.priors = self.priors();
        Ok(s)
    }
}

/// White-noise floor of the heading σ after `duration` s at rest (rad):
/// σ_ψ = √(ARW²/T + (4·VRW/(g·T^1.5))²)/(Ω cos L) — what no method can beat without a
/// bias-free gyro.
pub fn heading_floor(s: &Scenario) -> f64 {
    let t = s.duration;
    let g = s.earth.gravity(s.position.lat, s.position.height);
    let arw = s.noise.gyro_arw().max();
    let vrw = s.noise.accel_vrw().max();
    let v = 4.0 * vrw / (g * t.powf(1.5));
    (arw * arw / t + v * v).sqrt() / (s.earth.omega_ie * s.position.lat.cos())
}

/// Attitude error split into tilt and heading, `[ε_N, ε_E, ε_D]` (rad), valid for any
/// heading error: the error rotation E = Ĉ Cᵀ = exp(−[ε×]) is factored as a rotation
/// about a horizontal axis (the tilt, read from E e_D) after one about the down axis (the
/// heading, the rest). For small errors it equals ε = −log(Ĉ Cᵀ) to first order; for a
/// heading error of tens of degrees (an unobservable heading) the log mixes heading into
/// the level components, this split does not.
pub fn tilt_heading_error(
    estimate: &nalgebra::Matrix3<f64>,
    truth: &nalgebra::Matrix3<f64>,
) -> Vector3<f64> {
    let e = estimate * truth.transpose();
    let u = e.column(2).into_owned(); // E e_D
    let s = (u[0] * u[0] + u[1] * u[1]).sqrt().min(1.0);
    let theta = s.atan2(u[2]); // angle between E e_D and e_D
    let k = if s > 1e-300 { theta / s } else { 1.0 };
    let eps_t = Vector3::new(u[1] * k, -u[0] * k, 0.0);
    // E = R_tilt R_z: R_z = R_tilt^T E, R_tilt = exp(−[ε_t×])
    let r_tilt = nalgebra::Rotation3::new(-eps_t);
    let rz = r_tilt.matrix().transpose() * e;
    Vector3::new(eps_t[0], eps_t[1], -rz[(1, 0)].atan2(rz[(0, 0)]))
}

/// What a method's report claims ([`taraz_align::report::MethodReport`]): attitude
/// [roll, pitch, heading] (the tilt [ε_N, ε_E] with roll and pitch, ε_D with the heading)
/// and bias [b_a; b_g] components whose value it prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Claims {
    /// Roll, pitch, heading claimed.
    pub attitude: [bool; 3],
    /// Bias components claimed (observable verdicts).
    pub bias: [bool; 6],
}

impl Claims {
    /// The claims of the report on `r` run with `cfg`.
    pub fn of(r: &taraz_align::AlignResult, cfg: &taraz_align::AlignConfig) -> Self {
        let rep = taraz_align::report::MethodReport::new(r, cfg);
        let att = rep.attitude_sigma();
        let observable = |c: taraz_align::report::Component| {
            rep.verdicts
                .iter()
                .any(|v| v.component == c && v.observable)
        };
        use taraz_align::report::Component;
        Self {
            attitude: [
                att[0].is_some() && observable(Component::Roll),
                att[1].is_some() && observable(Component::Pitch),
                att[2].is_some(),
            ],
            bias: std::array::from_fn(|i| {
                observable(if i < 3 {
                    Component::AccelBias(i)
                } else {
                    Component::GyroBias(i - 3)
                })
            }),
        }
    }
}

/// NEES of the [`tilt_heading_error`] over the claimed components ([`Claims`]: the tilt
/// with roll and pitch, ε_D with the heading), with the result's attitude covariance.
pub fn field_attitude_nees(
    o: &MethodOutcome,
    claims: &Claims,
    truth: &taraz_sins::Attitude,
) -> Option<(f64, usize)> {
    claimed_attitude_nees(&o.result, claims, truth)
}

/// [`field_attitude_nees`] of a bare result: the one NEES over what the report claims,
/// also behind [`MethodOutcome::attitude_nees`] (the `monte-carlo` command).
pub fn claimed_attitude_nees(
    r: &taraz_align::AlignResult,
    claims: &Claims,
    truth: &taraz_sins::Attitude,
) -> Option<(f64, usize)> {
    let a = &r.attitude;
    let e = tilt_heading_error(&a.c_b_n(), &truth.c_b_n());
    let c = claims.attitude;
    let idx: Vec<usize> = (0..3)
        .filter(|&i| if i < 2 { c[0] && c[1] } else { c[2] })
        .collect();
    if idx.is_empty() {
        return None;
    }
    let k = idx.len();
    let p = nalgebra::DMatrix::from_fn(k, k, |r, c| a.cov[(idx[r], idx[c])]);
    let ev = nalgebra::DVector::from_fn(k, |r, _| e[idx[r]]);
    let chol = p.cholesky()?;
    Some((ev.dot(&chol.solve(&ev)), k))
}

/// One field run: the true biases drawn and each method's outcome (or its error).
#[derive(Debug, Clone)]
pub struct FieldRun {
    /// True accelerometer bias drawn for this run, body, m/s².
    pub accel_bias: Vector3<f64>,
    /// True gyro bias drawn for this run, body, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Per method of [`FIELD_METHODS`], in order.
    pub outcomes: Vec<Result<MethodOutcome, AlignError>>,
    /// What each successful outcome's report claims (same order; `None` for a failure).
    pub claims: Vec<Option<Claims>>,
}

/// One unknown-attitude run of [`FIELD_METHODS`] on `s` with biases drawn from
/// `s.priors` (seeded by `seed`).
pub fn field_run(s: &Scenario, seed: u64) -> Result<FieldRun, AlignError> {
    field_run_with_draw(s, seed, &s.priors)
}

fn field_stream(
    s: &Scenario,
    seed: u64,
    draw: &Priors,
) -> Result<taraz_imu::sim::SimIter, AlignError> {
    let mut spec = ImuErrorSpec::white_noise(
        s.noise.gyro_arw().max() / taraz_imu::units::DEG_PER_SQRT_H,
        s.noise.accel_vrw().max() / taraz_imu::units::MPS_PER_SQRT_H,
    );
    spec.gyro.bias_sigma = draw.gyro_bias;
    spec.accel.bias_sigma = draw.accel_bias;
    let mut imu = ImuScenario::new(
        s.position,
        s.truth(),
        s.samples() as f64 / s.rate_hz,
        s.rate_hz,
        spec,
        seed,
    );
    imu.earth = s.earth;
    imu.iter()
        .map_err(|e| AlignError::Config(format!("scenario: {e}")))
}

/// The true (accelerometer m/s², gyro rad/s) biases run `seed` of [`field_run`] draws.
pub fn drawn_biases(s: &Scenario, seed: u64) -> Result<(Vector3<f64>, Vector3<f64>), AlignError> {
    let t = field_stream(s, seed, &s.priors)?.turn_on();
    Ok((t.accel_bias, t.gyro_bias))
}

/// [`field_run`] with the true biases drawn from `draw` instead of the filter's priors
/// (e.g. zero, to show what a fixed-bias Monte Carlo cannot see).
pub fn field_run_with_draw(s: &Scenario, seed: u64, draw: &Priors) -> Result<FieldRun, AlignError> {
    if s.mode != ScenarioMode::UnknownAttitude {
        return Err(AlignError::Config(
            "field_run: the field Monte Carlo is the unknown-attitude mode".into(),
        ));
    }
    let stream = field_stream(s, seed, draw)?;
    let turn_on = stream.turn_on();
    let mut cfg = s.config(seed);
    cfg.mode = Mode::UnknownAttitude;
    let truth = s.truth();
    let results = taraz_align::align_methods(stream, &cfg, &FIELD_METHODS)?;
    let outcomes: Vec<Result<MethodOutcome, AlignError>> = results
        .into_iter()
        .map(|r| {
            r.map(|r| MethodOutcome::new(r, &cfg, &truth, &turn_on.accel_bias, &turn_on.gyro_bias))
        })
        .collect();
    let claims = outcomes
        .iter()
        .map(|o| o.as_ref().ok().map(|o| o.claims))
        .collect();
    Ok(FieldRun {
        accel_bias: turn_on.accel_bias,
        gyro_bias: turn_on.gyro_bias,
        outcomes,
        claims,
    })
}

/// A mean NEES over runs with its two-sided band for the run count and dof
/// ([`nees_summary`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeesStat {
    /// Mean NEES over the runs that had one.
    pub mean: f64,
    /// Mean dimension.
    pub dim: f64,
    /// Band of the mean at the requested level.
    pub band: (f64, f64),
    /// Runs that contributed.
    pub runs: usize,
}

impl NeesStat {
    /// Mean of per-run `(nees, dim)` with the band of probability `level` (two-sided):
    /// the sum over N runs is χ²(Σ dim). `None` when no run contributed.
    pub fn of(nees: &[(f64, usize)], level: f64) -> Option<Self> {
        if nees.is_empty() {
            return None;
        }
        let (mean, dim, _) = nees_summary(nees);
        let n = nees.len() as f64;
        let dof: usize = nees.iter().map(|x| x.1).sum();
        let p = (1.0 - level) / 2.0;
        let q = |p: f64| taraz_filter::chi2_quantile(p, dof as f64).unwrap_or(f64::NAN) / n;
        Some(Self {
            mean,
            dim,
            band: (q(p), q(1.0 - p)),
            runs: nees.len(),
        })
    }

    /// Whether the mean lies inside the band.
    pub fn inside(&self) -> bool {
        self.mean >= self.band.0 && self.mean <= self.band.1
    }
}

/// Field statistics of one method over the runs of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldMethodStats {
    /// The method.
    pub method: Method,
    /// Attitude NEES (claimed components, [`Claims`]).
    pub attitude: Option<NeesStat>,
    /// Level (ε_N, ε_E) NEES alone, 2 dof.
    pub level: Option<NeesStat>,
    /// Heading (ε_D) NEES alone, 1 dof, over the runs that claim the heading.
    pub heading: Option<NeesStat>,
    /// Bias NEES (claimed components).
    pub bias: Option<NeesStat>,
    /// Per bias component [b_a; b_g] (body): its own 1-dof NEES over the runs that claim
    /// it (to tell which component breaks a bias NEES).
    pub bias_component: [Option<NeesStat>; 6],
    /// Smallest reported σ of ε_D over the runs, rad.
    pub heading_sigma_min: f64,
    /// Mean reported σ of ε_D, rad.
    pub heading_sigma_mean: f64,
    /// RMS of the ε_D error over the runs, rad.
    pub heading_error_rms: f64,
    /// Runs in which the method failed (their errors are not in the statistics).
    pub failures: usize,
    /// First failure message, if any.
    pub first_failure: Option<String>,
}

/// Statistics of one grid cell.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldCellStats {
    /// The cell.
    pub cell: FieldCell,
    /// Runs.
    pub runs: usize,
    /// White-noise heading floor ([`heading_floor`]), rad.
    pub heading_floor: f64,
    /// Per method of [`FIELD_METHODS`].
    pub methods: Vec<FieldMethodStats>,
}

/// Statistics over field runs, with NEES bands of probability `level` (0.95 for the
/// acceptance band).
pub fn field_stats(
    cell: FieldCell,
    s: &Scenario,
    runs: &[FieldRun],
    level_p: f64,
) -> FieldCellStats {
    let truth = s.truth();
    let methods = FIELD_METHODS
        .iter()
        .enumerate()
        .map(|(k, &method)| {
            // the successful runs: (run, outcome, claims)
            let ok: Vec<(&FieldRun, &MethodOutcome, Claims)> = runs
                .iter()
                .filter_map(|r| {
                    let o = r.outcomes.get(k)?.as_ref().ok()?;
                    let c = r.claims.get(k).copied().flatten()?;
                    Some((r, o, c))
                })
                .collect();
            let first_failure = runs
                .iter()
                .find_map(|r| r.outcomes.get(k).and_then(|o| o.as_ref().err()))
                .map(|e| e.to_string());
            let att: Vec<(f64, usize)> = ok
                .iter()
                .filter_map(|(_, o, c)| field_attitude_nees(o, c, &truth))
                .collect();
            let err = |r: &FieldRun, o: &MethodOutcome, i: usize| {
                let (est, tru) = if i < 3 {
                    (o.result.accel_bias[i], r.accel_bias[i])
                } else {
                    (o.result.gyro_bias[i - 3], r.gyro_bias[i - 3])
                };
                est - tru
            };
            // bias NEES over the claimed components, with their joint covariance
            let bias: Vec<(f64, usize)> = ok
                .iter()
                .filter_map(|(r, o, c)| {
                    let idx: Vec<usize> = (0..6).filter(|&i| c.bias[i]).collect();
                    if idx.is_empty() {
                        return None;
                    }
                    let n = idx.len();
                    let p = nalgebra::DMatrix::from_fn(n, n, |a, b| {
                        o.result.bias_cov[(idx[a], idx[b])]
                    });
                    let e = nalgebra::DVector::from_fn(n, |a, _| err(r, o, idx[a]));
                    p.cholesky().map(|ch| (e.dot(&ch.solve(&e)), n))
                })
                .collect();
            let bias_component: [Option<NeesStat>; 6] = std::array::from_fn(|i| {
                let v: Vec<(f64, usize)> = ok
                    .iter()
                    .filter(|(_, _, c)| c.bias[i])
                    .map(|(r, o, _)| (err(r, o, i).powi(2) / o.result.bias_cov[(i, i)], 1))
                    .collect();
                NeesStat::of(&v, level_p)
            });
            let level: Vec<(f64, usize)> = ok
                .iter()
                .filter(|(_, _, c)| c.attitude[0] && c.attitude[1])
                .filter_map(|(_, o, _)| {
                    let a = &o.result.attitude;
                    let e = tilt_heading_error(&a.c_b_n(), &truth.c_b_n());
                    let p = a.cov.fixed_view::<2, 2>(0, 0).into_owned();
                    let e2 = nalgebra::Vector2::new(e[0], e[1]);
                    p.cholesky().map(|c| (e2.dot(&c.solve(&e2)), 2))
                })
                .collect();
            let mut heading = Vec::new();
            let (mut smin, mut ssum, mut esum) = (f64::INFINITY, 0.0, 0.0);
            for (_, o, c) in &ok {
                let sd = o.result.attitude.sigma()[2];
                let e = tilt_heading_error(&o.result.attitude.c_b_n(), &truth.c_b_n())[2];
                smin = smin.min(sd);
                ssum += sd;
                esum += e * e;
                if c.attitude[2] {
                    heading.push(((e / sd).powi(2), 1));
                }
            }
            let n = ok.len().max(1) as f64;
            FieldMethodStats {
                method,
                attitude: NeesStat::of(&att, level_p),
                level: NeesStat::of(&level, level_p),
                heading: NeesStat::of(&heading, level_p),
                bias: NeesStat::of(&bias, level_p),
                bias_component,
                heading_sigma_min: smin,
                heading_sigma_mean: ssum / n,
                heading_error_rms: (esum / n).sqrt(),
                failures: runs.len() - ok.len(),
                first_failure,
            }
        })
        .collect();
    FieldCellStats {
        cell,
        runs: runs.len(),
        heading_floor: heading_floor(s),
        methods,
    }
}

/// Run `runs` field runs of `cell` (seeds `seed0..seed0+runs`) and their statistics.
pub fn field_cell(
    cell: FieldCell,
    runs: usize,
    seed0: u64,
    level: f64,
) -> Result<FieldCellStats, AlignError> {
    let s = cell.scenario()?;
    let out: Vec<FieldRun> = (0..runs as u64)
        .map(|k| field_run(&s, seed0.wrapping_add(k)))
        .collect::<Result<_, _>>()?;
    Ok(field_stats(cell, &s, &out, level))
}
