//! The one-way coupling: the simulated gait of \[G\] as the patient motion of the BWS of \[B\].
//!
//! Geometry of the two-link leg (`docs/model.md` §1.5; q1 thigh from vertical, a2 = q1 − q2 the
//! shank's absolute angle, ankle = foot point, no foot segment):
//!
//! ```text
//! hip height above the ankle   h(q)  = L1 cos q1 + L2 cos(q1 − q2)                       (C1)
//!                              ḣ     = −L1 sin q1 q̇1 − L2 sin(q1 − q2)(q̇1 − q̇2)
//! ankle forward of the hip     a(q)  = L1 sin q1 + L2 sin(q1 − q2)                       (C2)
//! second leg (symmetry)        q_B(φ) = q_A(φ − π)   (half a cycle later, in phase)       (C3)
//! pelvis (longer leg carries)  h_p   = max(h(q_A), h(q_B))                               (C4)
//!   smoothed (double support)  h_p   = (h_A + h_B)/2 + √(((h_A − h_B)/2)² + ε²)            (C4′)
//! patient height               z_p   = z_p0 + s(u)·(h_p − mean h_p)                      (C5)
//! forward position             x_p   = s(u)·(L_stride φ/2π + A sin φ)                    (C6)
//! stride from the geometry     L_stride = 2 (a(q_d(0)) − a(q_d(π)))                      (C7)
//! ```
//!
//! (C4) has a kink at every change of stance leg (ż_p jumps from ≈ −0.38 to +0.21 m/s for the
//! default gait): a point-footed leg with an instantaneous transfer of support. (C4′) is the
//! double support: a smooth maximum with blend ε (`full.stance_blend`, 0 = (C4)).
//!
//! (C6) advances one stride per oscillator cycle, so at the current period: ẋ_p = L Ω/2π. s(u) is
//! the BWS walking scenario's smooth onset, u = τ/onset. Without a foot model (C4) swings more
//! than real walking: about 6 cm peak to peak for the default desired gait, against the 4–5 cm of
//! a real pelvis (a rolling foot and ankle plantar-flexion flatten the arcs).
//!
//! The second leg needs q_A half a cycle back; during the first half cycle (φ < π) that lies
//! before the start, where the leg is taken to have followed the initial reference it starts on
//! (the gait starts on its trajectory, so q_B is continuous in value and rate at φ = π).

use std::f64::consts::{PI, TAU};

use super::config::FullConfig;
use crate::bws::scenario::Sampled;
use crate::core::hermite;
use crate::gait::leg::Leg;
use crate::gait::trajectory::Fourier;
use crate::gait::TimeSeries;

/// Hip height above the ankle, (C1), m.
#[inline]
pub fn hip_height(leg: &Leg, q: [f64; 2]) -> f64 {
    leg.thigh.l * q[0].cos() + leg.shank.l * (q[0] - q[1]).cos()
}

/// Its rate ḣ, (C1), m/s.
#[inline]
pub fn hip_height_rate(leg: &Leg, q: [f64; 2], qd: [f64; 2]) -> f64 {
    -leg.thigh.l * q[0].sin() * qd[0] - leg.shank.l * (q[0] - q[1]).sin() * (qd[0] - qd[1])
}

/// Ankle forward of the hip, (C2), m.
#[inline]
pub fn ankle_forward(leg: &Leg, q: [f64; 2]) -> f64 {
    leg.thigh.l * q[0].sin() + leg.shank.l * (q[0] - q[1]).sin()
}

/// Stride length from the leg geometry and a gait [hip, knee] in phase, (C7), m: twice the
/// distance between the ankles at heel strike (φ = 0) of the leading leg.
pub fn stride_length(leg: &Leg, gait: &[Fourier; 2]) -> f64 {
    let q = |phi: f64| [gait[0].eval(phi)[0], gait[1].eval(phi)[0]];
    2.0 * (ankle_forward(leg, q(0.0)) - ankle_forward(leg, q(PI)))
}

/// The pelvis height (C4) of a gait given in phase, at `n` equally spaced phases of one cycle:
/// (φ, h_p, index of the carrying leg 0 = A, 1 = B).
pub fn pelvis_of_gait(
    leg: &Leg,
    gait: &[Fourier; 2],
    n: usize,
    eps: f64,
) -> Vec<(f64, f64, usize)> {
    let q = |phi: f64| [gait[0].eval(phi)[0], gait[1].eval(phi)[0]];
    (0..n)
        .map(|i| {
            let phi = i as f64 * TAU / n as f64;
            let ha = hip_height(leg, q(phi));
            let hb = hip_height(leg, q(phi - PI));
            let (h, _) = smooth_max(ha, 0.0, hb, 0.0, eps);
            (phi, h, usize::from(ha < hb))
        })
        .collect()
}

/// The smooth maximum (C4′) of a and b with its time derivative:
/// m = (a + b)/2 + √(d² + ε²), d = (a − b)/2; ṁ = (ȧ + ḃ)/2 + d ḋ/√(d² + ε²). ε = 0: max(a, b).
#[inline]
pub fn smooth_max(a: f64, ad: f64, b: f64, bd: f64, eps: f64) -> (f64, f64) {
    if eps <= 0.0 {
        return if a >= b { (a, ad) } else { (b, bd) };
    }
    let d = 0.5 * (a - b);
    let r = (d * d + eps * eps).sqrt();
    (0.5 * (a + b) + r, 0.5 * (ad + bd) + d * 0.5 * (ad - bd) / r)
}

/// Strict local maxima of a periodic sampled signal.
pub fn periodic_maxima(v: &[f64]) -> usize {
    let n = v.len();
    (0..n)
        .filter(|&i| {
            let p = v[(i + n - 1) % n];
            let q = v[(i + 1) % n];
            v[i] > p && v[i] >= q
        })
        .count()
}

/// The patient motion derived from a gait run, on the gait's time grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// The motion handed to the BWS (τ from the end of pretension = gait time).
    pub motion: Sampled,
    /// Second leg's [hip, knee] angles, rad, per gait sample (C3).
    pub q_b: [Vec<f64>; 2],
    /// Hip height above the stance ankle h_p, m, per gait sample (C4), before the onset.
    pub pelvis: Vec<f64>,
    /// Carrying leg per gait sample: 0 = the simulated leg A, 1 = the mirrored leg B.
    pub stance: Vec<u8>,
    /// Mean of h_p over the run, m.
    pub pelvis_mean: f64,
    /// Stride length used, m.
    pub stride_length: f64,
}

/// The smooth onset s(u) = 3u² − 2u³, u = τ/T_on, with ṡ and s̈ (T_on = 0: s = 1).
#[inline]
pub fn onset(tau: f64, t_on: f64) -> (f64, f64, f64) {
    if t_on <= 0.0 || tau >= t_on {
        return (1.0, 0.0, 0.0);
    }
    let u = (tau / t_on).max(0.0);
    (
        u * u * (3.0 - 2.0 * u),
        6.0 * u * (1.0 - u) / t_on,
        (6.0 - 12.0 * u) / (t_on * t_on),
    )
}

/// Build the patient motion (C1)–(C7) from a recorded gait time series (uniform step).
/// `history` [hip, knee] is the leg's motion before the start, in phase (the initial reference
/// the gait starts on); `z0` is the patient's mean height z_p0 of the BWS.
pub fn couple(
    ts: &TimeSeries,
    history: &[Fourier; 2],
    leg: &Leg,
    stride: f64,
    cfg: &FullConfig,
    z0: f64,
) -> Coupling {
    let n = ts.t.len();
    let dt = if n >= 2 { ts.t[1] - ts.t[0] } else { 1.0 };
    let (qh, qk) = (&ts.joints[0].q, &ts.joints[1].q);
    let (vh, vk) = (&ts.joints[0].qd, &ts.joints[1].qd);
    let phi = &ts.phi;
    let mut q_b = [Vec::with_capacity(n), Vec::with_capacity(n)];
    let mut pelvis = Vec::with_capacity(n);
    let mut pelvis_rate = Vec::with_capacity(n);
    let mut stance = Vec::with_capacity(n);
    for k in 0..n {
        // (C3): leg B at φ − π (φ + π during the first half cycle), located in the φ series;
        // between samples Ω is constant (it changes only between steps), so φ is linear in t
        // there and the fraction u is exact.
        let target = phi[k] - PI;
        let (qb, qdb) = if target < phi[0] || n < 2 {
            // before the start: the initial reference the gait started on, in phase
            let [h, hp, _] = history[0].eval(target - phi[0]);
            let [kn, kp, _] = history[1].eval(target - phi[0]);
            ([h, kn], [hp * ts.omega[k], kp * ts.omega[k]])
        } else {
            let j = phi.partition_point(|&p| p <= target).clamp(1, n - 1) - 1;
            let u = ((target - phi[j]) / (phi[j + 1] - phi[j])).clamp(0.0, 1.0);
            let (h1, d1) = hermite(qh, vh, j, u, dt);
            let (h2, d2) = hermite(qk, vk, j, u, dt);
            // dt_B/dt = Ω(t)/Ω(t_B)
            let r = ts.omega[k] / ts.omega[j];
            ([h1, h2], [d1 * r, d2 * r])
        };
        let qa = [qh[k], qk[k]];
        let qda = [vh[k], vk[k]];
        // (C4): the longer leg carries (smoothed by ε, (C4′)).
        let (ha, hb) = (hip_height(leg, qa), hip_height(leg, qb));
        let (hda, hdb) = (hip_height_rate(leg, qa, qda), hip_height_rate(leg, qb, qdb));
        let (h, hd) = smooth_max(ha, hda, hb, hdb, cfg.stance_blend);
        pelvis.push(h);
        pelvis_rate.push(hd);
        stance.push(u8::from(ha < hb));
        q_b[0].push(qb[0]);
        q_b[1].push(qb[1]);
    }
    let mean = if n > 0 {
        pelvis.iter().sum::<f64>() / n as f64
    } else {
        0.0
    };
    let l = stride;
    let a = cfg.sway_amplitude;
    let mut m = Sampled {
        dt,
        ..Default::default()
    };
    for k in 0..n {
        let tau = ts.t[k];
        let (s, sd, sdd) = onset(tau, cfg.onset);
        let om = ts.omega[k];
        let (sn, cs) = phi[k].sin_cos();
        // (C6) before the onset, with its time derivatives (φ̇ = Ω, Ω̇ = 0 between steps)
        let g = l * phi[k] / TAU + a * sn;
        let gd = (l / TAU + a * cs) * om;
        let gdd = -a * sn * om * om;
        m.x.push(s * g);
        m.xd.push(sd * g + s * gd);
        m.xdd.push(sdd * g + 2.0 * sd * gd + s * gdd);
        // (C5)
        let dz = pelvis[k] - mean;
        m.z.push(z0 + s * dz);
        m.zd.push(sd * dz + s * pelvis_rate[k]);
    }
    Coupling {
        motion: m,
        q_b,
        pelvis,
        stance,
        pelvis_mean: mean,
        stride_length: stride,
    }
}
