//! Seeded static / quasi-static IMU simulator (batch and streaming).
//!
//! Truth: a body at rest at `position` (v = 0) with base attitude C₀ = `attitude`, optionally
//! swaying: C_b^n(t) = C₀ · exp([θ(t)×]) with θ(t) the sum of the [`Sway`] rotation vectors
//! (body axes). For a sensor on the rotation centre the true outputs are exact:
//! - ω_ib^b = C_n^b(t) ω_ie^n + J_r(θ) θ̇ (J_r the right Jacobian of SO(3); the transport
//!   rate is zero at rest);
//! - f^b = −C_n^b(t) g^n (no lever arm, so no centripetal or tangential acceleration).
//!
//! Without sway these are [`taraz_sins::stationary_sensor_outputs`]. [`Vibration`] adds
//! band-limited components: linear vibration to f^b (exact for translation with bounded
//! displacement) and angular vibration to ω (first order: the attitude change it causes,
//! of amplitude ω_rms/(2πf), is not fed back into f^b).
//!
//! Each sample carries the *mean* true rate and specific force over its interval
//! `(t − dt, t]` (3-point Gauss–Legendre on the analytic truth), the `ImuSample`
//! convention for increments: a strapdown integrator that treats the sample as constant over
//! the interval (with the two-sample coning term) integrates the simulated motion without
//! the half-sample lag of point samples.
//!
//! Errors ([`ImuErrorSpec`]), per sample k at interval dt, measured = (I + diag s)(I + Γ)
//! true + b + n (Γ the misalignment, [`SensorErrors::misalignment`]), then quantised
//! (q · round(x/q)):
//! - b = b_fixed + b_turn-on (drawn once, σ = `bias_sigma`) + x_GM,k + b_RW,k;
//! - white n_k = (N/√dt) w_k;
//! - Gauss–Markov, exact discrete form x_{k+1} = e^{−dt/T} x_k + σ √(1 − e^{−2dt/T}) w_k,
//!   started in its stationary distribution x₀ ~ N(0, σ²);
//! - random walk b_{k+1} = b_k + K √dt w_k, b₀ = 0;
//!   with w_k independent standard normals.
//!
//! Portability: every noise source has its own ChaCha12 stream (`rand_chacha`, seeded by
//! `seed_from_u64(seed)` and `set_stream`), normals from `rand_distr::StandardNormal`
//! (ziggurat), and the noise path uses only +, ×, √ and rounding (IEEE exact), with `exp`
//! evaluated once per run for the Gauss–Markov coefficient. The same seed gives the same
//! output on any platform whose `exp` rounds the same (the ziggurat also calls `exp`/`ln`
//! in its rare rejection branch). Sway and vibration use `sin`/`cos`.
//!
//! Multi-position schedules (static poses joined by smooth rotations, exact increments):
//! [`PoseSchedule`], [`PoseScenario`].

use std::f64::consts::PI;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;
use taraz_earth::{Earth, Geodetic};
use taraz_sins::{skew, stationary_sensor_outputs, Attitude};

use crate::error::ImuError;
use crate::sample::{DataForm, ImuLog, ImuMeta, ImuSample};
use crate::spec::{ImuErrorSpec, SensorErrors};

mod poses;
pub use poses::{PoseRun, PoseScenario, PoseSchedule, Wobble};

/// A time window `[start, end)` (s) with a smooth sin² envelope: the disturbance rises from
/// zero at `start`, peaks mid-window and returns to zero (with zero slope) at `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start (s).
    pub start: f64,
    /// End (s), > start.
    pub end: f64,
}

impl Window {
    /// Envelope value and its time derivative at `t`.
    fn envelope(&self, t: f64) -> (f64, f64) {
        if t < self.start || t >= self.end {
            return (0.0, 0.0);
        }
        let len = self.end - self.start;
        let u = PI * (t - self.start) / len;
        let s = u.sin();
        (s * s, PI / len * (2.0 * u).sin())
    }
}

/// Sinusoidal angular sway about each body axis: θ_i(t) = A_i e(t) sin(2π (t − t_s)/P_i +
/// φ_i), with envelope e = 1 (always on, t_s = 0) or a [`Window`] (t_s = window start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sway {
    /// Amplitude per body axis A (rad).
    pub amplitude: Vector3<f64>,
    /// Period per body axis P (s, > 0).
    pub period: Vector3<f64>,
    /// Phase per axis φ (rad).
    pub phase: Vector3<f64>,
    /// Optional burst window.
    pub window: Option<Window>,
}

impl Sway {
    /// Continuous sway with zero phase.
    pub fn new(amplitude: Vector3<f64>, period: Vector3<f64>) -> Self {
        Sway {
            amplitude,
            period,
            phase: Vector3::zeros(),
            window: None,
        }
    }

    /// A burst of sway in `[start, end)` with a sin² envelope.
    pub fn burst(amplitude: Vector3<f64>, period: Vector3<f64>, start: f64, end: f64) -> Self {
        Sway {
            amplitude,
            period,
            phase: Vector3::zeros(),
            window: Some(Window { start, end }),
        }
    }

    /// Rotation vector θ and its derivative θ̇ at `t`.
    fn eval(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (e, de, t0) = match self.window {
            Some(w) => {
                let (e, de) = w.envelope(t);
                (e, de, w.start)
            }
            None => (1.0, 0.0, 0.0),
        };
        if e == 0.0 && de == 0.0 {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let mut th = Vector3::zeros();
        let mut dth = Vector3::zeros();
        for i in 0..3 {
            let w = 2.0 * PI / self.period[i];
            let (s, c) = (w * (t - t0) + self.phase[i]).sin_cos();
            th[i] = self.amplitude[i] * e * s;
            dth[i] = self.amplitude[i] * (de * s + e * w * c);
        }
        (th, dth)
    }
}

/// Band-limited vibration: per axis a sum of `components` sinusoids with frequencies drawn
/// uniformly in `[f_low, f_high]` (Hz) and random phases, scaled to the given RMS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vibration {
    /// RMS linear vibration per axis added to f^b (m/s²).
    pub accel_rms: f64,
    /// RMS angular-rate vibration per axis added to ω (rad/s).
    pub gyro_rms: f64,
    /// Lowest frequency (Hz, > 0).
    pub f_low: f64,
    /// Highest frequency (Hz, ≥ f_low; keep below the Nyquist rate).
    pub f_high: f64,
    /// Number of sinusoids per axis (default 16).
    pub components: usize,
    /// Optional window (sin² envelope).
    pub window: Option<Window>,
}

impl Vibration {
    /// Always-on vibration with 16 components per axis.
    pub fn new(accel_rms: f64, gyro_rms: f64, f_low: f64, f_high: f64) -> Self {
        Vibration {
            accel_rms,
            gyro_rms,
            f_low,
            f_high,
            components: 16,
            window: None,
        }
    }
}

/// A static (or quasi-static) scenario: where, how, how long, which errors, which seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Earth model (gravity, Earth rate).
    pub earth: Earth,
    /// Position (geodetic).
    pub position: Geodetic,
    /// Base attitude C_b^n.
    pub attitude: Attitude,
    /// Duration (s): `round(duration · rate_hz)` samples.
    pub duration: f64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Time of the first sample (s); sample k is at `t0 + k/rate_hz`.
    pub t0: f64,
    /// Sensor errors.
    pub errors: ImuErrorSpec,
    /// RNG seed.
    pub seed: u64,
    /// Angular sway disturbances (summed as rotation vectors).
    pub sway: Vec<Sway>,
    /// Vibration disturbances.
    pub vibration: Vec<Vibration>,
}

impl Scenario {
    /// A static scenario on the WGS-84 Earth with no disturbances.
    pub fn new(
        position: Geodetic,
        attitude: Attitude,
        duration: f64,
        rate_hz: f64,
        errors: ImuErrorSpec,
        seed: u64,
    ) -> Self {
        Scenario {
            earth: Earth::default(),
            position,
            attitude,
            duration,
            rate_hz,
            t0: 0.0,
            errors,
            seed,
            sway: Vec::new(),
            vibration: Vec::new(),
        }
    }

    /// Adds a sway disturbance.
    pub fn with_sway(mut self, sway: Sway) -> Self {
        self.sway.push(sway);
        self
    }

    /// Adds a vibration disturbance.
    pub fn with_vibration(mut self, v: Vibration) -> Self {
        self.vibration.push(v);
        self
    }

    /// Sample interval (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Number of samples.
    pub fn n_samples(&self) -> usize {
        (self.duration * self.rate_hz).round().max(0.0) as usize
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ImuError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(ImuError::param(
                "rate_hz",
                self.rate_hz,
                "a finite rate > 0 Hz",
            ));
        }
        if !(self.duration.is_finite() && self.duration >= 0.0 && self.duration < 1e9) {
            return Err(ImuError::param(
                "duration",
                self.duration,
                "a finite duration in 0..1e9 s",
            ));
        }
        if self.duration * self.rate_hz > 1e11 {
            return Err(ImuError::param(
                "duration",
                self.duration,
                "at most 1e11 samples (duration x rate)",
            ));
        }
        if !self.t0.is_finite() {
            return Err(ImuError::param("t0", self.t0, "a finite start time"));
        }
        self.position
            .validate()
            .map_err(|_| ImuError::param("position.lat", self.position.lat, "a valid position"))?;
        self.errors.validate()?;
        for s in &self.sway {
            for i in 0..3 {
                if !(s.period[i].is_finite() && s.period[i] > 0.0) {
                    return Err(ImuError::param(
                        "sway.period",
                        s.period[i],
                        "a period > 0 s",
                    ));
                }
                if !(s.amplitude[i].is_finite() && s.phase[i].is_finite()) {
                    return Err(ImuError::param(
                        "sway.amplitude",
                        s.amplitude[i],
                        "finite amplitude and phase",
                    ));
                }
            }
            check_window(s.window)?;
        }
        for v in &self.vibration {
            if !(v.f_low.is_finite()
                && v.f_low > 0.0
                && v.f_high.is_finite()
                && v.f_high >= v.f_low)
            {
                return Err(ImuError::param(
                    "vibration.f_low",
                    v.f_low,
                    "0 < f_low <= f_high, finite",
                ));
            }
            if !(v.accel_rms.is_finite()
                && v.accel_rms >= 0.0
                && v.gyro_rms.is_finite()
                && v.gyro_rms >= 0.0)
            {
                return Err(ImuError::param(
                    "vibration.accel_rms",
                    v.accel_rms,
                    "finite RMS values >= 0",
                ));
            }
            if v.components == 0 || v.components > 10_000 {
                return Err(ImuError::param(
                    "vibration.components",
                    v.components as f64,
                    "1..=10000 components",
                ));
            }
            check_window(v.window)?;
        }
        Ok(())
    }

    /// True (error-free) attitude, specific force f^b and angular rate ω_ib^b at time `t`,
    /// including sway but not vibration.
    pub fn truth(&self, t: f64) -> (Attitude, Vector3<f64>, Vector3<f64>) {
        let mut th = Vector3::zeros();
        let mut dth = Vector3::zeros();
        for s in &self.sway {
            let (a, b) = s.eval(t);
            th += a;
            dth += b;
        }
        let att = if th == Vector3::zeros() {
            self.attitude
        } else {
            self.attitude.compose(&Attitude::from_unit_quaternion(
                UnitQuaternion::from_scaled_axis(th),
            ))
        };
        let (f_b, w_ie_b) = stationary_sensor_outputs(&self.earth, &self.position, &att);
        let w_nb_b = right_jacobian(&th) * dth;
        (att, f_b, w_ie_b + w_nb_b)
    }

    /// A streaming simulator (one sample at a time, constant memory).
    pub fn iter(&self) -> Result<SimIter, ImuError> {
        SimIter::new(self.clone())
    }

    /// Simulates the whole log.
    pub fn run(&self) -> Result<ImuLog, ImuError> {
        let it = self.iter()?;
        let dt = self.dt();
        let mut samples = Vec::with_capacity(self.n_samples().min(1 << 22));
        samples.extend(it);
        Ok(ImuLog {
            samples,
            dt,
            meta: ImuMeta {
                source: format!("simulated ({}, seed {})", self.errors.name, self.seed),
                form: DataForm::Rate,
                ..ImuMeta::default()
            },
        })
    }
}

fn check_window(w: Option<Window>) -> Result<(), ImuError> {
    if let Some(w) = w {
        if !(w.start.is_finite() && w.end.is_finite() && w.end > w.start) {
            return Err(ImuError::param("window.end", w.end, "finite start < end"));
        }
    }
    Ok(())
}

/// Right Jacobian of SO(3): d/dt exp([θ×]) = exp([θ×]) [(J_r(θ) θ̇)×].
pub fn right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a2 = theta.norm_squared();
    let k = skew(theta);
    let (c1, c2) = if a2 < 1e-8 {
        // Series: (1 − cos a)/a² = 1/2 − a²/24, (a − sin a)/a³ = 1/6 − a²/120.
        (0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0)
    } else {
        let a = a2.sqrt();
        ((1.0 - a.cos()) / a2, (a - a.sin()) / (a2 * a))
    };
    Matrix3::identity() - k * c1 + k * k * c2
}

/// Turn-on values drawn for one run (truth for tests and calibration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnOn {
    /// Total constant gyro bias b_fixed + b_turn-on (rad/s).
    pub gyro_bias: Vector3<f64>,
    /// Total constant accelerometer bias (m/s²).
    pub accel_bias: Vector3<f64>,
    /// Total gyro scale-factor error (dimensionless).
    pub gyro_scale: Vector3<f64>,
    /// Total accelerometer scale-factor error (dimensionless).
    pub accel_scale: Vector3<f64>,
}

fn normal3(rng: &mut ChaCha12Rng) -> Vector3<f64> {
    let x: f64 = rng.sample(StandardNormal);
    let y: f64 = rng.sample(StandardNormal);
    let z: f64 = rng.sample(StandardNormal);
    Vector3::new(x, y, z)
}

fn stream(seed: u64, id: u64) -> ChaCha12Rng {
    let mut r = ChaCha12Rng::seed_from_u64(seed);
    r.set_stream(id);
    r
}

/// Error generator of one sensor triad (exact discretisation, see the module docs).
#[derive(Debug, Clone)]
pub struct SensorNoise {
    spec: SensorErrors,
    bias: Vector3<f64>,
    scale: Vector3<f64>,
    white_sigma: f64,
    gm_a: f64,
    gm_q: f64,
    gm: Vector3<f64>,
    rw_q: f64,
    rw: Vector3<f64>,
    rng_white: ChaCha12Rng,
    rng_gm: ChaCha12Rng,
    rng_rw: ChaCha12Rng,
}

impl SensorNoise {
    /// A generator for `spec` at interval `dt` (s). `seed` and `base_stream` select four
    /// independent ChaCha12 streams (`base_stream` .. `base_stream + 3`: turn-on, white,
    /// Gauss–Markov, random walk).
    pub fn new(
        spec: &SensorErrors,
        dt: f64,
        seed: u64,
        base_stream: u64,
    ) -> Result<Self, ImuError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ImuError::param("dt", dt, "a finite interval > 0 s"));
        }
        let mut rng_turn_on = stream(seed, base_stream);
        let mut rng_gm = stream(seed, base_stream + 2);
        let bias = spec.bias + normal3(&mut rng_turn_on) * spec.bias_sigma;
        let scale = spec.scale_factor + normal3(&mut rng_turn_on) * spec.scale_factor_sigma;
        let (gm_a, gm_q, gm) = match spec.bias_instability {
            Some(g) if g.sigma > 0.0 => {
                let a = (-dt / g.tau).exp();
                let q = g.sigma * (-(-2.0 * dt / g.tau).exp_m1()).sqrt();
                (a, q, normal3(&mut rng_gm) * g.sigma)
            }
            _ => (0.0, 0.0, Vector3::zeros()),
        };
        Ok(SensorNoise {
            spec: *spec,
            bias,
            scale,
            white_sigma: spec.white / dt.sqrt(),
            gm_a,
            gm_q,
            gm,
            rw_q: spec.random_walk * dt.sqrt(),
            rw: Vector3::zeros(),
            rng_white: stream(seed, base_stream + 1),
            rng_gm,
            rng_rw: stream(seed, base_stream + 3),
        })
    }

    /// Total constant bias of this run (fixed + turn-on).
    pub fn constant_bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// Total scale-factor error of this run.
    pub fn scale_factor(&self) -> Vector3<f64> {
        self.scale
    }

    /// Current total bias (constant + Gauss–Markov + random walk) that the next call of
    /// [`SensorNoise::apply`] will use.
    pub fn current_bias(&self) -> Vector3<f64> {
        self.bias + self.gm + self.rw
    }

    /// Measured value for the true value `truth`, then advances the processes one step.
    pub fn apply(&mut self, truth: &Vector3<f64>) -> Vector3<f64> {
        // Misalignment first, (I + Γ)·true; skipped when Γ = 0 so that the output of a spec
        // without misalignment is bit-for-bit the same as before Γ existed.
        let sensed = if self.spec.misalignment == Matrix3::zeros() {
            *truth
        } else {
            truth + self.spec.misalignment * truth
        };
        let truth = &sensed;
        let mut out = truth + truth.component_mul(&self.scale) + self.bias + self.gm + self.rw;
        if self.white_sigma > 0.0 {
            out += normal3(&mut self.rng_white) * self.white_sigma;
        }
        if self.gm_q > 0.0 {
            self.gm = self.gm * self.gm_a + normal3(&mut self.rng_gm) * self.gm_q;
        }
        if self.rw_q > 0.0 {
            self.rw += normal3(&mut self.rng_rw) * self.rw_q;
        }
        let q = self.spec.quantisation;
        if q > 0.0 {
            out = out.map(|v| (v / q).round() * q);
        }
        out
    }
}

/// One vibration source, realised: frequencies, phases and amplitude per axis.
#[derive(Debug, Clone)]
struct VibrationRealised {
    window: Option<Window>,
    /// Per sensor (0 gyro, 1 accel), per axis: (angular frequency, phase) list.
    comps: [[Vec<(f64, f64)>; 3]; 2],
    amp: [f64; 2],
}

impl VibrationRealised {
    fn new(v: &Vibration, rng: &mut ChaCha12Rng) -> Self {
        let mut comps: [[Vec<(f64, f64)>; 3]; 2] = Default::default();
        for sensor in comps.iter_mut() {
            for axis in sensor.iter_mut() {
                for _ in 0..v.components {
                    let u: f64 = rng.random();
                    let p: f64 = rng.random();
                    let f = v.f_low + (v.f_high - v.f_low) * u;
                    axis.push((2.0 * PI * f, 2.0 * PI * p));
                }
            }
        }
        // A sum of K sinusoids of amplitude a has RMS a √(K/2).
        let k = (2.0 / v.components as f64).sqrt();
        VibrationRealised {
            window: v.window,
            comps,
            amp: [v.gyro_rms * k, v.accel_rms * k],
        }
    }

    fn eval(&self, t: f64, sensor: usize) -> Vector3<f64> {
        let e = self.window.map_or(1.0, |w| w.envelope(t).0);
        if e == 0.0 || self.amp[sensor] == 0.0 {
            return Vector3::zeros();
        }
        let mut out = Vector3::zeros();
        for (axis, comps) in self.comps[sensor].iter().enumerate() {
            out[axis] = comps.iter().map(|(w, p)| (w * t + p).sin()).sum::<f64>();
        }
        out * (self.amp[sensor] * e)
    }
}

/// Mean of a pair of vector functions over `(t − dt, t]` by 3-point Gauss–Legendre.
fn gauss_legendre_3(
    t: f64,
    dt: f64,
    g: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
) -> (Vector3<f64>, Vector3<f64>) {
    let mid = t - 0.5 * dt;
    let h = 0.5 * dt * (0.6f64).sqrt();
    let (a0, b0) = g(mid);
    let (a1, b1) = g(mid - h);
    let (a2, b2) = g(mid + h);
    (
        (a0 * 8.0 + (a1 + a2) * 5.0) / 18.0,
        (b0 * 8.0 + (b1 + b2) * 5.0) / 18.0,
    )
}

/// Streaming simulator: an iterator of [`ImuSample`]s, constant memory.
#[derive(Debug, Clone)]
pub struct SimIter {
    scenario: Scenario,
    k: usize,
    n: usize,
    dt: f64,
    gyro: SensorNoise,
    accel: SensorNoise,
    vib: Vec<VibrationRealised>,
    static_truth: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl SimIter {
    /// Builds the simulator (validates the scenario, draws the turn-on errors).
    pub fn new(scenario: Scenario) -> Result<Self, ImuError> {
        scenario.validate()?;
        let dt = scenario.dt();
        let gyro = SensorNoise::new(&scenario.errors.gyro, dt, scenario.seed, 0)?;
        let accel = SensorNoise::new(&scenario.errors.accel, dt, scenario.seed, 4)?;
        let mut rng_vib = stream(scenario.seed, 8);
        let vib = scenario
            .vibration
            .iter()
            .map(|v| VibrationRealised::new(v, &mut rng_vib))
            .collect();
        let static_truth = scenario.sway.is_empty().then(|| {
            let (_, f, w) = scenario.truth(scenario.t0);
            (f, w)
        });
        Ok(SimIter {
            n: scenario.n_samples(),
            scenario,
            k: 0,
            dt,
            gyro,
            accel,
            vib,
            static_truth,
        })
    }

    /// Sample interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Turn-on biases and scale factors drawn for this run.
    pub fn turn_on(&self) -> TurnOn {
        TurnOn {
            gyro_bias: self.gyro.constant_bias(),
            accel_bias: self.accel.constant_bias(),
            gyro_scale: self.gyro.scale_factor(),
            accel_scale: self.accel.scale_factor(),
        }
    }

    /// Total (gyro, accel) bias that the next sample will carry.
    pub fn current_bias(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.gyro.current_bias(), self.accel.current_bias())
    }

    /// The scenario being simulated.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

impl Iterator for SimIter {
    type Item = ImuSample;

    fn next(&mut self) -> Option<ImuSample> {
        if self.k >= self.n {
            return None;
        }
        let t = self.scenario.t0 + self.k as f64 * self.dt;
        // Sample k is the mean rate over (t − dt, t] (the `ImuSample` convention for
        // increments), so integrating it as constant over the interval is exact: 3-point
        // Gauss–Legendre on the analytic truth (error O(dt⁶ ω⁽⁶⁾), 1e-12 relative for
        // sway; 1e-4 for vibration at a quarter of the sample rate).
        let (mut f, mut w) = match self.static_truth {
            Some(v) => v,
            None => gauss_legendre_3(t, self.dt, |tau| {
                let (_, f, w) = self.scenario.truth(tau);
                (f, w)
            }),
        };
        for v in &self.vib {
            let (vg, va) = gauss_legendre_3(t, self.dt, |tau| (v.eval(tau, 0), v.eval(tau, 1)));
            w += vg;
            f += va;
        }
        self.k += 1;
        Some(ImuSample {
            t,
            gyro: self.gyro.apply(&w),
            accel: self.accel.apply(&f),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let r = self.n - self.k;
        (r, Some(r))
    }
}

impl ExactSizeIterator for SimIter {}

/// A simulated reference attitude (e.g. from a test table or an optical survey) with a
/// random constant error: `C_ref = exp(−[ν×]) C_true`, `ν ~ N(0, σ²)` per NED axis (rad),
/// plus a fixed, unmodelled `offset` (rad, NED). Seeded like the IMU streams (its own
/// ChaCha12 stream), so a run is reproducible from `seed`.
pub fn reference_attitude(
    truth: &Attitude,
    sigma_rad: f64,
    offset: &Vector3<f64>,
    seed: u64,
) -> Attitude {
    let mut rng = stream(seed, 12);
    let nu = Vector3::from_fn(|_, _| {
        let z: f64 = rng.sample(StandardNormal);
        z * sigma_rad
    }) + offset;
    taraz_sins::apply_attitude_error(truth, &nu)
}
