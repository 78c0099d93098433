//! The reconstructed plant of the active body-weight support \[B\], `docs/model.md` §2.2 eqs (1)–(10):
//! gantry with its servo, the series-elastic unit (electric cylinder, plate 1, two parallel
//! compression springs, plate 2 on the 2:1 rope), the winch, the unilateral rope and springs,
//! friction (B15) with the stiction clamp on all four bodies. The patient is a prescribed motion
//! input; the three drive torques are inputs (held by the controllers between ticks).
//!
//! State (8): x, ẋ (gantry), x_l, ẋ_l (plate 1), x_r, ẋ_r (plate 2), θ2, θ̇2 (winch, > 0 reeling in).

use super::config::BwsConfig;
use super::friction::Friction;
use crate::core::Real;
use crate::core::State;

/// Plant state dimension.
pub const N: usize = 8;
/// The plant state.
pub type PlantState = State<N>;

/// Indices into the state vector.
pub mod ix {
    /// Gantry position x, m.
    pub const X: usize = 0;
    /// Gantry velocity ẋ, m/s.
    pub const XD: usize = 1;
    /// Plate-1 position x_l, m.
    pub const XL: usize = 2;
    /// Plate-1 velocity ẋ_l, m/s.
    pub const XLD: usize = 3;
    /// Plate-2 position x_r, m.
    pub const XR: usize = 4;
    /// Plate-2 velocity ẋ_r, m/s.
    pub const XRD: usize = 5;
    /// Winch angle θ2, rad.
    pub const TH2: usize = 6;
    /// Winch speed θ̇2, rad/s.
    pub const TH2D: usize = 7;
}

/// Drive torques τ_m1 (cylinder), τ_m2 (winch), τ_m3 (gantry), N·m; per lane for a batch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Torques<F: Real = f64> {
    /// Cylinder τ_m1.
    pub cylinder: F,
    /// Winch τ_m2.
    pub winch: F,
    /// Gantry τ_m3.
    pub gantry: F,
}

impl<F: Real> Torques<F> {
    /// Every lane zero.
    pub fn zero() -> Self {
        let z = F::splat(0.0);
        Torques {
            cylinder: z,
            winch: z,
            gantry: z,
        }
    }

    /// Set lane `i` to `t`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, t: &Torques) {
        self.cylinder.set_lane(i, t.cylinder);
        self.winch.set_lane(i, t.winch);
        self.gantry.set_lane(i, t.gantry);
    }
}

/// Plant parameters with the derived constants of eqs (4), (6), (7). Plain data; `F` = `f64`
/// for one configuration, a lane type for a batch (each lane its own parameters; the winch
/// brake is shared by a batch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant<F: Real = f64> {
    /// H, m.
    pub height: F,
    /// Hanging length L_h0 at which the rope is just taut, m.
    pub hang0: F,
    /// s0 = free spring length, m.
    pub s0: F,
    /// x_r0, m (plate-2 position of the just-taut rope).
    pub x_r0: F,
    /// K_s1 (each spring), N/m.
    pub k_s1: F,
    /// K_s2 (rope), N/m.
    pub k_s2: F,
    /// Gantry: M, R, J_m3, c_m3.
    pub mass_gantry: F,
    /// R, m.
    pub radius: F,
    /// c_m3, N·m·s/rad.
    pub c_m3: F,
    /// ε = J_m3/R + M R, kg·m (4).
    pub epsilon: F,
    /// Cylinder: β = 2π/lead, rad/m (7).
    pub beta: F,
    /// α = lead/(2π η1), m/rad (7).
    pub alpha: F,
    /// σ = α m_l + J_m1 β, kg·m (7).
    pub sigma: F,
    /// c_m1, N·m·s/rad.
    pub c_m1: F,
    /// m_r, kg.
    pub m_r: F,
    /// J_m2, kg·m².
    pub j_m2: F,
    /// c_m2, N·m·s/rad.
    pub c_m2: F,
    /// k_r = r/j2, m/rad (6).
    pub k_r: F,
    /// r/(j2 η2), m/rad: rope force to winch torque (10).
    pub winch_gain: F,
    /// Torque limits τ1, τ2, τ3, N·m.
    pub limits: Torques<F>,
    /// Friction of the gantry f_h.
    pub f_h: Friction<F>,
    /// Friction of plate 1 f_l.
    pub f_l: Friction<F>,
    /// Friction of plate 2 f_r.
    pub f_r: Friction<F>,
    /// Friction of the rope f_v (at rope speed k_r θ̇2).
    pub f_v: Friction<F>,
    /// Winch braked: θ2 held (position control off).
    pub winch_braked: bool,
    /// Reciprocals and products precomputed for the right-hand side.
    k: Derived<F>,
}

/// Constants of the right-hand side, precomputed (divisions are slow).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Derived<F: Real> {
    inv_radius: F,
    c_m3_over_r: F,
    inv_epsilon: F,
    c_m1_beta: F,
    inv_alpha: F,
    inv_sigma: F,
    inv_m_r: F,
    inv_winch_gain: F,
    inv_j_m2: F,
}

/// The plant's outputs at one instant (what the sensors measure), per lane for a batch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs<F: Real = f64> {
    /// tan θ_x = (x_p − x)/(H − z_p) (θ_x itself by [`Outputs::theta`]).
    pub tan: F,
    /// sin θ_x.
    pub sin: F,
    /// cos θ_x.
    pub cos: F,
    /// Hanging length L_h, m (1).
    pub hang: F,
    /// Spring compression Δs, m (5).
    pub ds: F,
    /// Spring force F_s (each spring), N (5).
    pub f_s: F,
    /// Rope stretch Δs2, m (6).
    pub ds2: F,
    /// Rope force F_r, N (5).
    pub f_r: F,
}

impl Outputs {
    /// Rope angle θ_x = atan2(x_p − x, H − z_p), rad (1).
    pub fn theta(&self) -> f64 {
        self.sin.atan2(self.cos)
    }
}

impl Default for Plant {
    /// The plant of the default configuration, the rope just taut at the default start height
    /// (L_h0 = H − z_p0), as the default step scenario starts.
    fn default() -> Self {
        let c = BwsConfig::default();
        Plant::new(&c, c.gantry.height - c.patient.z0)
    }
}

impl Plant {
    /// From the configuration; `hang0` is the hanging length at t = 0 (just-taut rope).
    pub fn new(c: &BwsConfig, hang0: f64) -> Self {
        let e = &c.elastic;
        let g = &c.gantry;
        let w = &c.winch;
        let two_pi = std::f64::consts::TAU;
        let beta = two_pi / e.lead; // (7) θ1 = β x_l
        let alpha = e.lead / (two_pi * e.efficiency); // (7)
        let epsilon = g.inertia / g.radius + g.mass * g.radius; // (4) ε = J_m3/R + M R
        let sigma = alpha * e.plate1_mass + e.motor_inertia * beta; // (7) σ = α m_l + J_m1 β
        let winch_gain = w.drum_radius / (w.gear_ratio * w.efficiency); // (10) r/(j2 η2)
        Plant {
            height: g.height,
            hang0,
            s0: e.spring_free_length,
            x_r0: e.plate1_initial + e.spring_free_length,
            k_s1: e.spring_stiffness,
            k_s2: e.rope_stiffness,
            mass_gantry: g.mass,
            radius: g.radius,
            c_m3: g.damping,
            epsilon,
            beta,
            alpha,
            sigma,
            c_m1: e.motor_damping,
            m_r: e.plate2_mass,
            j_m2: w.inertia,
            c_m2: w.damping,
            k_r: w.drum_radius / w.gear_ratio, // (6) k_r = r/j2
            winch_gain,
            limits: Torques {
                cylinder: e.torque_limit,
                winch: w.torque_limit,
                gantry: g.torque_limit,
            },
            f_h: Friction::new(&g.friction),
            f_l: Friction::new(&e.plate1_friction),
            f_r: Friction::new(&e.plate2_friction),
            f_v: Friction::new(&w.friction),
            winch_braked: !c.position_control.enabled,
            k: Derived {
                inv_radius: 1.0 / g.radius,
                c_m3_over_r: g.damping / g.radius,
                inv_epsilon: 1.0 / epsilon,
                c_m1_beta: e.motor_damping * beta,
                inv_alpha: 1.0 / alpha,
                inv_sigma: 1.0 / sigma,
                inv_m_r: 1.0 / e.plate2_mass,
                inv_winch_gain: 1.0 / winch_gain,
                inv_j_m2: 1.0 / w.inertia,
            },
        }
    }

    /// The initial state: gantry above the patient at `x_p0`, springs free, rope just taut.
    pub fn initial_state(&self, x_p0: f64, x_l0: f64) -> PlantState {
        let mut s = PlantState::zeros();
        s[ix::X] = x_p0;
        s[ix::XL] = x_l0;
        s[ix::XR] = self.x_r0;
        s
    }
}

impl<F: Real> Plant<F> {
    /// Rope geometry, springs and rope force for the state `s` and patient position (x_p, z_p),
    /// per lane.
    #[inline(always)]
    pub fn outputs(&self, s: &[F; N], x_p: F, z_p: F) -> Outputs<F> {
        let zero = F::splat(0.0);
        let dx = x_p - s[ix::X];
        let dz = self.height - z_p;
        let hang = (dx * dx + dz * dz).sqrt(); // (1) L_h
        let inv = F::splat(1.0) / hang;
        let sin = dx * inv;
        let cos = dz * inv;
        let ds = self.s0 - (s[ix::XR] - s[ix::XL]); // (5) Δs = s0 − (x_r − x_l)
        let f_s = self.k_s1 * ds.max_num(zero); // (5) compression only
        let ds2 = (s[ix::XR] - self.x_r0) * 2.0 + (hang - self.hang0) + self.k_r * s[ix::TH2]; // (6)
        let f_r = self.k_s2 * ds2.max_num(zero); // (5) the rope pulls only
        Outputs {
            tan: dx / dz,
            sin,
            cos,
            hang,
            ds,
            f_s,
            ds2,
            f_r,
        }
    }

    /// ṡ = f(s) with the torques held and the patient at (x_p, z_p), per lane. Eqs (1)–(10),
    /// (B15).
    #[inline(always)]
    pub fn derivative(&self, s: &[F; N], tau: &Torques<F>, x_p: F, z_p: F) -> [F; N] {
        let zero = F::splat(0.0);
        let dx = x_p - s[ix::X];
        let dz = self.height - z_p;
        // The terms of (5), (6) that do not wait on the square root are formed first (L_h is
        // on every body's path).
        let ds2_rest = (s[ix::XR] - self.x_r0) * 2.0 + self.k_r * s[ix::TH2] - self.hang0;
        let ds = self.s0 - (s[ix::XR] - s[ix::XL]);
        let f_s = self.k_s1 * ds.max_num(zero); // (5)
        let hang = (dx * dx + dz * dz).sqrt(); // (1)
        let sin = dx / hang; // sin θ_x
        let stretch = (hang + ds2_rest).max_num(zero); // (6) Δs2 = 2(x_r − x_r0) + (L_h − L_h0) + k_r θ2
        let f_r = self.k_s2 * stretch; // (5) F_r = K_s2 max(0, Δs2)

        let k = &self.k;
        // Gantry, (3): ε ẍ = τ_m3 − (c_m3/R) ẋ + φ (F_r sin θ_x − f_h), φ = R.
        let xd = s[ix::XD];
        let drive3 = tau.gantry - k.c_m3_over_r * xd;
        let lateral = f_r * sin;
        let t_h = drive3 * k.inv_radius + lateral;
        let f_h = self.f_h.force(xd, t_h);
        let xdd = (drive3 + self.radius * (lateral - f_h)) * k.inv_epsilon;

        // Plate 1, (8): σ ẍ_l = τ_m1 − c_m1 β ẋ_l − α (2 F_s + f_l).
        let xld = s[ix::XLD];
        let drive1 = tau.cylinder - k.c_m1_beta * xld;
        let t_l = drive1 * k.inv_alpha - f_s * 2.0;
        let f_l = self.f_l.force(xld, t_l);
        let xldd = (drive1 - self.alpha * (f_s * 2.0 + f_l)) * k.inv_sigma;

        // Plate 2, (9): m_r ẍ_r = 2 F_s − 2 F_r − f_r.
        let xrd = s[ix::XRD];
        let t_r = f_s * 2.0 - (self.k_s2 * 2.0) * stretch; // 2F_s − 2F_r
        let f_rr = self.f_r.force(xrd, t_r);
        let xrdd = (t_r - f_rr) * k.inv_m_r;

        // Winch, (10): J_m2 θ̈2 = τ_m2 − c_m2 θ̇2 − (r/(j2 η2)) (F_r + f_v); braked: θ2 held.
        let (th2d, th2dd) = if self.winch_braked {
            (zero, zero)
        } else {
            let w = s[ix::TH2D];
            let drive2 = tau.winch - self.c_m2 * w;
            let t_v = drive2 * k.inv_winch_gain - f_r;
            let f_v = self.f_v.force(self.k_r * w, t_v);
            (w, (drive2 - self.winch_gain * (f_r + f_v)) * k.inv_j_m2)
        };

        [xd, xdd, xld, xldd, xrd, xrdd, th2d, th2dd]
    }
}

crate::lane_fields!(Torques {
    lanes: [cylinder, winch, gantry],
});
crate::lane_fields!(Plant {
    lanes: [
        height,
        hang0,
        s0,
        x_r0,
        k_s1,
        k_s2,
        mass_gantry,
        radius,
        c_m3,
        epsilon,
        beta,
        alpha,
        sigma,
        c_m1,
        m_r,
        j_m2,
        c_m2,
        k_r,
        winch_gain,
        limits,
        f_h,
        f_l,
        f_r,
        f_v,
        k
    ],
    shared: [winch_braked],
});
crate::lane_fields!(Derived {
    lanes: [
        inv_radius,
        c_m3_over_r,
        inv_epsilon,
        c_m1_beta,
        inv_alpha,
        inv_sigma,
        inv_m_r,
        inv_winch_gain,
        inv_j_m2
    ],
});
