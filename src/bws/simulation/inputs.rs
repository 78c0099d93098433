//! The patient's motion per lane of a BWS lockstep, each lane at its own time: computed once
//! and splatted where the lanes run one scenario at one time, sampled motions on one grid
//! interpolated in lanes, else lane by lane (a walking motion read from its table).

use std::sync::Arc;

use super::super::motion_table::MotionTable;
use super::super::scenario::{Motion, PatientLanes, PatientSample, Sampled, Scenario};
use super::run::BwsJob;
use crate::core::{Mask, Real};

/// One lane's patient motion: its scenario, read from the process's table of it where there is
/// one (walking, [`MotionTable`]), else computed.
#[derive(Clone)]
pub(super) struct LaneMotion<'a> {
    pub(super) scenario: &'a Scenario,
    pub(super) table: Option<Arc<MotionTable>>,
    /// Half a step past the run's last time n·dt: the lane reads no later time.
    pub(super) end: f64,
    /// The position and the sample at n·dt, which an ended lane is given (a frozen lane's
    /// right-hand side is still evaluated in the lockstep: at its own final input it stays
    /// the tame value it was, where a made-up input could send it to a slow path).
    pub(super) end_position: (f64, f64),
    pub(super) end_sample: PatientSample,
}

impl<'a> LaneMotion<'a> {
    /// The motion of `job` for its run of plant steps of `dt`.
    pub(super) fn new(job: &BwsJob<'a>, dt: f64) -> Self {
        let (scenario, n_steps) = (job.scenario, job.steps);
        LaneMotion {
            scenario,
            table: job.table.clone(),
            end: (n_steps as f64 + 0.5) * dt,
            end_position: scenario.position(n_steps as f64 * dt),
            end_sample: scenario.sample(n_steps as f64 * dt),
        }
    }

    /// Does the lane's run read the motion at `t`? (Not once it has ended: the driver still
    /// evaluates the input for it, which the frozen lane never uses; it is given its final
    /// input instead, and the motion is not computed.)
    #[inline(always)]
    pub(super) fn runs_at(&self, t: f64) -> bool {
        t <= self.end
    }

    /// [`Scenario::position`].
    #[inline(always)]
    pub(super) fn position(&self, t: f64) -> (f64, f64) {
        match &self.table {
            Some(m) => m.position(t),
            None => self.scenario.position(t),
        }
    }

    /// [`Scenario::sample`].
    #[inline(always)]
    pub(super) fn sample(&self, t: f64) -> PatientSample {
        match &self.table {
            Some(m) => m.sample(t),
            None => self.scenario.sample(t),
        }
    }
}

/// The scenarios of a lockstep's lanes, one per lane, each lane at its own time.
pub(super) struct LaneScenarios<'a> {
    pub(super) motions: Vec<LaneMotion<'a>>,
    /// Each lane's scenario number ([`BwsJob::id`]).
    pub(super) ids: Vec<usize>,
    /// Every lane runs one scenario: at one time, the patient's motion is computed (or looked
    /// up) once and splatted.
    pub(super) shared: bool,
    /// Every lane's motion is sampled (the coupled gaits) on one grid after one pretension:
    /// at one time, the segment is located once, the Hermite computed in lanes.
    pub(super) sampled: Option<(f64, Vec<&'a Sampled>)>,
}

impl<'a> LaneScenarios<'a> {
    /// `job`'s scenario in each of `lanes` lanes, for its run of plant steps of `dt`.
    pub(super) fn new(job: &BwsJob<'a>, lanes: usize, dt: f64) -> Self {
        let mut s = LaneScenarios {
            motions: vec![LaneMotion::new(job, dt); lanes],
            ids: vec![job.id; lanes],
            shared: true,
            sampled: None,
        };
        s.share();
        s
    }

    /// Lane `l` of `from` into `self`.
    pub(super) fn splice(&mut self, l: usize, from: &mut Self) {
        std::mem::swap(&mut self.motions[l], &mut from.motions[l]);
        self.ids[l] = from.ids[l];
        self.share();
    }

    /// What the lanes' motions share.
    pub(super) fn share(&mut self) {
        self.shared = self.ids.iter().all(|&i| i == self.ids[0]);
        let s0 = self.motions[0].scenario;
        self.sampled = match &s0.motion {
            Motion::Sampled(m0) => self
                .motions
                .iter()
                .map(|lm| match &lm.scenario.motion {
                    Motion::Sampled(m)
                        if m.same_grid(m0)
                            && lm.scenario.pretension.to_bits() == s0.pretension.to_bits() =>
                    {
                        Some(m)
                    }
                    _ => None,
                })
                .collect::<Option<Vec<&Sampled>>>()
                .map(|ms| (s0.pretension, ms)),
            _ => None,
        };
    }

    /// The lanes' common time, if they are at one.
    #[inline(always)]
    pub(super) fn one_time<F: Real>(t: F) -> Option<f64> {
        let t0 = t.lane(0);
        (F::LANES == 1 || t.eq_lanes(F::splat(t0)).all()).then_some(t0)
    }

    /// Each lane's patient position at its time `t`.
    #[inline(always)]
    pub(super) fn position<F: Real>(&self, t: F) -> (F, F) {
        if let Some(t0) = Self::one_time(t) {
            if self.shared {
                let (x_p, z_p) = self.motions[0].position(t0);
                return (F::splat(x_p), F::splat(z_p));
            }
            if let Some((pretension, motions)) = &self.sampled {
                return Sampled::position_lanes(motions, t0 - pretension);
            }
        }
        let (mut x_p, mut z_p) = (F::splat(0.0), F::splat(0.0));
        for (i, m) in self.motions.iter().enumerate() {
            let ti = t.lane(i);
            let (x, z) = if m.runs_at(ti) {
                m.position(ti)
            } else {
                m.end_position
            };
            x_p.set_lane(i, x);
            z_p.set_lane(i, z);
        }
        (x_p, z_p)
    }

    /// Each lane's patient position, velocity and acceleration at its time `t`.
    #[inline(always)]
    pub(super) fn sample<F: Real>(&self, t: F) -> PatientLanes<F> {
        if let Some(t0) = Self::one_time(t) {
            if self.shared {
                return PatientLanes::splat(&self.motions[0].sample(t0));
            }
            if let Some((pretension, motions)) = &self.sampled {
                return Sampled::sample_lanes(motions, t0 - pretension);
            }
        }
        let mut p = PatientLanes::splat(&PatientSample::default());
        for (i, m) in self.motions.iter().enumerate() {
            let ti = t.lane(i);
            let sample = if m.runs_at(ti) {
                m.sample(ti)
            } else {
                m.end_sample
            };
            p.set_lane(i, &sample);
        }
        p
    }
}
