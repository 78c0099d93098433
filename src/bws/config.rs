//! Configuration of the active body-weight support [B] (Yu et al., 2016), `MODEL.md` §2–§3.
//!
//! Every parameter of the reconstructed plant, the three controllers, the safety limits and the
//! scenarios lives here once, under `bws.*`. Defaults are the `MODEL.md` values; † marks
//! rehabtune's own choices where [B] gives none. Units are in the doc comments; angles in rad.

use serde::{Deserialize, Serialize};

use crate::config::{Checker, Range, Validate};

/// The whole body-weight support system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BwsConfig {
    /// Desired vertical support force F_d, N ([B] Table 1: 600 N).
    pub desired_force: f64,
    /// The patient (a prescribed motion input).
    pub patient: PatientConfig,
    /// Gantry, its servo and the rope geometry, `MODEL.md` §2 (1)–(4).
    pub gantry: GantryConfig,
    /// Series-elastic unit: electric cylinder, plate 1, two springs, plate 2, §2 (5), (7)–(9).
    pub elastic: ElasticConfig,
    /// Winch and rope, §2 (6), (10).
    pub winch: WinchConfig,
    /// Numerics and controller sampling shared by the three loops.
    pub control: ControlConfig,
    /// Rope-angle sliding mode (A1–A8).
    pub rope_angle: RopeAngleConfig,
    /// Rope-force PID + sliding mode on spring deformation (§3.2, A14–A21).
    pub rope_force: RopeForceConfig,
    /// Plate-2 position PID + winch sliding mode (§3.3, A22–A28).
    pub position_control: PositionControlConfig,
    /// Safety limits (B11–B14).
    pub safety: SafetyConfig,
    /// The scenario: pretension followed by a patient motion (§3 "Scenarios").
    pub scenario: ScenarioConfig,
    /// Metrics (§3 "Metrics").
    pub metrics: MetricsConfig,
}

impl Default for BwsConfig {
    fn default() -> Self {
        BwsConfig {
            desired_force: 600.0,
            patient: PatientConfig::default(),
            gantry: GantryConfig::default(),
            elastic: ElasticConfig::default(),
            winch: WinchConfig::default(),
            control: ControlConfig::default(),
            rope_angle: RopeAngleConfig::default(),
            rope_force: RopeForceConfig::default(),
            position_control: PositionControlConfig::default(),
            safety: SafetyConfig::default(),
            scenario: ScenarioConfig::default(),
            metrics: MetricsConfig::default(),
        }
    }
}

/// Friction of one body, [B] (B15): d(v) = z sgn(v) + k v, with the stiction clamp
/// d_a = d + (sat(T, F_st) − d) exp(−(v/l)²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Coulomb level z, N.
    pub coulomb: f64,
    /// Viscous coefficient k, N·s/m.
    pub viscous: f64,
    /// Stribeck velocity l, m/s.
    pub stribeck_velocity: f64,
    /// Stiction level F_st, N.
    pub stiction: f64,
}

impl FrictionConfig {
    fn check(&self, c: &mut Checker) {
        c.range("coulomb", self.coulomb, Range::NON_NEGATIVE);
        c.range("viscous", self.viscous, Range::NON_NEGATIVE);
        c.range("stribeck_velocity", self.stribeck_velocity, Range::POSITIVE);
        c.range("stiction", self.stiction, Range::NON_NEGATIVE);
    }
}

/// The patient, a prescribed motion input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PatientConfig {
    /// Body mass m, kg (70 kg).
    pub mass: f64,
    /// Initial height of the rope attachment z_p0, m (1.0 m †).
    pub z0: f64,
    /// Gravity, m/s².
    pub gravity: f64,
}

impl Default for PatientConfig {
    fn default() -> Self {
        PatientConfig {
            mass: 70.0,
            z0: 1.0,
            gravity: 9.81,
        }
    }
}

/// Gantry (trolley) with its servo: §2 (1)–(4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GantryConfig {
    /// Height H of the gantry pulley above the floor, m (2.0 m †).
    pub height: f64,
    /// Gantry mass M, kg (20 kg).
    pub mass: f64,
    /// Motor inertia J_m3, kg·m² (1.5e-4 †).
    pub inertia: f64,
    /// Motor viscous damping c_m3, N·m·s/rad (1e-3 †).
    pub damping: f64,
    /// Drive-wheel radius R, m (0.02 †).
    pub radius: f64,
    /// Torque limit τ3, N·m (8 †).
    pub torque_limit: f64,
    /// Friction f_h (15 N, 10 N·s/m, 1e-3 m/s, 20 N †).
    pub friction: FrictionConfig,
}

impl Default for GantryConfig {
    fn default() -> Self {
        GantryConfig {
            height: 2.0,
            mass: 20.0,
            inertia: 1.5e-4,
            damping: 1e-3,
            radius: 0.02,
            torque_limit: 8.0,
            friction: FrictionConfig {
                coulomb: 15.0,
                viscous: 10.0,
                stribeck_velocity: 1e-3,
                stiction: 20.0,
            },
        }
    }
}

/// Series-elastic unit: electric cylinder driving plate 1, two parallel compression springs,
/// plate 2 on the 2:1 rope. §2 (5), (7)–(9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElasticConfig {
    /// Stiffness K_s1 of each of the two springs, N/m (10 000).
    pub spring_stiffness: f64,
    /// Rope stiffness K_s2, N/m (5 000).
    pub rope_stiffness: f64,
    /// Free length s0 of the springs (= x_r0 − x_l0), m (0.20 †).
    pub spring_free_length: f64,
    /// Initial plate-1 position x_l0, m (0 †).
    pub plate1_initial: f64,
    /// Plate-1 (cylinder slider) mass m_l, kg (1).
    pub plate1_mass: f64,
    /// Plate-2 mass m_r, kg (1).
    pub plate2_mass: f64,
    /// Cylinder motor inertia J_m1, kg·m² (4e-5 †).
    pub motor_inertia: f64,
    /// Cylinder motor damping c_m1, N·m·s/rad (1e-3 †).
    pub motor_damping: f64,
    /// Ball-screw lead, m (10 mm †).
    pub lead: f64,
    /// Screw efficiency η1 (0.9 †).
    pub efficiency: f64,
    /// Torque limit τ1, N·m (7 †).
    pub torque_limit: f64,
    /// Plate-1 friction f_l (10 N, 20 N·s/m, 1e-3 m/s, 12 N †).
    pub plate1_friction: FrictionConfig,
    /// Plate-2 friction f_r (2.5 N, 5 N·s/m, 1e-3 m/s, 3 N †).
    pub plate2_friction: FrictionConfig,
}

impl Default for ElasticConfig {
    fn default() -> Self {
        ElasticConfig {
            spring_stiffness: 10_000.0,
            rope_stiffness: 5_000.0,
            spring_free_length: 0.20,
            plate1_initial: 0.0,
            plate1_mass: 1.0,
            plate2_mass: 1.0,
            motor_inertia: 4e-5,
            motor_damping: 1e-3,
            lead: 0.010,
            efficiency: 0.9,
            torque_limit: 7.0,
            plate1_friction: FrictionConfig {
                coulomb: 10.0,
                viscous: 20.0,
                stribeck_velocity: 1e-3,
                stiction: 12.0,
            },
            plate2_friction: FrictionConfig {
                coulomb: 2.5,
                viscous: 5.0,
                stribeck_velocity: 1e-3,
                stiction: 3.0,
            },
        }
    }
}

/// Winch and rope: §2 (6), (10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WinchConfig {
    /// Motor inertia J_m2, kg·m² (1.2e-4 †).
    pub inertia: f64,
    /// Motor damping c_m2, N·m·s/rad (1e-3 †).
    pub damping: f64,
    /// Drum radius r, m (0.03 †).
    pub drum_radius: f64,
    /// Gear ratio j2 (10 †).
    pub gear_ratio: f64,
    /// Gear efficiency η2 (0.9 †).
    pub efficiency: f64,
    /// Torque limit τ2, N·m (7 †).
    pub torque_limit: f64,
    /// Rope friction f_v, in rope units at rope speed (5 N, 5 N·s/m, 1e-3 m/s, 6 N †).
    pub friction: FrictionConfig,
}

impl Default for WinchConfig {
    fn default() -> Self {
        WinchConfig {
            inertia: 1.2e-4,
            damping: 1e-3,
            drum_radius: 0.03,
            gear_ratio: 10.0,
            efficiency: 0.9,
            torque_limit: 7.0,
            friction: FrictionConfig {
                coulomb: 5.0,
                viscous: 5.0,
                stribeck_velocity: 1e-3,
                stiction: 6.0,
            },
        }
    }
}

/// The switching function sw(r) of the sliding-mode laws (`MODEL.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Switching {
    /// sgn(r), the paper's (chatters at the sample rate).
    Sign,
    /// sat(r/Φ), a boundary layer of width Φ (default).
    BoundaryLayer,
}

/// Which robustness bounds ρ1, ρ2 the force and winch loops use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bounds {
    /// Feed-forward bracket included, small ρ (default).
    Compensated,
    /// The paper's bounds (A21, A26/A28) without the bracket; runs saturated.
    Literal,
}

/// Numerics and the shared controller settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Plant RK4 step h, s (1e-4).
    pub plant_step: f64,
    /// Controller sample rate, Hz (5 kHz); its period must be a whole number of plant steps.
    pub rate: f64,
    /// Switching function of all three sliding-mode laws.
    pub switching: Switching,
    /// Robustness bounds of the force and winch loops.
    pub bounds: Bounds,
    /// Rope-force uncertainty bound ΔF_rmax of ρ3 (A8) and ρ2 (A28), N (20).
    pub delta_f_rmax: f64,
    /// A run whose spring or rope force exceeds this is a runaway and reported as diverged, N †.
    pub runaway_force: f64,
    /// A run whose rope angle exceeds this is a runaway and reported as diverged, rad †.
    pub runaway_angle: f64,
    /// A commanded torque beyond this multiple of its drive's limit (or non-finite) means the
    /// discrete loop went unstable: the run is reported as diverged †.
    pub runaway_torque: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            plant_step: 1e-4,
            rate: 5000.0,
            switching: Switching::BoundaryLayer,
            bounds: Bounds::Compensated,
            delta_f_rmax: 20.0,
            runaway_force: 10_000.0,
            runaway_angle: 0.5,
            runaway_torque: 1e6,
        }
    }
}

impl ControlConfig {
    /// Plant steps per controller tick, if the controller period is a whole number of steps.
    pub fn steps_per_tick(&self) -> Option<usize> {
        let n = 1.0 / (self.rate * self.plant_step);
        let k = n.round();
        (k >= 1.0 && (n - k).abs() <= 1e-6 * k).then_some(k as usize)
    }
}

/// Rope-angle sliding mode (A1–A8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeAngleConfig {
    /// λ3, 1/s (20).
    pub lambda: f64,
    /// k_r3, N·m·s/m (40).
    pub k_r: f64,
    /// Bound on the gantry friction f_hmax, N (30).
    pub f_hmax: f64,
    /// Boundary-layer width Φ3, m/s (0.01).
    pub phi: f64,
    /// ẍ_p feed-forward ε ẍ_p (off: θ grows about ten times).
    pub feedforward: bool,
}

impl Default for RopeAngleConfig {
    fn default() -> Self {
        RopeAngleConfig {
            lambda: 20.0,
            k_r: 40.0,
            f_hmax: 30.0,
            phi: 0.01,
            feedforward: true,
        }
    }
}

/// Rope-force PID + sliding mode on the spring deformation (§3.2, A14–A21).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeForceConfig {
    /// K_pF (0.3).
    pub k_p: f64,
    /// K_iF, 1/s (40).
    pub k_i: f64,
    /// K_dF, s (0.008).
    pub k_d: f64,
    /// Clamp of the integral term K_iF ∫e_F, N (±100 †).
    pub integral_limit: f64,
    /// Low-pass of the backward-difference derivative, rad/s: a = min(1, this·T_c) (300 †).
    pub derivative_cutoff: f64,
    /// Reference filter of Δs_d, rad/s (critically damped, 1000 †).
    pub filter_omega: f64,
    /// λ1, 1/s (60).
    pub lambda: f64,
    /// k_r1, N·m·s/m (25).
    pub k_r: f64,
    /// Boundary-layer width Φ1, m/s (0.05).
    pub phi: f64,
    /// Spring-force bound F_smax of the literal ρ1, N (800).
    pub f_smax: f64,
    /// Plate-2 friction bound f_rmax, N (10).
    pub f_rmax: f64,
    /// Plate-1 friction bound f_lmax, N (20).
    pub f_lmax: f64,
    /// Relative spring uncertainty of the compensated ρ1 (0.05 †).
    pub spring_uncertainty: f64,
}

impl Default for RopeForceConfig {
    fn default() -> Self {
        RopeForceConfig {
            k_p: 0.3,
            k_i: 40.0,
            k_d: 0.008,
            integral_limit: 100.0,
            derivative_cutoff: 300.0,
            filter_omega: 1000.0,
            lambda: 60.0,
            k_r: 25.0,
            phi: 0.05,
            f_smax: 800.0,
            f_rmax: 10.0,
            f_lmax: 20.0,
            spring_uncertainty: 0.05,
        }
    }
}

/// Plate-2 position PID + winch sliding mode (§3.3, A22–A28).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionControlConfig {
    /// Position control on; off = the winch is braked (θ2 held).
    pub enabled: bool,
    /// K_pX (0).
    pub k_p: f64,
    /// K_iX, 1/s (15).
    pub k_i: f64,
    /// K_dX, s (0; derivative on the measurement).
    pub k_d: f64,
    /// Deadband d on e_r, m (0 = off; 2 mm works).
    pub deadband: f64,
    /// Reference filter of θ_d2, rad/s (critically damped, 80 †).
    pub filter_omega: f64,
    /// λ2, 1/s (30).
    pub lambda: f64,
    /// k_r2, N·m·s/rad (0.03).
    pub k_r: f64,
    /// Boundary-layer width Φ2, rad/s (2).
    pub phi: f64,
    /// Rope-force bound F_rmax of the literal ρ2, N (800).
    pub f_rmax: f64,
    /// Rope friction bound f_vmax, N (10).
    pub f_vmax: f64,
}

impl Default for PositionControlConfig {
    fn default() -> Self {
        PositionControlConfig {
            enabled: true,
            k_p: 0.0,
            k_i: 15.0,
            k_d: 0.0,
            deadband: 0.0,
            filter_omega: 80.0,
            lambda: 30.0,
            k_r: 0.03,
            phi: 2.0,
            f_rmax: 800.0,
            f_vmax: 10.0,
        }
    }
}

/// Safety limits (B11–B14), checked from the end of pretension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Lower clamp of the unloading ratio c = F_d/(m g) (0.1 †).
    pub c_min: f64,
    /// Upper clamp of c; F_d = min(scheduled F_d, c_max m g) (0.9 †).
    pub c_max: f64,
    /// Maximum lateral force F_latm, N; θ_max = atan(F_latm/F_d) (30 N †).
    pub lateral_force_max: f64,
    /// Force band |F_r cos θ − F_d|, N (50 †).
    pub force_band: f64,
    /// Plate-2 range |x_r − s0|, m (0.10 †).
    pub plate_range: f64,
    /// Halt the run at the first event.
    pub halt: bool,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            c_min: 0.1,
            c_max: 0.9,
            lateral_force_max: 30.0,
            force_band: 50.0,
            plate_range: 0.10,
            halt: false,
        }
    }
}

/// Which patient motion follows the pretension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// The pretension step alone.
    Step,
    /// Squat: linear ramps down, hold, up, hold.
    Squat,
    /// Walking with sway and bob.
    Walk,
    /// Patient motion from a CSV of t, x_p, z_p.
    Csv,
}

impl ScenarioKind {
    /// The name used in settings and folder names.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Step => "step",
            ScenarioKind::Squat => "squat",
            ScenarioKind::Walk => "walk",
            ScenarioKind::Csv => "csv",
        }
    }
}

/// The scenario (§3 "Scenarios").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// `step`, `squat`, `walk` or `csv`.
    pub kind: ScenarioKind,
    /// Pretension: 0 → F_d step from a just-taut rope, s (5).
    pub pretension: f64,
    /// Squat profile †.
    pub squat: SquatConfig,
    /// Walking profile †.
    pub walk: WalkConfig,
    /// CSV patient motion.
    pub csv: CsvConfig,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig {
            kind: ScenarioKind::Step,
            pretension: 5.0,
            squat: SquatConfig::default(),
            walk: WalkConfig::default(),
            csv: CsvConfig::default(),
        }
    }
}

/// Squat: linear ramps (the paper's ramp signal) †.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquatConfig {
    /// Depth Δz of the squat, m (0.5).
    pub depth: f64,
    /// Duration of the way down, s (1.5).
    pub down: f64,
    /// Hold at the bottom, s (2).
    pub hold: f64,
    /// Duration of the way up, s (1.5).
    pub up: f64,
    /// Hold at the top after rising, s (2).
    pub hold_end: f64,
}

impl Default for SquatConfig {
    fn default() -> Self {
        SquatConfig {
            depth: 0.5,
            down: 1.5,
            hold: 2.0,
            up: 1.5,
            hold_end: 2.0,
        }
    }
}

/// Walking: x_p = s·(v τ + A sin 2πfτ), z_p = z_p0 + s·B sin 2πfτ †.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkConfig {
    /// Walking speed v, m/s (0.7).
    pub speed: f64,
    /// Sway amplitude A along x, m (0.08).
    pub sway_amplitude: f64,
    /// Bob amplitude B along z, m (0.04).
    pub bob_amplitude: f64,
    /// Step frequency f of sway and bob, Hz (1.2).
    pub frequency: f64,
    /// Duration of the smooth onset s(u) = 3u² − 2u³, u = τ/onset, s (0.5).
    pub onset: f64,
    /// Smooth onset on; off = the raw onset (speed jumps to v + 2πfA).
    pub smooth_onset: bool,
    /// Walking time after pretension, s (20).
    pub duration: f64,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            speed: 0.7,
            sway_amplitude: 0.08,
            bob_amplitude: 0.04,
            frequency: 1.2,
            onset: 0.5,
            smooth_onset: true,
            duration: 20.0,
        }
    }
}

/// Patient motion from a CSV file: columns t (s, from the end of pretension), x_p, z_p (m);
/// an optional header line. Velocities and accelerations by finite differences.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CsvConfig {
    /// Path of the CSV file (required when `kind = "csv"`).
    pub path: String,
}

/// Metrics (§3 "Metrics").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Settling band of the step's force error, N (2.5).
    pub settle_band: f64,
    /// Window of the step's steady-state error (its last seconds), s (1).
    pub steady_window: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            settle_band: 2.5,
            steady_window: 1.0,
        }
    }
}

impl BwsConfig {
    /// Simulated duration of the scenario, s (the CSV's is known only once it is read).
    pub fn duration(&self) -> f64 {
        let s = &self.scenario;
        s.pretension
            + match s.kind {
                ScenarioKind::Step | ScenarioKind::Csv => 0.0,
                ScenarioKind::Squat => s.squat.down + s.squat.hold + s.squat.up + s.squat.hold_end,
                ScenarioKind::Walk => s.walk.duration,
            }
    }

    /// Apply the preset of a scenario: set its kind (its profile keeps its settings).
    pub fn apply_scenario(&mut self, kind: ScenarioKind) {
        self.scenario.kind = kind;
    }
}

impl Validate for BwsConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("desired_force", self.desired_force, Range::POSITIVE);
        c.scope("patient", |c| {
            let p = &self.patient;
            c.range("mass", p.mass, Range::POSITIVE);
            c.range("gravity", p.gravity, Range::POSITIVE);
            c.range("z0", p.z0, Range::Open(0.0, self.gantry.height));
        });
        c.scope("gantry", |c| {
            let g = &self.gantry;
            c.range("height", g.height, Range::POSITIVE);
            c.range("mass", g.mass, Range::POSITIVE);
            c.range("inertia", g.inertia, Range::NON_NEGATIVE);
            c.range("damping", g.damping, Range::NON_NEGATIVE);
            c.range("radius", g.radius, Range::POSITIVE);
            c.range("torque_limit", g.torque_limit, Range::POSITIVE);
            c.scope("friction", |c| g.friction.check(c));
        });
        c.scope("elastic", |c| {
            let e = &self.elastic;
            c.range("spring_stiffness", e.spring_stiffness, Range::POSITIVE);
            c.range("rope_stiffness", e.rope_stiffness, Range::POSITIVE);
            c.range("spring_free_length", e.spring_free_length, Range::POSITIVE);
            c.range(
                "plate1_initial",
                e.plate1_initial,
                Range::Closed(-10.0, 10.0),
            );
            c.range("plate1_mass", e.plate1_mass, Range::NON_NEGATIVE);
            c.range("plate2_mass", e.plate2_mass, Range::POSITIVE);
            c.range("motor_inertia", e.motor_inertia, Range::NON_NEGATIVE);
            c.range("motor_damping", e.motor_damping, Range::NON_NEGATIVE);
            c.range("lead", e.lead, Range::POSITIVE);
            c.range("efficiency", e.efficiency, Range::OpenClosed(0.0, 1.0));
            c.range("torque_limit", e.torque_limit, Range::POSITIVE);
            c.scope("plate1_friction", |c| e.plate1_friction.check(c));
            c.scope("plate2_friction", |c| e.plate2_friction.check(c));
            c.require(
                "plate1_mass",
                e.plate1_mass > 0.0 || e.motor_inertia > 0.0,
                e.plate1_mass,
                "> 0 unless elastic.motor_inertia > 0 (σ must be positive)",
            );
        });
        c.scope("winch", |c| {
            let w = &self.winch;
            c.range("inertia", w.inertia, Range::POSITIVE);
            c.range("damping", w.damping, Range::NON_NEGATIVE);
            c.range("drum_radius", w.drum_radius, Range::POSITIVE);
            c.range("gear_ratio", w.gear_ratio, Range::POSITIVE);
            c.range("efficiency", w.efficiency, Range::OpenClosed(0.0, 1.0));
            c.range("torque_limit", w.torque_limit, Range::POSITIVE);
            c.scope("friction", |c| w.friction.check(c));
        });
        c.scope("control", |c| {
            let k = &self.control;
            c.range("plant_step", k.plant_step, Range::OpenClosed(0.0, 1e-3));
            c.range("rate", k.rate, Range::Closed(10.0, 1e6));
            if k.plant_step > 0.0 && k.rate > 0.0 {
                c.require(
                    "rate",
                    k.steps_per_tick().is_some(),
                    k.rate,
                    "a rate whose period 1/rate is a whole number (>= 1) of control.plant_step",
                );
                let s = &self.scenario;
                let mut fields = vec![
                    ("plant_step", k.plant_step),
                    ("/bws.scenario.pretension", s.pretension),
                ];
                match s.kind {
                    ScenarioKind::Walk => {
                        fields.push(("/bws.scenario.walk.duration", s.walk.duration))
                    }
                    ScenarioKind::Squat => fields.extend([
                        ("/bws.scenario.squat.down", s.squat.down),
                        ("/bws.scenario.squat.hold", s.squat.hold),
                        ("/bws.scenario.squat.up", s.squat.up),
                        ("/bws.scenario.squat.hold_end", s.squat.hold_end),
                    ]),
                    ScenarioKind::Step | ScenarioKind::Csv => {}
                }
                c.joint(
                    &fields,
                    self.duration() / k.plant_step <= 1e8,
                    &format!(
                        "at most 1e8 steps: duration {} s / plant_step <= 1e8",
                        self.duration()
                    ),
                );
            }
            c.range("delta_f_rmax", k.delta_f_rmax, Range::NON_NEGATIVE);
            c.range("runaway_force", k.runaway_force, Range::POSITIVE);
            c.range("runaway_torque", k.runaway_torque, Range::Above(1.0));
            c.range(
                "runaway_angle",
                k.runaway_angle,
                Range::OpenClosed(0.0, std::f64::consts::FRAC_PI_2),
            );
        });
        c.scope("rope_angle", |c| {
            let a = &self.rope_angle;
            c.range("lambda", a.lambda, Range::NON_NEGATIVE);
            c.range("k_r", a.k_r, Range::NON_NEGATIVE);
            c.range("f_hmax", a.f_hmax, Range::NON_NEGATIVE);
            c.range("phi", a.phi, Range::POSITIVE);
        });
        c.scope("rope_force", |c| {
            let f = &self.rope_force;
            c.range("k_p", f.k_p, Range::NON_NEGATIVE);
            c.range("k_i", f.k_i, Range::NON_NEGATIVE);
            c.range("k_d", f.k_d, Range::NON_NEGATIVE);
            c.range("integral_limit", f.integral_limit, Range::NON_NEGATIVE);
            c.range("derivative_cutoff", f.derivative_cutoff, Range::POSITIVE);
            c.range("filter_omega", f.filter_omega, Range::POSITIVE);
            c.range("lambda", f.lambda, Range::NON_NEGATIVE);
            c.range("k_r", f.k_r, Range::NON_NEGATIVE);
            c.range("phi", f.phi, Range::POSITIVE);
            c.range("f_smax", f.f_smax, Range::NON_NEGATIVE);
            c.range("f_rmax", f.f_rmax, Range::NON_NEGATIVE);
            c.range("f_lmax", f.f_lmax, Range::NON_NEGATIVE);
            c.range(
                "spring_uncertainty",
                f.spring_uncertainty,
                Range::Closed(0.0, 1.0),
            );
        });
        c.scope("position_control", |c| {
            let p = &self.position_control;
            c.range("k_p", p.k_p, Range::NON_NEGATIVE);
            c.range("k_i", p.k_i, Range::NON_NEGATIVE);
            c.range("k_d", p.k_d, Range::NON_NEGATIVE);
            c.range("deadband", p.deadband, Range::Closed(0.0, 0.1));
            c.range("filter_omega", p.filter_omega, Range::POSITIVE);
            c.range("lambda", p.lambda, Range::NON_NEGATIVE);
            c.range("k_r", p.k_r, Range::NON_NEGATIVE);
            c.range("phi", p.phi, Range::POSITIVE);
            c.range("f_rmax", p.f_rmax, Range::NON_NEGATIVE);
            c.range("f_vmax", p.f_vmax, Range::NON_NEGATIVE);
        });
        c.scope("safety", |c| {
            let s = &self.safety;
            c.range("c_min", s.c_min, Range::Closed(0.0, 1.0));
            c.range("c_max", s.c_max, Range::OpenClosed(0.0, 1.0));
            c.require(
                "c_max",
                s.c_max >= s.c_min,
                s.c_max,
                "c_max >= safety.c_min",
            );
            c.range("lateral_force_max", s.lateral_force_max, Range::POSITIVE);
            c.range("force_band", s.force_band, Range::POSITIVE);
            c.range("plate_range", s.plate_range, Range::POSITIVE);
        });
        c.scope("scenario", |c| {
            let s = &self.scenario;
            c.range("pretension", s.pretension, Range::Closed(0.0, 1e4));
            c.scope("squat", |c| {
                let q = &s.squat;
                c.range(
                    "depth",
                    q.depth,
                    Range::Open(-self.gantry.height, self.patient.z0),
                );
                c.range("down", q.down, Range::POSITIVE);
                c.range("hold", q.hold, Range::NON_NEGATIVE);
                c.range("up", q.up, Range::POSITIVE);
                c.range("hold_end", q.hold_end, Range::NON_NEGATIVE);
            });
            c.scope("walk", |c| {
                let w = &s.walk;
                c.range("speed", w.speed, Range::Closed(-10.0, 10.0));
                c.range("sway_amplitude", w.sway_amplitude, Range::Closed(0.0, 1.0));
                c.range("bob_amplitude", w.bob_amplitude, Range::Closed(0.0, 0.5));
                c.range("frequency", w.frequency, Range::Closed(0.0, 100.0));
                c.range("onset", w.onset, Range::POSITIVE);
                c.range("duration", w.duration, Range::Closed(0.0, 1e4));
            });
            c.scope("csv", |c| {
                c.require(
                    "path",
                    s.kind != ScenarioKind::Csv || !s.csv.path.trim().is_empty(),
                    format!("{:?}", s.csv.path),
                    "a file path when scenario.kind = \"csv\"",
                );
            });
            c.require(
                "kind",
                self.duration() > 0.0 || s.kind == ScenarioKind::Csv,
                s.kind.name(),
                "a scenario with a positive duration",
            );
        });
        c.scope("metrics", |c| {
            c.range("settle_band", self.metrics.settle_band, Range::POSITIVE);
            c.range("steady_window", self.metrics.steady_window, Range::POSITIVE);
        });
    }
}
