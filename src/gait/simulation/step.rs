//! The step of a gait lockstep: the right-hand side per lane (oscillator, leg, impedance and
//! human torques) and what every step adds after it (the period and RRMSE windows, the
//! samples, the cycle's and window's end, a runaway), in lane arithmetic.

use std::f64::consts::TAU;

use crate::core::{LaneState, LaneSystem, Mask, Real};

use super::super::adaptation::{phase_deviation_lanes, PeriodWindows};
use super::super::cycle_samples::SampleRow;
use super::super::leg::{LegDynamics, Trig};
use super::super::metrics::{GaitMetrics, OpenWindows};
use super::super::oscillator::{ForcingTable, OscillatorConstants};
use super::lane::Lane;
use super::run::{Signals, N};

/// (t, x, ẋ) of one evaluation.
pub(super) type Evaluated<F> = (F, LaneState<F, N>, LaneState<F, N>);

/// The running simulation of a batch of lanes (one lane: the scalar run): the per-lane
/// parameters of the continuous dynamics as lanes, Ω per lane, and each lane's discrete state.
pub(super) struct GaitSim<'m, F: Real> {
    pub(super) lanes: Vec<Lane<'m>>,
    pub(super) osc: OscillatorConstants<F>,
    pub(super) leg: LegDynamics<F>,
    /// Robot stiffness, damping per joint.
    pub(super) k_r: [F; 2],
    pub(super) b_r: [F; 2],
    /// Human stiffness (the knee's scaled during a spasm), damping per joint.
    pub(super) k_h: [F; 2],
    pub(super) b_h: [F; 2],
    /// Every lane sees the same desired signal and spasm: evaluated once for all.
    pub(super) shared_desired: bool,
    /// Every lane's forcing is its table, on one grid: interpolated in lanes.
    pub(super) shared_grid: bool,
    /// Lanes with the inertia feed-forward M ÿ_r.
    pub(super) feedforward: F::Mask,
    /// Lanes whose period adaptation reads the hip's Δs, the knee's, or their sum.
    pub(super) source_hip: F::Mask,
    pub(super) source_both: F::Mask,
    /// Lanes with the period adaptation, and their window 2π/n_win.
    pub(super) period_on: F::Mask,
    pub(super) window_spacing: F,
    /// The open period windows' areas.
    pub(super) period_windows: PeriodWindows<F>,
    /// The open RRMSE windows.
    pub(super) open_windows: OpenWindows<F>,
    /// Does any lane record its time series?
    pub(super) record: bool,
    pub(super) omega: F,
    pub(super) omega_max: f64,
    /// Each lane's steps done.
    pub(super) step: F,
    pub(super) dt: f64,
    /// (t, x, ẋ) of the last evaluation in `after_step`.
    pub(super) cache: Option<Evaluated<F>>,
}

crate::lane_splice!(GaitSim<'_> {
    osc,
    leg,
    k_r,
    b_r,
    k_h,
    b_h,
    feedforward,
    source_hip,
    source_both,
    period_on,
    window_spacing,
    period_windows,
    open_windows,
    omega,
    step
});

impl<F: Real> GaitSim<'_, F> {
    /// Right-hand side and ż at (t, x), per lane, and the step's signals into `s` (every field
    /// written; filled in place, as a returned struct of many lanes is copied through memory).
    #[inline(always)]
    pub(super) fn eval(
        &self,
        t: F,
        x: &LaneState<F, N>,
        s: &mut Signals<F>,
    ) -> (LaneState<F, N>, [F; 2]) {
        let omega = self.omega;
        let zero = F::splat(0.0);
        let mut f = [zero; 2];
        let mut k_h = self.k_h;
        // The per-lane look-ups: forcing table (or kernel sum), desired signal, spasm.
        if self.shared_grid {
            f = ForcingTable::eval_lanes(|l| &self.lanes[l].table, x[0]);
        } else {
            for (l, lane) in self.lanes.iter().enumerate() {
                let fl = lane.forcing(x[0].lane(l));
                f[0].set_lane(l, fl[0]);
                f[1].set_lane(l, fl[1]);
            }
        }
        let t0 = t.lane(0);
        if self.shared_desired && (F::LANES == 1 || t.eq_lanes(F::splat(t0)).all()) {
            let (y_d, yd_d, stiffer) = self.lanes[0].desired_at(t0);
            s.y_d = y_d.map(F::splat);
            s.yd_d = yd_d.map(F::splat);
            if let Some(scale) = stiffer {
                k_h[1] *= F::splat(scale);
            }
        } else {
            for (l, lane) in self.lanes.iter().enumerate() {
                let (y_d, yd_d, stiffer) = lane.desired_at(t.lane(l));
                for j in 0..2 {
                    s.y_d[j].set_lane(l, y_d[j]);
                    s.yd_d[j].set_lane(l, yd_d[j]);
                }
                if let Some(scale) = stiffer {
                    k_h[1].set_lane(l, k_h[1].lane(l) * scale);
                }
            }
        }
        let mut dx = [zero; N];
        dx[0] = omega;
        let mut zdot = [zero; 2];
        let q = [x[5], x[6]];
        let qd = [x[7], x[8]];
        let mut y_r = [zero; 2];
        for j in 0..2 {
            let (y, z) = (x[1 + 2 * j], x[2 + 2 * j]);
            let (ydot, zd) = self.osc.rhs(omega, y, z, f[j]);
            dx[1 + 2 * j] = ydot;
            dx[2 + 2 * j] = zd;
            zdot[j] = zd;
            y_r[j] = y;
            s.yd_r[j] = ydot;
            s.ydd_r[j] = omega * zd;
        }
        let trig = Trig::new(q);
        let h = self.leg.bias_trig(trig, qd);
        let cq2 = trig.c2;
        let ff = if self.feedforward.any() {
            let m = self.leg.mass_times(cq2, s.ydd_r);
            [
                F::select(self.feedforward, m[0], zero),
                F::select(self.feedforward, m[1], zero),
            ]
        } else {
            [zero; 2]
        };
        let mut rhs = [zero; 2];
        for j in 0..2 {
            // [G] eqs. (18)–(19): impedance + Coriolis/gravity compensation (+ optional M ÿ_r)
            s.tau_r[j] =
                self.k_r[j] * (y_r[j] - q[j]) + self.b_r[j] * (s.yd_r[j] - qd[j]) + h[j] + ff[j];
            // [G] eq. (17): the human as a spring–damper toward y_d
            s.tau_h[j] = k_h[j] * (s.y_d[j] - q[j]) + self.b_h[j] * (s.yd_d[j] - qd[j]);
            rhs[j] = s.tau_r[j] + s.tau_h[j] - h[j] - self.leg.friction[j] * qd[j];
        }
        // [G] eq. (16)
        s.qdd = self.leg.solve(cq2, rhs);
        dx[5] = qd[0];
        dx[6] = qd[1];
        dx[7] = s.qdd[0];
        dx[8] = s.qdd[1];
        (dx, zdot)
    }

    /// Δs of each lane's period-adaptation source. \[G\] eq. (12)
    #[inline(always)]
    pub(super) fn delta_s(&self, x: &LaneState<F, N>, s: &Signals<F>) -> F {
        let ds = |j: usize| phase_deviation_lanes(x[1 + 2 * j], s.yd_r[j], x[5 + j], x[7 + j]);
        let (hip, knee) = (ds(0), ds(1));
        F::select(
            self.source_both,
            hip + knee,
            F::select(self.source_hip, hip, knee),
        )
    }

    /// The step's bookkeeping of the lanes in `active`, in lane arithmetic: the period window's
    /// area, the RRMSE window's sums (a lane entering a new window closes its open one).
    #[inline(always)]
    pub(super) fn accumulate(
        &mut self,
        x: &LaneState<F, N>,
        s: &Signals<F>,
        delta_s: F,
        active: F::Mask,
    ) {
        self.period_windows.accumulate(delta_s, self.dt, active);
        let lanes = &mut self.lanes;
        self.open_windows.add(
            self.step,
            self.dt,
            [x[1], x[3]],
            s.y_d,
            active,
            |l, k, w| lanes[l].windows.close(k, w),
        );
    }

    /// Append the step's sample to the cycle's samples of the lanes in `active`: φ, Ω, and per
    /// joint the reference (y, y′ = z, y″ = ż/Ω) and the actual (q, q̇, q̈).
    #[inline(always)]
    pub(super) fn push_sample(
        &mut self,
        x: &LaneState<F, N>,
        s: &Signals<F>,
        zdot: [F; 2],
        active: F::Mask,
    ) {
        let omega = self.omega;
        let row: SampleRow<F> = [
            x[0],
            omega,
            x[1],
            x[2],
            zdot[0] / omega,
            x[5],
            x[7],
            s.qdd[0],
            x[3],
            x[4],
            zdot[1] / omega,
            x[6],
            x[8],
            s.qdd[1],
        ];
        for l in (0..F::LANES).filter(|&l| active.lane(l)) {
            self.lanes[l].samples.rows.push(row.map(|v| v.lane(l)));
        }
    }

    /// Record the step's row of the lanes in `active` that record.
    #[inline(always)]
    pub(super) fn record(
        &mut self,
        t: F,
        x: &LaneState<F, N>,
        s: &Signals<F>,
        delta_s: F,
        active: F::Mask,
    ) {
        if !self.record {
            return;
        }
        for l in (0..F::LANES).filter(|&l| active.lane(l)) {
            let omega = self.omega.lane(l);
            self.lanes[l].record(l, t.lane(l), x, omega, s, delta_s.lane(l));
        }
    }
}

impl<F: Real> LaneSystem<F, N> for GaitSim<'_, F> {
    /// The gait loop is autonomous between steps.
    type Input = ();

    #[inline(always)]
    fn input(&self, _t: F) {}

    #[inline(always)]
    fn derivative(&self, t: F, x: &LaneState<F, N>, _u: &()) -> LaneState<F, N> {
        // The first RK4 stage of a step is evaluated at the point `after_step` just evaluated.
        if let Some((tc, xc, dx)) = &self.cache {
            if tc.eq_lanes(t).all() && xc.iter().zip(x).all(|(a, b)| a.eq_lanes(*b).all()) {
                return *dx;
            }
        }
        self.eval(t, x, &mut Signals::default()).0
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: F,
        x0: &LaneState<F, N>,
        t1: F,
        x1: &mut LaneState<F, N>,
        _u1: &(),
        active: F::Mask,
    ) -> F::Mask {
        self.step = F::select(active, self.step + 1.0, self.step);
        let mut s = Signals::default();
        let (mut dx, mut zdot) = self.eval(t1, x1, &mut s);
        let delta_s = self.delta_s(x1, &s);
        self.accumulate(x1, &s, delta_s, active);
        // The lanes whose φ crossed a multiple of 2π (a cycle's end) or of 2π/n_win (a period
        // window's end): the same test as `core::multiple_crossed`, in lanes.
        let (phi0, phi1) = (x0[0], x1[0]);
        let crossed = |spacing: F| (phi1 / spacing).floor().gt((phi0 / spacing).floor());
        let cycle_end = crossed(F::splat(TAU));
        let window_end = self.period_on & crossed(self.window_spacing);
        let events = active & (cycle_end | window_end);
        let mut capped = F::Mask::splat(false);
        if events.any() {
            for l in (0..F::LANES).filter(|&l| events.lane(l)) {
                let o = self.lanes[l].events(
                    l,
                    self.dt,
                    t1.lane(l),
                    (phi0.lane(l), phi1.lane(l)),
                    self.omega.lane(l),
                    &mut self.period_windows,
                );
                self.omega.set_lane(l, o);
            }
            // The lanes that changed nothing evaluate to the same values again.
            (dx, zdot) = self.eval(t1, x1, &mut s);
            capped = self.cap_check(t1, active & cycle_end);
        }
        self.cache = Some((t1, *x1, dx));
        self.push_sample(x1, &s, zdot, active);
        self.record(t1, x1, &s, delta_s, active);
        // A runaway is a divergence: angles beyond a full turn, or Ω beyond the step's resolution.
        let bound = F::splat(4.0 * TAU);
        let mut runaway = self.omega.gt(F::splat(self.omega_max));
        for v in &x1[1..N - 2] {
            runaway = runaway | v.abs().gt(bound);
        }
        let stop = active & runaway;
        if stop.any() {
            for (l, lane) in self.lanes.iter_mut().enumerate() {
                if stop.lane(l) {
                    lane.diverged = true;
                }
            }
        }
        stop | capped
    }
}

impl<F: Real> GaitSim<'_, F> {
    /// The cap check at a reference cycle's end of the lanes in `due` at their times `t1`
    /// ([`crate::gait::cap::RunCap::check`]): each run's metrics so far. Returns the lanes
    /// capped here.
    fn cap_check(&mut self, t1: F, due: F::Mask) -> F::Mask {
        let mut capped = F::Mask::splat(false);
        let omega = self.omega;
        for (l, lane) in self.lanes.iter_mut().enumerate() {
            if !due.lane(l) || !lane.cap.armed() {
                continue;
            }
            let (cfg, w, c) = (&lane.model.cfg, &lane.windows, &lane.ref_cycle_start);
            let failures = &lane.fit_failures;
            let partial =
                || GaitMetrics::new(cfg, w, c, None, failures.clone(), omega.lane(l)).to_json();
            if lane.cap.check(t1.lane(l), partial) {
                capped.set_lane(l, true);
            }
        }
        capped
    }
}
