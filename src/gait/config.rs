//! Configuration of the gait-trajectory adaptation system, [G] and `MODEL.md` §1.
//! Every default is the `MODEL.md` value; † marks rehabtune's own choices where [G] gives none.

use serde::{Deserialize, Serialize};

use crate::config::{Checker, Range, Validate};

/// The whole gait system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitConfig {
    /// Simulated duration, s.
    pub duration: f64,
    /// Integration step, s (0 < dt ≤ 5 ms: the kernels are ~20 ms wide at T = 2 s).
    pub dt: f64,
    /// Desired gait period T_d, s.
    pub desired_period: f64,
    /// Initial reference period T_r0, s.
    pub initial_period: f64,
    /// Nonlinear oscillator (G1–G4).
    pub oscillator: OscillatorConfig,
    /// Weight fitting (G5–G8).
    pub fit: FitConfig,
    /// Waveform adaptation (G9–G11).
    pub waveform: WaveformConfig,
    /// Period adaptation (G12–G15).
    pub period: PeriodConfig,
    /// Human–robot leg (G16–G19).
    pub leg: LegConfig,
    /// Robot impedance controller (G18–G19).
    pub robot: JointPair<ImpedanceGains>,
    /// Human: spring–damper toward the desired trajectory (G17).
    pub human: JointPair<ImpedanceGains>,
    /// Desired trajectory y_d.
    pub desired: DesiredConfig,
    /// Initial reference trajectory.
    pub initial: InitialConfig,
    /// Metrics (G20).
    pub metrics: MetricsConfig,
    /// Limits of the constrained fit (`fit.method = "constrained"`).
    pub constraints: ConstraintsConfig,
    /// A spasm of the human during chosen cycles.
    pub spasm: SpasmConfig,
}

impl Default for GaitConfig {
    fn default() -> Self {
        GaitConfig {
            duration: 30.0,
            dt: 1e-3,
            desired_period: 2.0,
            initial_period: 2.0,
            oscillator: OscillatorConfig::default(),
            fit: FitConfig::default(),
            waveform: WaveformConfig::default(),
            period: PeriodConfig::default(),
            leg: LegConfig::default(),
            robot: JointPair {
                hip: ImpedanceGains {
                    stiffness: 300.0,
                    damping: 30.0,
                },
                knee: ImpedanceGains {
                    stiffness: 200.0,
                    damping: 15.0,
                },
            },
            human: JointPair {
                hip: ImpedanceGains {
                    stiffness: 300.0,
                    damping: 30.0,
                },
                knee: ImpedanceGains {
                    stiffness: 200.0,
                    damping: 15.0,
                },
            },
            desired: DesiredConfig::default(),
            initial: InitialConfig::default(),
            metrics: MetricsConfig::default(),
            constraints: ConstraintsConfig::default(),
            spasm: SpasmConfig::default(),
        }
    }
}

/// A clinician's limits on one joint for the constrained fit; `inf` (or `-inf`) = no limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointLimits {
    /// Lowest reference angle y_min, rad.
    pub y_min: f64,
    /// Highest reference angle y_max, rad.
    pub y_max: f64,
    /// Highest reference speed |Ω y′|, rad/s.
    pub v_max: f64,
    /// Per-cycle trust region δ: largest change of any weight between cycles.
    pub trust_region: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        JointLimits {
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
            v_max: f64::INFINITY,
            trust_region: f64::INFINITY,
        }
    }
}

/// The constrained fit (`MODEL.md` §1.2): least squares + λ‖D w‖² subject to per-joint limits
/// on the periodic steady state at K phase points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintsConfig {
    /// Smoothness weight λ on the periodic second difference of the weights †.
    pub smoothness: f64,
    /// Phase grid points K on which the limits are imposed †.
    pub grid: usize,
    /// Limits per joint.
    pub limits: JointPair<JointLimits>,
}

impl Default for ConstraintsConfig {
    fn default() -> Self {
        ConstraintsConfig {
            smoothness: 1e-6,
            grid: 200,
            limits: JointPair {
                hip: JointLimits::default(),
                knee: JointLimits::default(),
            },
        }
    }
}

/// A spasm (`simulate gait --spasm`): during the chosen desired-period windows the human's
/// desired knee trajectory bulges to a larger flexion around its swing peak and the human knee
/// stiffens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpasmConfig {
    /// Apply the spasm at all.
    pub enabled: bool,
    /// The windows (1-based, of length T_d) during which it acts.
    pub cycles: Vec<usize>,
    /// Extra knee flexion at the swing peak, degrees.
    pub knee_flexion_deg: f64,
    /// Width of the raised-cosine bulge, as a fraction of the cycle.
    pub width: f64,
    /// Factor on the human knee stiffness during the spasm.
    pub stiffness_scale: f64,
}

impl Default for SpasmConfig {
    fn default() -> Self {
        SpasmConfig {
            enabled: false,
            cycles: vec![6, 7],
            knee_flexion_deg: 30.0,
            width: 0.3,
            stiffness_scale: 3.0,
        }
    }
}

/// A value per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointPair<T> {
    /// Hip flexion (q1).
    pub hip: T,
    /// Knee flexion (q2).
    pub knee: T,
}

impl<T> JointPair<T> {
    /// `[hip, knee]`.
    pub fn as_array(&self) -> [&T; 2] {
        [&self.hip, &self.knee]
    }
}

/// The two joints, by index 0 = hip, 1 = knee.
pub const JOINTS: [&str; 2] = ["hip", "knee"];

/// The nonlinear oscillator (G1–G4); hip and knee share φ and Ω.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OscillatorConfig {
    /// Number of Gaussian kernels N (≥ 2).
    pub kernels: usize,
    /// Kernel width h (dimensionless; [G]: h = 2.5 N).
    pub width: f64,
    /// α (dimensionless).
    pub alpha: f64,
    /// β (dimensionless).
    pub beta: f64,
    /// g, the oscillator's attractor, rad (not gravity).
    pub goal: f64,
    /// r, amplitude scale (dimensionless).
    pub amplitude: f64,
    /// Lower clamp of Ω, rad/s †.
    pub omega_min: f64,
    /// Evaluate the forcing by the exact N-kernel sum instead of the fast interpolated table
    /// (slow; for checking).
    pub exact_forcing: bool,
}

impl Default for OscillatorConfig {
    fn default() -> Self {
        OscillatorConfig {
            kernels: 100,
            width: 250.0,
            alpha: 4.0,
            beta: 1.0,
            goal: 0.0,
            amplitude: 1.0,
            omega_min: 0.5,
            exact_forcing: false,
        }
    }
}

/// How the kernel weights are fitted to a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// [G] eq. (8): w_i = f_target(c_i)/r.
    Eq8,
    /// Least squares over all samples.
    LeastSquares,
    /// Least squares with smoothness and a clinician's limits, a QP solved by clarabel.
    Constrained,
}

/// Weight fitting (G5–G8, `MODEL.md` §1.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitConfig {
    /// `eq8` (paper) or `least_squares`.
    pub method: FitMethod,
    /// Points of the dense phase grid on which the initial reference is evaluated.
    pub initial_grid: usize,
}

impl Default for FitConfig {
    fn default() -> Self {
        FitConfig {
            method: FitMethod::Eq8,
            initial_grid: 2000,
        }
    }
}

/// Where the actual joint acceleration of the waveform adaptation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelerationSource {
    /// The model's q̈.
    Model,
    /// Backward differences of the measured velocity (one-sided at the cycle's last sample).
    Differentiated,
}

/// Waveform adaptation gains of one joint (G9–G11), each in (0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveformGains {
    /// k_s, on the position.
    pub k_s: f64,
    /// k_v, on the phase velocity.
    pub k_v: f64,
    /// k_a, on the phase acceleration.
    pub k_a: f64,
}

/// Waveform adaptation (G9–G11), once per gait cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaveformConfig {
    /// Adapt the waveform at all.
    pub enabled: bool,
    /// Per-joint gains ([G]: 0.65 hip, 0.5 knee).
    pub gains: JointPair<WaveformGains>,
    /// Adapt only samples whose |Y − Y_r| exceeds this, rad (0 = adapt every sample).
    pub error_threshold: f64,
    /// Source of the actual acceleration.
    pub acceleration: AccelerationSource,
}

impl Default for WaveformConfig {
    fn default() -> Self {
        let k = |v| WaveformGains {
            k_s: v,
            k_v: v,
            k_a: v,
        };
        WaveformConfig {
            enabled: true,
            gains: JointPair {
                hip: k(0.65),
                knee: k(0.5),
            },
            error_threshold: 0.0,
            acceleration: AccelerationSource::Model,
        }
    }
}

/// Which joint's phase deviation drives the period adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseSource {
    /// Hip only †.
    Hip,
    /// Knee only.
    Knee,
    /// Sum of hip and knee Δs.
    Both,
}

/// Period adaptation (G12–G15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PeriodConfig {
    /// Adapt the period at all.
    pub enabled: bool,
    /// K_p, s⁻¹ (Ω in rad/s, S in rad).
    pub k_p: f64,
    /// K_i, s⁻¹.
    pub k_i: f64,
    /// Integration windows per cycle: ΔT_int = T/n_win ([G]: 32; default 2 †).
    pub n_win: usize,
    /// Joint(s) whose Δs is integrated.
    pub source: PhaseSource,
}

impl Default for PeriodConfig {
    fn default() -> Self {
        PeriodConfig {
            enabled: true,
            k_p: 2.5,
            k_i: 1.1,
            n_win: 2,
            source: PhaseSource::Hip,
        }
    }
}

/// How link masses and inertias are derived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentModel {
    /// Winter's segment fractions plus exoskeleton rods † (rehabtune's departure).
    Winter,
    /// [G]'s uniform rods: same m and L, lc = L/2, I = mL²/12.
    UniformRods,
}

/// The two-link human–robot leg (G16).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LegConfig {
    /// Body mass, kg.
    pub body_mass: f64,
    /// Body height, m.
    pub body_height: f64,
    /// Exoskeleton thigh mass (uniform rod), kg.
    pub exo_thigh_mass: f64,
    /// Exoskeleton shank mass (uniform rod), kg.
    pub exo_shank_mass: f64,
    /// `winter` or `uniform_rods`.
    pub segments: SegmentModel,
    /// Viscous joint friction b, N·m·s/rad.
    pub friction: JointPair<f64>,
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
    /// Add the inertia feed-forward M(q)ÿ_r to the robot torque (not in [G]).
    pub inertia_feedforward: bool,
}

impl Default for LegConfig {
    fn default() -> Self {
        LegConfig {
            body_mass: 70.0,
            body_height: 1.75,
            exo_thigh_mass: 4.0,
            exo_shank_mass: 3.0,
            segments: SegmentModel::Winter,
            friction: JointPair {
                hip: 1.0,
                knee: 0.5,
            },
            gravity: 9.81,
            inertia_feedforward: false,
        }
    }
}

/// Stiffness and damping of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceGains {
    /// N·m/rad.
    pub stiffness: f64,
    /// N·m·s/rad.
    pub damping: f64,
}

/// A Fourier series in degrees: y = a0 + Σ (a_k cos kφ + b_k sin kφ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourierDeg {
    /// Mean, degrees.
    pub a0: f64,
    /// Cosine coefficients a_1…a_n, degrees.
    pub a: Vec<f64>,
    /// Sine coefficients b_1…b_n, degrees.
    pub b: Vec<f64>,
}

/// Where the desired trajectory comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesiredSource {
    /// The Fourier coefficients below (`MODEL.md` §1.6).
    Fourier,
    /// A CSV of the form of `data/gait_normative.csv`, fitted to a Fourier series.
    Csv,
}

/// The desired trajectory y_d (`MODEL.md` §1.6). φ = 2π t/T_d, 0 = heel strike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesiredConfig {
    /// `fourier` or `csv`.
    pub source: DesiredSource,
    /// Coefficients per joint, degrees.
    pub fourier: JointPair<FourierDeg>,
    /// CSV file (columns gait_cycle_pct, hip_flexion_mean_deg, …, knee_flexion_mean_deg, …).
    pub csv: String,
    /// Order of the Fourier series fitted to the CSV.
    pub csv_order: usize,
}

impl Default for DesiredConfig {
    fn default() -> Self {
        DesiredConfig {
            source: DesiredSource::Fourier,
            fourier: JointPair {
                hip: FourierDeg {
                    a0: 15.206,
                    a: vec![19.393, -3.789, -0.625, 0.004],
                    b: vec![-1.239, -4.156, 1.874, -0.150],
                },
                knee: FourierDeg {
                    a0: 21.267,
                    a: vec![0.530, -15.076, -0.963, -0.313],
                    b: vec![-19.042, 5.145, 4.702, 0.002],
                },
            },
            csv: "data/gait_normative.csv".into(),
            csv_order: 4,
        }
    }
}

/// The initial reference waveform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialWaveform {
    /// The desired waveform itself.
    Desired,
    /// "A different waveform" (`MODEL.md` §1.6): low harmonics of y_d, scaled and offset.
    Different,
}

/// The initial reference (`MODEL.md` §1.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// `desired` or `different`.
    pub waveform: InitialWaveform,
    /// Harmonics of y_d kept (1…harmonics) †.
    pub harmonics: usize,
    /// Scale of the kept harmonics †.
    pub scale: f64,
    /// Offset added to a0 per joint, degrees † (−7.5 hip, +5.0 knee).
    pub offset_deg: JointPair<f64>,
}

impl Default for InitialConfig {
    fn default() -> Self {
        InitialConfig {
            waveform: InitialWaveform::Different,
            harmonics: 2,
            scale: 0.6,
            offset_deg: JointPair {
                hip: -7.5,
                knee: 5.0,
            },
        }
    }
}

/// Metrics (G20).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// RRMSE below which a joint counts as settled, per joint (0.075 hip, 0.03 knee).
    pub settle_threshold: JointPair<f64>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            settle_threshold: JointPair {
                hip: 0.075,
                knee: 0.03,
            },
        }
    }
}

/// The three conditions of [G] §3.2 (`MODEL.md` §1.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Different waveform, T_r = T_d = 2 s, period adaptation off, 30 s.
    One,
    /// Desired waveform, T_r0 = 1.5 s, both adaptations, 30 s.
    Two,
    /// Different waveform, T_r0 = 1.5 s, both adaptations, 40 s.
    Three,
}

impl Condition {
    /// From the paper's number 1, 2 or 3.
    pub fn from_number(n: u8) -> Option<Self> {
        match n {
            1 => Some(Condition::One),
            2 => Some(Condition::Two),
            3 => Some(Condition::Three),
            _ => None,
        }
    }

    /// The paper's number.
    pub fn number(self) -> u8 {
        match self {
            Condition::One => 1,
            Condition::Two => 2,
            Condition::Three => 3,
        }
    }

    /// Apply the preset to a configuration ([G] §3.2, `MODEL.md` §1.8): the initial waveform,
    /// the initial reference period, whether the period adapts (the waveform always does) and
    /// the duration; T_d = 2 s in all three.
    pub fn apply(self, c: &mut GaitConfig) {
        use InitialWaveform::{Desired, Different};
        let (waveform, initial_period, period, duration) = match self {
            Condition::One => (Different, 2.0, false, 30.0),
            Condition::Two => (Desired, 1.5, true, 30.0),
            Condition::Three => (Different, 1.5, true, 40.0),
        };
        c.desired_period = 2.0;
        c.initial.waveform = waveform;
        c.initial_period = initial_period;
        c.waveform.enabled = true;
        c.period.enabled = period;
        c.duration = duration;
    }

    /// The default configuration with this condition applied.
    pub fn config(self) -> GaitConfig {
        let mut c = GaitConfig::default();
        self.apply(&mut c);
        c
    }
}

fn check_fourier(c: &mut Checker, f: &FourierDeg, used: bool) {
    // A constant y_d has no range: its RRMSE (G20) divides by max y_d − min y_d = 0.
    c.require(
        "a",
        !used || f.a.iter().chain(f.b.iter()).any(|v| *v != 0.0),
        format!("{:?}", f.a),
        "a trajectory that varies: some a_k or b_k not 0 (the RRMSE divides by its range)",
    );
    c.require(
        "b",
        f.a.len() == f.b.len(),
        format!("{} coefficients", f.b.len()),
        &format!("as many sine as cosine coefficients ({})", f.a.len()),
    );
    for (i, v) in f.a.iter().chain(f.b.iter()).chain([&f.a0]).enumerate() {
        c.require(
            "a",
            v.is_finite(),
            v,
            &format!("finite coefficients (entry {i})"),
        );
    }
}

impl Validate for GaitConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("duration", self.duration, Range::POSITIVE);
        c.range("dt", self.dt, Range::OpenClosed(0.0, 0.005));
        if self.dt > 0.0 && self.duration > 0.0 {
            c.joint(
                &[("duration", self.duration), ("dt", self.dt)],
                self.duration / self.dt <= 1e8,
                "at most 1e8 steps: duration / dt <= 1e8",
            );
        }
        c.range("desired_period", self.desired_period, Range::POSITIVE);
        c.range("initial_period", self.initial_period, Range::POSITIVE);
        c.scope("oscillator", |c| {
            let o = &self.oscillator;
            c.int("kernels", o.kernels as i64, 2, Some(10_000));
            c.range("width", o.width, Range::POSITIVE);
            c.range("alpha", o.alpha, Range::POSITIVE);
            c.range("beta", o.beta, Range::POSITIVE);
            c.range("goal", o.goal, Range::Closed(-10.0, 10.0));
            c.range("amplitude", o.amplitude, Range::POSITIVE);
            c.range("omega_min", o.omega_min, Range::POSITIVE);
        });
        c.scope("fit", |c| {
            c.int(
                "initial_grid",
                self.fit.initial_grid as i64,
                16,
                Some(1_000_000),
            )
        });
        c.scope("waveform", |c| {
            c.scope("gains", |c| {
                for (name, g) in JOINTS.iter().zip(self.waveform.gains.as_array()) {
                    c.scope(name, |c| {
                        c.range("k_s", g.k_s, Range::OpenClosed(0.0, 1.0));
                        c.range("k_v", g.k_v, Range::OpenClosed(0.0, 1.0));
                        c.range("k_a", g.k_a, Range::OpenClosed(0.0, 1.0));
                    });
                }
            });
            c.range(
                "error_threshold",
                self.waveform.error_threshold,
                Range::NON_NEGATIVE,
            );
        });
        c.scope("period", |c| {
            c.range("k_p", self.period.k_p, Range::NON_NEGATIVE);
            c.range("k_i", self.period.k_i, Range::NON_NEGATIVE);
            c.int("n_win", self.period.n_win as i64, 1, Some(1000));
        });
        c.scope("leg", |c| {
            let l = &self.leg;
            c.range("body_mass", l.body_mass, Range::POSITIVE);
            c.range("body_height", l.body_height, Range::POSITIVE);
            c.range("exo_thigh_mass", l.exo_thigh_mass, Range::NON_NEGATIVE);
            c.range("exo_shank_mass", l.exo_shank_mass, Range::NON_NEGATIVE);
            c.scope("friction", |c| {
                c.range("hip", l.friction.hip, Range::NON_NEGATIVE);
                c.range("knee", l.friction.knee, Range::NON_NEGATIVE);
            });
            c.range("gravity", l.gravity, Range::NON_NEGATIVE);
        });
        for (section, pair) in [("robot", &self.robot), ("human", &self.human)] {
            c.scope(section, |c| {
                for (name, g) in JOINTS.iter().zip(pair.as_array()) {
                    c.scope(name, |c| {
                        c.range("stiffness", g.stiffness, Range::NON_NEGATIVE);
                        c.range("damping", g.damping, Range::NON_NEGATIVE);
                    });
                }
            });
        }
        c.scope("desired", |c| {
            c.scope("fourier", |c| {
                let used = self.desired.source == DesiredSource::Fourier;
                c.scope("hip", |c| check_fourier(c, &self.desired.fourier.hip, used));
                c.scope("knee", |c| {
                    check_fourier(c, &self.desired.fourier.knee, used)
                });
            });
            c.int("csv_order", self.desired.csv_order as i64, 1, Some(40));
        });
        c.scope("initial", |c| {
            c.int("harmonics", self.initial.harmonics as i64, 0, Some(100));
            c.range("scale", self.initial.scale, Range::AtLeast(0.0));
        });
        c.scope("constraints", |c| {
            let k = &self.constraints;
            c.range("smoothness", k.smoothness, Range::NON_NEGATIVE);
            c.int("grid", k.grid as i64, 8, Some(100_000));
            c.scope("limits", |c| {
                for (name, l) in JOINTS.iter().zip(k.limits.as_array()) {
                    c.scope(name, |c| {
                        c.require("y_min", !l.y_min.is_nan(), l.y_min, "a number or -inf");
                        c.require(
                            "y_max",
                            !l.y_max.is_nan() && l.y_max > l.y_min,
                            l.y_max,
                            &format!("a number above y_min = {}", l.y_min),
                        );
                        c.range("v_max", l.v_max, Range::Above(0.0).or_infinite());
                        c.range(
                            "trust_region",
                            l.trust_region,
                            Range::Above(0.0).or_infinite(),
                        );
                    });
                }
            });
        });
        c.scope("spasm", |c| {
            let s = &self.spasm;
            c.require(
                "cycles",
                s.cycles.iter().all(|&k| k >= 1),
                format!("{:?}", s.cycles),
                "window numbers >= 1",
            );
            c.range(
                "knee_flexion_deg",
                s.knee_flexion_deg,
                Range::Closed(-90.0, 90.0),
            );
            c.range("width", s.width, Range::OpenClosed(0.0, 1.0));
            c.range("stiffness_scale", s.stiffness_scale, Range::POSITIVE);
        });
        c.scope("metrics", |c| {
            c.scope("settle_threshold", |c| {
                c.range("hip", self.metrics.settle_threshold.hip, Range::POSITIVE);
                c.range("knee", self.metrics.settle_threshold.knee, Range::POSITIVE);
            });
        });
    }
}
