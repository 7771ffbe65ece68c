//! What an alignment result means: per-component observability verdicts with their
//! reasons, and the estimates a user may read (unobservable ones withheld).
//!
//! The rules (SI inside; [`Reason`]'s `Display` converts to °, µg, °/h):
//!
//! * roll and pitch are observable (levelling by the accelerometers); without a known
//!   attitude their σ includes the horizontal accelerometer-bias prior.
//! * heading: given in the known-attitude mode; otherwise unobservable when its Euler σ
//!   exceeds [`HEADING_SIGMA_LIMIT`] **or** the gyro-bias uncertainty
//!   √(σ_bg² + ARW²/T) ([`SiteLimits::gyro_limit`]) is not below the horizontal Earth
//!   rate Ω cos L (gyrocompassing cannot separate them).
//! * a bias component follows the aligner's observability flag; an unobservable one is
//!   blamed on the white noise when ARW/√T (VRW/√T) ≥ half the prior, else on the log
//!   length (known attitude) or on the missing attitude (a horizontal accelerometer bias
//!   looks like a tilt, the east gyro bias like a heading error).
//! * the coarse method estimates no bias.
//!
//! One rule for every method (coarse, traditional, proposed, ...): a heading that is not
//! observable is not claimed — no value and no σ ([`MethodReport::attitude`],
//! [`MethodReport::attitude_sigma`] give `None`; the raw value and the verdict's reason
//! stay available). Above [`HEADING_SIGMA_LIMIT`] a σ is not a usable claim: the heading
//! error is then far from Gaussian (at σ_ψ ≈ 46° the field Monte Carlo's heading NEES sits
//! on the band's edge for every method), see docs/paper-reproduction.md.

use std::fmt;

use nalgebra::{Matrix3, Vector3};
use taraz_imu::units::{DEG, DEG_PER_H, MICRO_G};
use taraz_sins::{euler_error_jacobian, Attitude};

use crate::aligner::Method;
use crate::config::{AlignConfig, Mode};
use crate::result::{AlignResult, AlignWarning, Diagnostics, HistoryRow, Observability};

/// Heading Euler σ above which the heading is reported unobservable (10°), rad.
pub const HEADING_SIGMA_LIMIT: f64 = 10.0 * DEG;

/// Which reported quantity a verdict is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// Roll.
    Roll,
    /// Pitch.
    Pitch,
    /// Heading (yaw).
    Heading,
    /// Accelerometer bias, body axis 0..3.
    AccelBias(usize),
    /// Gyro bias, body axis 0..3.
    GyroBias(usize),
    /// All accelerometer biases (the coarse method).
    AccelBiases,
    /// All gyro biases (the coarse method).
    GyroBiases,
}

impl Component {
    /// Output name: `roll`, `accel bias x`, `gyro biases`, ...
    pub fn name(&self) -> &'static str {
        const A: [&str; 3] = ["accel bias x", "accel bias y", "accel bias z"];
        const G: [&str; 3] = ["gyro bias x", "gyro bias y", "gyro bias z"];
        match *self {
            Component::Roll => "roll",
            Component::Pitch => "pitch",
            Component::Heading => "heading",
            Component::AccelBias(i) => A[i.min(2)],
            Component::GyroBias(i) => G[i.min(2)],
            Component::AccelBiases => "accel biases",
            Component::GyroBiases => "gyro biases",
        }
    }
}

/// Why a component is (not) observable; the numbers are SI (rad, rad/s, m/s², s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reason {
    /// Heading given by the reference attitude.
    GivenAttitude,
    /// Levelling by the accelerometers.
    Levelling {
        /// Whether the attitude is known (else σ includes the accelerometer-bias prior).
        known: bool,
    },
    /// Heading by gyrocompassing: the gyro-bias uncertainty is below the Earth rate.
    Gyrocompassing {
        /// √(σ_bg² + ARW²/T), rad/s.
        gyro_limit: f64,
        /// Ω cos L, rad/s.
        earth_rate: f64,
    },
    /// Heading unobservable (σ above the limit or gyro limit ≥ Earth rate).
    HeadingUnobservable {
        /// √(σ_bg² + ARW²/T), rad/s.
        gyro_limit: f64,
        /// Ω cos L, rad/s.
        earth_rate: f64,
        /// Heading Euler σ, rad.
        sigma: f64,
    },
    /// Bias estimated: posterior σ / prior σ.
    Observable {
        /// Posterior σ / prior σ.
        ratio: f64,
    },
    /// Unobservable because the white noise alone is comparable with the prior.
    NoiseLimited {
        /// Posterior σ / prior σ.
        ratio: f64,
        /// White-noise σ of the mean over the log, SI.
        noise: f64,
        /// Prior σ, SI.
        prior: f64,
        /// Log duration, s.
        duration: f64,
        /// Accelerometer (µg) or gyro (°/h) component.
        accel: bool,
    },
    /// Unobservable with a known attitude: the log is too short.
    TooShort {
        /// Posterior σ / prior σ.
        ratio: f64,
    },
    /// A horizontal accelerometer bias looks like a tilt without a known attitude.
    TiltLike {
        /// Posterior σ / prior σ.
        ratio: f64,
    },
    /// The east gyro bias looks like a heading error without a known attitude.
    HeadingLike {
        /// Posterior σ / prior σ.
        ratio: f64,
    },
    /// The method does not estimate it (coarse alignment).
    NotEstimated,
    /// The filter does not fit the data (consistency monitor): no component is called
    /// observable.
    Unreliable,
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Reason::GivenAttitude => write!(f, "given by the reference attitude"),
            Reason::Unreliable => write!(
                f,
                "unreliable — the filter does not fit the data (see the warnings); re-run with the noise from the data"
            ),
            Reason::Levelling { known: true } => {
                write!(f, "observable (levelling by the accelerometers)")
            }
            Reason::Levelling { known: false } => write!(
                f,
                "observable (levelling by the accelerometers; σ includes the horizontal accelerometer-bias prior, which a tilt cannot be told from)"
            ),
            Reason::Gyrocompassing { gyro_limit, earth_rate } => write!(
                f,
                "observable by gyrocompassing (gyro-bias uncertainty {:.3} °/h against the Earth rate {:.3} °/h)",
                gyro_limit / DEG_PER_H,
                earth_rate / DEG_PER_H
            ),
            Reason::HeadingUnobservable { gyro_limit, earth_rate, sigma } => {
                let rel = if gyro_limit >= earth_rate {
                    "above"
                } else {
                    "not small against"
                };
                write!(
                    f,
                    "unobservable — gyro-bias uncertainty {:.3} °/h is {rel} the Earth rate {:.3} °/h at this latitude (heading σ {:.1}°); give a reference attitude or use a better IMU",
                    gyro_limit / DEG_PER_H,
                    earth_rate / DEG_PER_H,
                    sigma / DEG
                )
            }
            Reason::Observable { ratio } => {
                write!(f, "observable (σ is {:.1} % of the prior)", 100.0 * ratio)
            }
            Reason::NoiseLimited { ratio, noise, prior, duration, accel } => {
                let (unit, scale) = if accel { ("µg", MICRO_G) } else { ("°/h", DEG_PER_H) };
                write!(
                    f,
                    "unobservable — σ is {:.0} % of the prior: white noise alone gives {:.3} {unit} over {duration:.1} s against a prior of {:.3} {unit}; use a longer log or a better IMU",
                    100.0 * ratio,
                    noise / scale,
                    prior / scale
                )
            }
            Reason::TooShort { ratio } => write!(
                f,
                "unobservable — σ is {:.0} % of the prior; use a longer log",
                100.0 * ratio
            ),
            Reason::TiltLike { ratio } => write!(
                f,
                "unobservable — σ is {:.0} % of the prior: a horizontal accelerometer bias looks like a tilt without a known attitude; give a reference attitude",
                100.0 * ratio
            ),
            Reason::HeadingLike { ratio } => write!(
                f,
                "unobservable — σ is {:.0} % of the prior: the east gyro bias looks like a heading error without a known attitude; give a reference attitude",
                100.0 * ratio
            ),
            Reason::NotEstimated => write!(f, "not estimated by the coarse alignment"),
        }
    }
}

/// Observability verdict of one reported component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// What it is about.
    pub component: Component,
    /// Estimated from the data.
    pub observable: bool,
    /// Why.
    pub reason: Reason,
}

/// What the verdicts depend on, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteLimits {
    /// Horizontal Earth rate Ω cos L, rad/s.
    pub earth_rate: f64,
    /// Duration of the data, s.
    pub duration: f64,
    /// Filter ARW (largest axis), rad/√s.
    pub arw: f64,
    /// Filter VRW (largest axis), m/s/√s.
    pub vrw: f64,
    /// Accelerometer-bias prior 1σ, m/s².
    pub prior_accel: f64,
    /// Gyro-bias prior 1σ, rad/s.
    pub prior_gyro: f64,
    /// Attitude known (reference given and used by the method).
    pub known: bool,
}

impl SiteLimits {
    /// Limits of a configuration over `duration` seconds.
    pub fn new(cfg: &AlignConfig, duration: f64, known: bool) -> Self {
        Self {
            earth_rate: cfg.earth.omega_ie * cfg.position.lat.cos(),
            duration,
            arw: cfg.noise.gyro_arw().max(),
            vrw: cfg.noise.accel_vrw().max(),
            prior_accel: cfg.priors.accel_bias,
            prior_gyro: cfg.priors.gyro_bias,
            known,
        }
    }

    /// White-noise σ of a mean over the duration: (VRW/√T, ARW/√T).
    pub fn noise_of_mean(&self) -> (f64, f64) {
        let t = self.duration.max(1e-9).sqrt();
        (self.vrw / t, self.arw / t)
    }

    /// The gyro-bias uncertainty the heading cannot be separated from,
    /// √(σ_bg² + ARW²/T), rad/s.
    pub fn gyro_limit(&self) -> f64 {
        let (_, n) = self.noise_of_mean();
        (self.prior_gyro * self.prior_gyro + n * n).sqrt()
    }

    /// Heading verdict for a heading Euler σ (rad); see the module docs.
    pub fn heading_verdict(&self, sigma: f64) -> Verdict {
        let (gyro_limit, earth_rate) = (self.gyro_limit(), self.earth_rate);
        let (observable, reason) = if self.known {
            (true, Reason::GivenAttitude)
        } else if sigma > HEADING_SIGMA_LIMIT || gyro_limit >= earth_rate {
            let r = Reason::HeadingUnobservable {
                gyro_limit,
                earth_rate,
                sigma,
            };
            (false, r)
        } else {
            let r = Reason::Gyrocompassing {
                gyro_limit,
                earth_rate,
            };
            (true, r)
        };
        Verdict {
            component: Component::Heading,
            observable,
            reason,
        }
    }

    /// Level verdict (roll or pitch).
    pub fn level_verdict(&self, component: Component) -> Verdict {
        Verdict {
            component,
            observable: true,
            reason: Reason::Levelling { known: self.known },
        }
    }

    /// Verdict of bias component `i` of `[b_a; b_g]` from the aligner's flag.
    pub fn bias_verdict(&self, i: usize, o: Observability) -> Verdict {
        let accel = i < 3;
        let (na, ng) = self.noise_of_mean();
        let (noise, prior) = if accel {
            (na, self.prior_accel)
        } else {
            (ng, self.prior_gyro)
        };
        let ratio = o.ratio;
        let reason = if o.observable {
            Reason::Observable { ratio }
        } else if noise >= 0.5 * prior {
            Reason::NoiseLimited {
                ratio,
                noise,
                prior,
                duration: self.duration,
                accel,
            }
        } else if self.known {
            Reason::TooShort { ratio }
        } else if accel {
            Reason::TiltLike { ratio }
        } else {
            Reason::HeadingLike { ratio }
        };
        Verdict {
            component: if accel {
                Component::AccelBias(i)
            } else {
                Component::GyroBias(i - 3)
            },
            observable: o.observable,
            reason,
        }
    }
}

/// 1σ of the Euler angles [roll, pitch, yaw] (rad) from the covariance of ε (NED) through
/// the Euler-error Jacobian (the ε σ themselves at gimbal lock).
pub fn euler_sigma(attitude: &Attitude, cov: &Matrix3<f64>) -> Vector3<f64> {
    let s = match euler_error_jacobian(attitude) {
        Ok(j) => j * cov * j.transpose(),
        Err(_) => *cov,
    };
    s.diagonal().map(|v| v.max(0.0).sqrt())
}

/// Everything one aligner reported, judged (SI: rad, m/s², rad/s).
#[derive(Debug, Clone, PartialEq)]
pub struct MethodReport {
    /// Which method.
    pub method: Method,
    /// Whether a known attitude was used.
    pub known_attitude: bool,
    /// Euler angles [roll, pitch, yaw], rad (the yaw printed only when observable).
    pub euler: Vector3<f64>,
    /// Their 1σ, rad ([`euler_sigma`]).
    pub euler_sigma: Vector3<f64>,
    /// Accelerometer bias, `None` if unobservable or not estimated.
    pub accel_bias: [Option<f64>; 3],
    /// Its 1σ, `None` if not estimated.
    pub accel_bias_sigma: [Option<f64>; 3],
    /// Gyro bias, `None` if unobservable or not estimated.
    pub gyro_bias: [Option<f64>; 3],
    /// Its 1σ, `None` if not estimated.
    pub gyro_bias_sigma: [Option<f64>; 3],
    /// Verdicts: roll, pitch, heading, then the biases.
    pub verdicts: Vec<Verdict>,
    /// Filter diagnostics, if a filter ran.
    pub diagnostics: Option<Diagnostics>,
    /// Time history, if recorded.
    pub history: Option<Vec<HistoryRow>>,
    /// Misfit warnings of the consistency monitor ([`AlignResult::warnings`]).
    pub warnings: Vec<AlignWarning>,
    /// The attitude of each static position (two-/multi-position methods).
    pub positions: Vec<crate::multi_position::PositionAttitude>,
}

impl MethodReport {
    /// Judges a result of an aligner run with `cfg` (see the module docs).
    pub fn new(r: &AlignResult, cfg: &AlignConfig) -> Self {
        // the coarse solution never uses the reference
        let known = matches!(cfg.mode, Mode::KnownAttitude { .. }) && r.method != Method::Coarse;
        let limits = SiteLimits::new(cfg, r.diagnostics.duration, known);
        let euler = r.attitude.euler();
        let sig = euler_sigma(&r.attitude.attitude, &r.attitude.cov);
        let mut verdicts = vec![
            limits.level_verdict(Component::Roll),
            limits.level_verdict(Component::Pitch),
            limits.heading_verdict(sig[2]),
        ];
        let filtered = r.method != Method::Coarse;
        let s = r.bias_sigma();
        let b = r.observable_bias();
        let pick = |i: usize| if filtered { b[i] } else { None };
        let pick_s = |i: usize| filtered.then_some(s[i]);
        if filtered {
            for i in 0..6 {
                verdicts.push(limits.bias_verdict(i, r.observability[i]));
            }
        } else {
            for component in [Component::AccelBiases, Component::GyroBiases] {
                verdicts.push(Verdict {
                    component,
                    observable: false,
                    reason: Reason::NotEstimated,
                });
            }
        }
        let warnings = r.warnings();
        let misfit = warnings.iter().any(|w| w.code == "nis-high");
        let mut out = Self {
            method: r.method,
            known_attitude: known,
            euler,
            euler_sigma: sig,
            accel_bias: [pick(0), pick(1), pick(2)],
            accel_bias_sigma: [pick_s(0), pick_s(1), pick_s(2)],
            gyro_bias: [pick(3), pick(4), pick(5)],
            gyro_bias_sigma: [pick_s(3), pick_s(4), pick_s(5)],
            verdicts,
            diagnostics: filtered.then_some(r.diagnostics),
            history: r.history.clone(),
            warnings,
            positions: r.positions.clone(),
        };
        if misfit {
            // a filter far outside its NIS band calls nothing observable
            for v in out.verdicts.iter_mut().filter(|v| v.observable) {
                v.observable = false;
                v.reason = Reason::Unreliable;
            }
            out.accel_bias = [None; 3];
            out.gyro_bias = [None; 3];
        }
        out
    }

    /// Whether the heading is observable (the third verdict).
    pub fn heading_observable(&self) -> bool {
        self.verdicts
            .iter()
            .find(|v| v.component == Component::Heading)
            .is_some_and(|v| v.observable)
    }

    /// [roll, pitch, heading], rad; the heading `None` when unobservable.
    pub fn attitude(&self) -> [Option<f64>; 3] {
        [
            Some(self.euler[0]),
            Some(self.euler[1]),
            self.heading_observable().then_some(self.euler[2]),
        ]
    }

    /// The claimed 1σ of [roll, pitch, heading], rad: the heading's `None` when the heading
    /// is not claimed (see the module docs; the filter's value stays in `euler_sigma`).
    pub fn attitude_sigma(&self) -> [Option<f64>; 3] {
        [
            Some(self.euler_sigma[0]),
            Some(self.euler_sigma[1]),
            self.heading_observable().then_some(self.euler_sigma[2]),
        ]
    }

    /// Why the heading is not claimed (the heading verdict's reason), `None` when it is.
    pub fn heading_unclaimed(&self) -> Option<Reason> {
        self.verdicts
            .iter()
            .find(|v| v.component == Component::Heading)
            .filter(|v| !v.observable)
            .map(|v| v.reason)
    }
}
