//! Hand-placed orientation schedules: N static poses joined by smooth rotations, the input
//! of multi-position calibration (Tedaldi, Pretto, Menegatti, ICRA 2014).
//!
//! Truth: the body sits at `position` (v = 0, rotating about the sensor origin, so no
//! lever-arm accelerations). Pose i has attitude C_i = C_b^n. Between pose i and pose i+1
//! the body turns about the single body-fixed axis a_i of C_iᵀC_{i+1} = exp(Φ_i [a_i×]):
//!
//! C_b^n(t) = C_i exp(φ(t) [a_i×]), φ(t) = Φ_i (u − sin(2πu)/(2π)), u = (t − t_s)/T_r,
//!
//! so ω_nb^b = a_i φ̇ with φ̇ = (Φ_i/T_r)(1 − cos 2πu): zero rate and zero angular
//! acceleration at both ends (no step in ω, hence no step in the detector statistics).
//! A [`Wobble`] inside a pose is a rotation about one body axis with an envelope, θ(t) =
//! A sin²(πu) sin(2π(t − t_s)/P), that returns to the pose.
//!
//! Output is in increment form (each sample is the mean over `(t − dt, t]`, as
//! [`ImuSample`] documents): because every piece of motion turns about one fixed body axis,
//! ∫ω_nb^b dt = a (φ(t_b) − φ(t_a)) exactly (no coning from the simulator); the Earth-rate
//! part ∫C_n^b ω_ie^n dt and the specific force ∫−C_n^b g^n dt are smooth and integrated by
//! 4-point Gauss–Legendre on each piece (error ∝ (ω dt)⁸, below 1e-15 relative at 100 Hz and
//! 5 rad/s). Errors are applied exactly as in [`super::Scenario`] (same streams, same
//! [`SensorNoise`]), including the misalignment Γ of [`crate::SensorErrors`].

use std::f64::consts::PI;

use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};
use rand::Rng;
use rand_distr::StandardNormal;
use taraz_earth::{Earth, Geodetic};
use taraz_sins::{so3_exp, so3_log, Attitude};

use super::{stream, SensorNoise, TurnOn};
use crate::error::ImuError;
use crate::sample::{DataForm, ImuLog, ImuMeta, ImuSample};
use crate::spec::ImuErrorSpec;

/// Motion inside a static pose: a rotation about one body axis that leaves and returns to
/// the pose (used to check that a calibration drops a disturbed pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wobble {
    /// Index of the pose (0 = the initial static pose).
    pub pose: usize,
    /// Rotation axis in body axes (normalised on use; must not be zero).
    pub axis: Vector3<f64>,
    /// Peak angle A (rad).
    pub amplitude: f64,
    /// Oscillation period P (s, > 0).
    pub period: f64,
    /// Start, seconds after the pose becomes static (≥ 0).
    pub start: f64,
    /// Duration (s, > 0); start + duration must not pass the end of the pose.
    pub duration: f64,
}

/// N static poses of given duration joined by smooth rotations of given duration.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSchedule {
    /// Attitude C_b^n of each pose, in order (at least one).
    pub poses: Vec<Attitude>,
    /// Duration of the first pose (s): the calibration's initial static interval.
    pub initial_static: f64,
    /// Duration of every later pose (s).
    pub static_duration: f64,
    /// Duration of each rotation between poses (s).
    pub transition: f64,
    /// Motion inside poses.
    pub wobbles: Vec<Wobble>,
}

/// How the rotation angle evolves on one piece of the time line.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Profile {
    Still,
    /// φ = Φ (u − sin 2πu / 2π).
    Turn {
        angle: f64,
    },
    /// φ = A sin²(πu) sin(2π (t − t0)/P).
    Wobble {
        amplitude: f64,
        period: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    t0: f64,
    t1: f64,
    base: Matrix3<f64>,
    axis: Vector3<f64>,
    profile: Profile,
}

impl Segment {
    /// Angle φ and rate φ̇ at `t` (clamped to the segment).
    fn phi(&self, t: f64) -> (f64, f64) {
        let len = self.t1 - self.t0;
        let tt = (t - self.t0).clamp(0.0, len);
        let u = tt / len;
        match self.profile {
            Profile::Still => (0.0, 0.0),
            Profile::Turn { angle } => (
                angle * (u - (2.0 * PI * u).sin() / (2.0 * PI)),
                angle / len * (1.0 - (2.0 * PI * u).cos()),
            ),
            Profile::Wobble { amplitude, period } => {
                let (se, ce) = (PI * u).sin_cos();
                let w = 2.0 * PI / period;
                let (s, c) = (w * tt).sin_cos();
                (
                    amplitude * se * se * s,
                    amplitude * (2.0 * PI / len * se * ce * s + se * se * w * c),
                )
            }
        }
    }

    /// C_b^n at `t`.
    fn c_b_n(&self, t: f64) -> Matrix3<f64> {
        let (phi, _) = self.phi(t);
        if phi == 0.0 {
            self.base
        } else {
            self.base * so3_exp(&(self.axis * phi))
        }
    }
}

/// 4-point Gauss–Legendre nodes and weights on [−1, 1].
const GL4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
    (-0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
];

impl PoseSchedule {
    /// Given poses; the first pose lasts `static_duration` too (see
    /// [`PoseSchedule::with_initial_static`]).
    pub fn new(poses: Vec<Attitude>, static_duration: f64, transition: f64) -> Self {
        PoseSchedule {
            poses,
            initial_static: static_duration,
            static_duration,
            transition,
            wobbles: Vec::new(),
        }
    }

    /// `n` attitudes drawn uniformly on SO(3) (normalised 4-D Gaussian quaternions) from
    /// their own ChaCha12 stream of `seed` (stream 13, independent of the sensor noise).
    pub fn random(n: usize, static_duration: f64, transition: f64, seed: u64) -> Self {
        let mut rng = stream(seed, 13);
        let poses = (0..n)
            .map(|_| {
                let q = Vector4::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
                Attitude::from_unit_quaternion(UnitQuaternion::from_quaternion(
                    nalgebra::Quaternion::from_vector(q),
                ))
            })
            .collect();
        Self::new(poses, static_duration, transition)
    }

    /// Sets the duration of the first pose (s).
    pub fn with_initial_static(mut self, seconds: f64) -> Self {
        self.initial_static = seconds;
        self
    }

    /// Adds motion inside a pose.
    pub fn with_wobble(mut self, w: Wobble) -> Self {
        self.wobbles.push(w);
        self
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        let n = self.poses.len();
        if n == 0 {
            return 0.0;
        }
        self.initial_static + (n - 1) as f64 * (self.static_duration + self.transition)
    }

    /// Static time window `[start, end)` (s) of pose `i` (`None` past the last pose).
    pub fn pose_window(&self, i: usize) -> Option<(f64, f64)> {
        if i >= self.poses.len() {
            return None;
        }
        if i == 0 {
            return Some((0.0, self.initial_static));
        }
        let start = self.initial_static
            + (i - 1) as f64 * (self.static_duration + self.transition)
            + self.transition;
        Some((start, start + self.static_duration))
    }

    /// Checks durations, poses and wobbles.
    pub fn validate(&self) -> Result<(), ImuError> {
        if self.poses.is_empty() {
            return Err(ImuError::param(
                "poses",
                0.0,
                "at least one pose (give the attitudes or use PoseSchedule::random)",
            ));
        }
        for (name, v) in [
            ("initial_static", self.initial_static),
            ("static_duration", self.static_duration),
            ("transition", self.transition),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1e7) {
                return Err(ImuError::param(name, v, "a finite duration in (0, 1e7) s"));
            }
        }
        for w in &self.wobbles {
            let Some((a, b)) = self.pose_window(w.pose) else {
                return Err(ImuError::param(
                    "wobble.pose",
                    w.pose as f64,
                    &format!("a pose index below {}", self.poses.len()),
                ));
            };
            if !(w.axis.iter().all(|v| v.is_finite()) && w.axis.norm() > 0.0) {
                return Err(ImuError::param(
                    "wobble.axis",
                    w.axis.norm(),
                    "a finite non-zero axis",
                ));
            }
            if !(w.amplitude.is_finite() && w.period.is_finite() && w.period > 0.0) {
                return Err(ImuError::param(
                    "wobble.period",
                    w.period,
                    "a finite amplitude and a period > 0 s",
                ));
            }
            if !(w.start >= 0.0 && w.duration > 0.0 && a + w.start + w.duration <= b + 1e-9) {
                return Err(ImuError::param(
                    "wobble.duration",
                    w.duration,
                    &format!(
                        "start >= 0 and start + duration within the pose ({} s long)",
                        b - a
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The time line as segments (static, turn, wobble), in order and contiguous.
    fn segments(&self) -> Vec<Segment> {
        let mut out = Vec::new();
        let mut push =
            |t0: f64, t1: f64, base: Matrix3<f64>, axis: Vector3<f64>, profile: Profile| {
                if t1 > t0 {
                    out.push(Segment {
                        t0,
                        t1,
                        base,
                        axis,
                        profile,
                    });
                }
            };
        for (i, pose) in self.poses.iter().enumerate() {
            let c = pose.c_b_n();
            // Pose window is known to exist for every i < len.
            let (a, b) = self.pose_window(i).unwrap_or((0.0, 0.0));
            let mut ws: Vec<&Wobble> = self.wobbles.iter().filter(|w| w.pose == i).collect();
            ws.sort_by(|x, y| x.start.total_cmp(&y.start));
            let mut cursor = a;
            for w in ws {
                let (w0, w1) = (a + w.start, a + w.start + w.duration);
                if w0 < cursor {
                    continue; // overlapping wobbles: keep the first
                }
                push(cursor, w0, c, Vector3::zeros(), Profile::Still);
                push(
                    w0,
                    w1,
                    c,
                    w.axis.normalize(),
                    Profile::Wobble {
                        amplitude: w.amplitude,
                        period: w.period,
                    },
                );
                cursor = w1;
            }
            push(cursor, b, c, Vector3::zeros(), Profile::Still);
            if let Some(next) = self.poses.get(i + 1) {
                let rel = c.transpose() * next.c_b_n();
                // rel is a product of rotations: so3_log cannot fail here; fall back to no
                // rotation rather than panic.
                let rv = so3_log(&rel).unwrap_or_else(|_| Vector3::zeros());
                let angle = rv.norm();
                let axis = if angle > 0.0 {
                    rv / angle
                } else {
                    Vector3::zeros()
                };
                push(b, b + self.transition, c, axis, Profile::Turn { angle });
            }
        }
        out
    }
}

/// A multi-position scenario: where, which schedule, which errors, which seed.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseScenario {
    /// Earth model (gravity, Earth rate).
    pub earth: Earth,
    /// Position (geodetic).
    pub position: Geodetic,
    /// The orientation schedule.
    pub schedule: PoseSchedule,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Sensor errors (misalignment, scale factor, bias, noise, ...).
    pub errors: ImuErrorSpec,
    /// RNG seed of the sensor errors (same streams as [`super::Scenario`]).
    pub seed: u64,
}

/// The simulated log and the turn-on errors drawn for it.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRun {
    /// Samples in increment form (mean rates over each interval), SI, FRD.
    pub log: ImuLog,
    /// Constant biases and scale factors of this run.
    pub turn_on: TurnOn,
}

impl PoseScenario {
    /// A scenario on the WGS-84 Earth.
    pub fn new(
        position: Geodetic,
        schedule: PoseSchedule,
        rate_hz: f64,
        errors: ImuErrorSpec,
        seed: u64,
    ) -> Self {
        PoseScenario {
            earth: Earth::default(),
            position,
            schedule,
            rate_hz,
            errors,
            seed,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ImuError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz < 1e6) {
            return Err(ImuError::param(
                "rate_hz",
                self.rate_hz,
                "a finite rate in (0, 1e6) Hz",
            ));
        }
        self.position
            .validate()
            .map_err(|_| ImuError::param("position.lat", self.position.lat, "a valid position"))?;
        self.schedule.validate()?;
        if self.schedule.duration() * self.rate_hz > 1e9 {
            return Err(ImuError::param(
                "schedule",
                self.schedule.duration(),
                "at most 1e9 samples (duration x rate)",
            ));
        }
        self.errors.validate()
    }

    /// True attitude C_b^n at `t` (s).
    pub fn attitude_at(&self, t: f64) -> Attitude {
        let segs = self.schedule.segments();
        let i = segs.partition_point(|s| s.t1 <= t).min(segs.len() - 1);
        Attitude::from_c_b_n_nearest(&segs[i].c_b_n(t)).unwrap_or_else(|_| Attitude::identity())
    }

    /// Simulates the whole schedule: sample k covers `[k dt, (k+1) dt)` and is stamped at
    /// its end `(k+1) dt`.
    pub fn run(&self) -> Result<PoseRun, ImuError> {
        self.validate()?;
        let dt = 1.0 / self.rate_hz;
        let n = (self.schedule.duration() * self.rate_hz).round() as usize;
        let segs = self.schedule.segments();
        let mut gyro = SensorNoise::new(&self.errors.gyro, dt, self.seed, 0)?;
        let mut accel = SensorNoise::new(&self.errors.accel, dt, self.seed, 4)?;
        let turn_on = TurnOn {
            gyro_bias: gyro.constant_bias(),
            accel_bias: accel.constant_bias(),
            gyro_scale: gyro.scale_factor(),
            accel_scale: accel.scale_factor(),
        };
        let g_n = self.earth.gravity_n(&self.position);
        let w_ie_n = self.earth.omega_ie_n(self.position.lat);
        let mut samples = Vec::with_capacity(n);
        let mut si = 0usize;
        for k in 0..n {
            let (ta, tb) = (k as f64 * dt, (k + 1) as f64 * dt);
            let mut dtheta = Vector3::zeros();
            let mut dv = Vector3::zeros();
            while si + 1 < segs.len() && segs[si].t1 <= ta {
                si += 1;
            }
            let mut j = si;
            while j < segs.len() && segs[j].t0 < tb {
                let s = &segs[j];
                let (a, b) = (ta.max(s.t0), tb.min(s.t1));
                if b > a {
                    dtheta += s.axis * (s.phi(b).0 - s.phi(a).0);
                    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
                    for (x, w) in GL4 {
                        let c_n_b = s.c_b_n(mid + half * x).transpose();
                        dtheta += c_n_b * w_ie_n * (w * half);
                        dv -= c_n_b * g_n * (w * half);
                    }
                }
                j += 1;
            }
            // Past the last segment (rounding of n): the body stays in the last pose.
            let covered = segs.last().map_or(0.0, |s| s.t1);
            if tb > covered {
                if let Some(s) = segs.last() {
                    let c_n_b = s.c_b_n(covered).transpose();
                    let rest = tb - covered.max(ta);
                    dtheta += c_n_b * w_ie_n * rest;
                    dv -= c_n_b * g_n * rest;
                }
            }
            samples.push(ImuSample {
                t: tb,
                gyro: gyro.apply(&(dtheta / dt)),
                accel: accel.apply(&(dv / dt)),
            });
        }
        Ok(PoseRun {
            log: ImuLog {
                samples,
                dt,
                meta: ImuMeta {
                    source: format!(
                        "simulated pose schedule ({} poses, {}, seed {})",
                        self.schedule.poses.len(),
                        self.errors.name,
                        self.seed
                    ),
                    form: DataForm::Increment,
                    ..ImuMeta::default()
                },
            },
            turn_on,
        })
    }
}
