//! The closed loop's step of a BWS lockstep: the plant's right-hand side between control ticks
//! and the tick itself (sensors, metrics, safety, the three laws, hold), masked per lane.

use super::super::cap::LaneCaps;
use super::super::controllers::{
    PlatePositionController, PlatePositionMeasurement, RopeAngleController, RopeAngleMeasurement,
    RopeForceController, RopeForceMeasurement,
};
use super::super::metrics::{Accumulator, Status};
use super::super::plant::{ix, Outputs, Plant, Torques, N};
use super::super::safety::SafetyMonitor;
use super::super::scenario::PatientLanes;
use super::inputs::LaneScenarios;
use super::run::{BwsJob, BwsSeries};
use crate::core::{Keep, LaneSystem, Mask, Real};

/// The discrete state of the lanes' closed loops that is not the controllers': the safety
/// monitor and its events, the metrics, the recorded series and how each run ended. Written
/// over the lane type like the plant: a control tick updates every lane at once, masked.
pub(super) struct Control<F: Real> {
    pub(super) safety: SafetyMonitor<F>,
    /// `bws.safety.halt`, per lane.
    pub(super) halt: F::Mask,
    pub(super) metrics: Accumulator<F>,
    /// Per lane; recorded only by a one-configuration run.
    pub(super) series: Vec<Option<BwsSeries>>,
    /// Time of a runaway, per lane; NaN if none.
    pub(super) runaway_at: F,
    /// Time of a halting safety stop, per lane; NaN if none.
    pub(super) halted_at: F,
}

crate::lane_splice!(Control {
    safety,
    halt,
    metrics,
    series,
    runaway_at,
    halted_at
});

/// The closed loop of a batch of configurations in lockstep as a [`LaneSystem`]: the plant and
/// the three controllers, the safety monitor and the metrics of each lane computed together. The
/// lanes share the plant step, the control rate (and the number of plant steps), the switching
/// function, the bounds and the winch brake; each lane has its scenario and its own time (the
/// patient's motion computed once and splatted where the lanes run one scenario at one time,
/// [`LaneScenarios`]).
pub(super) struct Loop<'a, F: Real> {
    pub(super) plant: Plant<F>,
    pub(super) scenario: LaneScenarios<'a>,
    pub(super) tau: Torques<F>,
    pub(super) rope_angle: RopeAngleController<F>,
    pub(super) rope_force: RopeForceController<F>,
    pub(super) plate_position: PlatePositionController<F>,
    /// Desired vertical force after the safety clamp F_d, N.
    pub(super) f_d: F,
    pub(super) runaway_force: F,
    pub(super) runaway_tan: F,
    pub(super) runaway_torque: F,
    /// Control period T_c, s.
    pub(super) tc: f64,
    pub(super) steps_per_tick: usize,
    /// Plant steps left until the next control tick.
    pub(super) until_tick: usize,
    pub(super) control: Control<F>,
    /// Each lane's run's cap state (per run: set in `start`, read out in `finish`).
    pub(super) cap: LaneCaps,
    /// Each lane's configuration and scenario name (for its metrics).
    pub(super) jobs: Vec<BwsJob<'a>>,
    /// Record the time series (a one-configuration run).
    pub(super) record: bool,
}

crate::lane_splice!(Loop<'_> {
    plant,
    tau,
    rope_angle,
    rope_force,
    plate_position,
    f_d,
    runaway_force,
    runaway_tan,
    runaway_torque,
    control,
    jobs
});

impl<F: Real> LaneSystem<F, N> for Loop<'_, F> {
    /// The patient's position (x_p, z_p), the plant's only exogenous input, per lane.
    type Input = (F, F);

    #[inline(always)]
    fn input(&self, t: F) -> (F, F) {
        self.scenario.position(t)
    }

    #[inline(always)]
    fn derivative(&self, _t: F, x: &[F; N], &(x_p, z_p): &(F, F)) -> [F; N] {
        self.plant.derivative(x, &self.tau, x_p, z_p)
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: F,
        _x0: &[F; N],
        t1: F,
        x1: &mut [F; N],
        u1: &(F, F),
        active: F::Mask,
    ) -> F::Mask {
        // Inlined into the driver's loop, the control tick too (so that the 4-lane instance runs
        // it in AVX2 registers).
        self.until_tick -= 1;
        if self.until_tick != 0 {
            return F::Mask::splat(false);
        }
        self.until_tick = self.steps_per_tick;
        self.control_tick(t1, x1, *u1, active)
    }
}

impl<F: Real> Loop<'_, F> {
    /// The step that ends on a control tick at `t1` in state `x1`, the patient at `u1`: sensors,
    /// metrics (sampled at the control rate), then [`Loop::tick`]. Returns the lanes that stop
    /// (runaway or a halting safety event).
    #[inline(always)]
    pub(super) fn control_tick(
        &mut self,
        t1: F,
        x1: &[F; N],
        u1: (F, F),
        active: F::Mask,
    ) -> F::Mask {
        let out = self.plant.outputs(x1, u1.0, u1.1);
        // Runaway: forces or rope angle far beyond anything physical → diverged.
        let runaway = out.f_r.gt(self.runaway_force)
            | out.f_s.gt(self.runaway_force)
            | out.tan.abs().gt(self.runaway_tan);
        let c = &mut self.control;
        c.metrics.observe(
            active,
            t1,
            self.tc,
            out.f_r,
            out.cos,
            out.tan,
            x1[ix::XR],
            out.ds2,
        );
        let mut stop = active & runaway;
        c.runaway_at = F::select(stop, t1, c.runaway_at);
        let live = active & !stop;
        if live.any() {
            let p = self.patient_sample(t1);
            stop = stop | self.tick(t1, &p, x1, &out, live);
        }
        let due = self.cap.due::<F>() & active & !stop;
        if due.any() {
            stop = stop | self.cap_check(t1, due);
        }
        stop
    }

    /// The cap check of the lanes in `due` at their times `t1` ([`LaneCaps::check`]): each
    /// run's metrics so far, as if it ended at this tick. Returns the lanes capped here.
    #[inline(never)]
    fn cap_check(&mut self, t1: F, due: F::Mask) -> F::Mask {
        let (c, jobs) = (&self.control, &self.jobs);
        let rule = |l: usize| (jobs[l].cap, jobs[l].scenario.duration);
        let partial = |l: usize| {
            let job = &jobs[l];
            let estops = c.safety.events(l).to_vec();
            let mut m = c.metrics.clone();
            let pc = job.cfg.position_control.enabled;
            m.finish(l, Status::Ok, t1.lane(l), None, None, job.name, pc, estops)
                .to_json()
        };
        self.cap.check(t1, due, rule, partial)
    }

    /// Each lane's patient position, velocity and acceleration at its time `t`.
    #[inline(always)]
    pub(super) fn patient_sample(&self, t: F) -> PatientLanes<F> {
        self.scenario.sample(t)
    }

    /// One control tick at time `t` of the lanes in `live` on the measured state `s` with the
    /// patient at `p`: safety, the three laws, hold. Returns the lanes that stop.
    #[inline(always)]
    pub(super) fn tick(
        &mut self,
        t: F,
        p: &PatientLanes<F>,
        s: &[F; N],
        out: &Outputs<F>,
        live: F::Mask,
    ) -> F::Mask {
        let force_error = out.f_r * out.cos - self.f_d;
        let event = self
            .control
            .safety
            .check(live, t, out.tan, force_error, s[ix::XR]);

        let (rope_force, plate_position) = (self.rope_force, self.plate_position);
        let tau3 = self.rope_angle.update(
            self.tc,
            &RopeAngleMeasurement {
                x_p: p.x,
                xd_p: p.xd,
                xdd_p: p.xdd,
                x: s[ix::X],
                xd: s[ix::XD],
                f_r: out.f_r,
                sin_theta: out.sin,
            },
        );
        let tau1 = self.rope_force.update(
            self.tc,
            &RopeForceMeasurement {
                f_d: self.f_d,
                cos_theta: out.cos,
                f_r: out.f_r,
                ds: out.ds,
                xd_l: s[ix::XLD],
                xd_r: s[ix::XRD],
            },
        );
        let tau2 = if self.plant.winch_braked {
            F::splat(0.0)
        } else {
            self.plate_position.update(
                self.tc,
                &PlatePositionMeasurement {
                    x_r: s[ix::XR],
                    xd_r: s[ix::XRD],
                    theta2: s[ix::TH2],
                    theta2_d: s[ix::TH2D],
                    f_r: out.f_r,
                },
            )
        };
        if !live.all() {
            // The lanes that ended keep their controllers' state.
            self.rope_force.keep(live, &rope_force);
            self.plate_position.keep(live, &plate_position);
        }
        let lim = self.plant.limits;
        // A non-finite or absurd command means the discrete loop has gone unstable (e.g. the
        // reference filter at ω·T_c ≥ 0.83, or the sliding gains at too slow a rate): diverged.
        let runaway = |v: F, l: F| !v.is_finite() | v.abs().gt(self.runaway_torque * l);
        let runaway =
            runaway(tau1, lim.cylinder) | runaway(tau2, lim.winch) | runaway(tau3, lim.gantry);
        let ok = live & !runaway;
        let sat = |v: F, l: F| (v.clamp(-l, l), v.abs().ge(l));
        let (c1, s1) = sat(tau1, lim.cylinder);
        let (c2, s2) = sat(tau2, lim.winch);
        let (c3, s3) = sat(tau3, lim.gantry);
        self.tau = Torques {
            cylinder: F::select(ok, c1, self.tau.cylinder),
            winch: F::select(ok, c2, self.tau.winch),
            gantry: F::select(ok, c3, self.tau.gantry),
        };
        let braked = F::Mask::splat(self.plant.winch_braked);
        let c = &mut self.control;
        let runaway = live & runaway;
        c.runaway_at = F::select(runaway, t, c.runaway_at);
        c.metrics.tick(ok, [s1, s2 & !braked, s3]);
        if c.series.iter().any(Option::is_some) {
            for (i, r) in c.series.iter_mut().enumerate() {
                if let Some(r) = r.as_mut().filter(|_| ok.lane(i)) {
                    record(r, t.lane(i), p, s, out, self.f_d, &self.tau, i);
                }
            }
        }
        let halted = ok & event & c.halt;
        c.halted_at = F::select(halted, t, c.halted_at);
        runaway | halted
    }
}

/// Append lane `i` of a control tick at `t` to its recorded series.
#[allow(clippy::too_many_arguments)]
pub(super) fn record<F: Real>(
    r: &mut BwsSeries,
    t: f64,
    p: &PatientLanes<F>,
    s: &[F; N],
    out: &Outputs<F>,
    f_d: F,
    tau: &Torques<F>,
    i: usize,
) {
    let o = Outputs {
        sin: out.sin.lane(i),
        cos: out.cos.lane(i),
        ..Outputs::default()
    };
    r.t.push(t);
    r.x_p.push(p.x.lane(i));
    r.z_p.push(p.z.lane(i));
    r.x.push(s[ix::X].lane(i));
    r.theta.push(o.theta());
    r.f_r.push(out.f_r.lane(i));
    r.f_d.push(f_d.lane(i));
    r.f_s.push(out.f_s.lane(i));
    r.x_l.push(s[ix::XL].lane(i));
    r.x_r.push(s[ix::XR].lane(i));
    r.theta2.push(s[ix::TH2].lane(i));
    r.tau1.push(tau.cylinder.lane(i));
    r.tau2.push(tau.winch.lane(i));
    r.tau3.push(tau.gantry.lane(i));
}
