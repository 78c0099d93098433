//! The fixed parts of the gait model ([`GaitModel`]), built once from the configuration: the
//! kernels, the leg, the desired and initial trajectories, the impedances, and the fit of a
//! joint's weights to a trajectory by the configured method (eq. (8), least squares, or the
//! constrained fit).

use std::f64::consts::TAU;
use std::sync::{Arc, OnceLock};

use super::spasm::Spasm;
use crate::gait::config::{FitMethod, GaitConfig, JointLimits};
use crate::gait::constrained::{ConstrainedFit, SteadyStateMap};
use crate::gait::fitting::{fit_eq8, fit_least_squares, FitError, Phases};
use crate::gait::leg::Leg;
use crate::gait::oscillator::{target_forcing, Kernels};
use crate::gait::trajectory::Fourier;

/// The fixed parts of the model, built once from the configuration.
#[derive(Debug, Clone)]
pub struct GaitModel {
    /// The configuration it was built from.
    pub cfg: GaitConfig,
    /// Kernel set.
    pub kernels: Kernels,
    /// Leg parameters.
    pub leg: Leg,
    /// Desired trajectories [hip, knee], in φ_d = 2π t/T_d.
    pub desired: [Fourier; 2],
    /// Initial references [hip, knee].
    pub initial: [Fourier; 2],
    /// Robot stiffness, damping per joint.
    pub(super) k_r: [f64; 2],
    pub(super) b_r: [f64; 2],
    /// Human stiffness, damping per joint.
    pub(super) k_h: [f64; 2],
    pub(super) b_h: [f64; 2],
    /// The constrained fit's limits per joint.
    pub limits: [JointLimits; 2],
    steady_map: OnceLock<Arc<SteadyStateMap>>,
    pub(super) spasm: Option<Spasm>,
}

impl GaitModel {
    /// Build the model. Fails only on a desired-trajectory CSV that cannot be read.
    pub fn new(cfg: &GaitConfig) -> anyhow::Result<Self> {
        let desired = crate::gait::desired_trajectories(&cfg.desired)?;
        let offsets = [cfg.initial.offset_deg.hip, cfg.initial.offset_deg.knee];
        let initial = [
            desired[0].initial_reference(&cfg.initial, offsets[0]),
            desired[1].initial_reference(&cfg.initial, offsets[1]),
        ];
        let spasm = cfg
            .spasm
            .enabled
            .then(|| Spasm::new(&cfg.spasm, &desired[1], cfg.desired_period));
        Ok(GaitModel {
            kernels: Kernels::new(&cfg.oscillator),
            leg: Leg::new(&cfg.leg),
            desired,
            initial,
            k_r: [cfg.robot.hip.stiffness, cfg.robot.knee.stiffness],
            b_r: [cfg.robot.hip.damping, cfg.robot.knee.damping],
            k_h: [cfg.human.hip.stiffness, cfg.human.knee.stiffness],
            b_h: [cfg.human.hip.damping, cfg.human.knee.damping],
            limits: [cfg.constraints.limits.hip, cfg.constraints.limits.knee],
            steady_map: OnceLock::new(),
            spasm,
            cfg: cfg.clone(),
        })
    }

    /// Fit joint `j`'s weights to phase samples of a trajectory (y, y′, y″) at `phases` by the
    /// configured method. The constrained fit imposes the joint's limits at Ω = `omega`, and its trust
    /// region around `w_prev` when given.
    #[allow(clippy::too_many_arguments)]
    pub fn fit(
        &self,
        j: usize,
        phases: &Phases,
        y: &[f64],
        yp: &[f64],
        ypp: &[f64],
        omega: f64,
        w_prev: Option<&[f64]>,
    ) -> Result<Vec<f64>, FitError> {
        let phi = phases.phi();
        let f: Vec<f64> = (0..phi.len())
            .map(|t| target_forcing(&self.cfg.oscillator, y[t], yp[t], ypp[t]))
            .collect();
        match self.cfg.fit.method {
            FitMethod::Eq8 => fit_eq8(&self.kernels, phases, &f),
            FitMethod::LeastSquares => fit_least_squares(&self.kernels, phi, &f),
            FitMethod::Constrained => ConstrainedFit {
                kernels: &self.kernels,
                map: self.steady_state_map(),
                limits: &self.limits[j],
                omega,
                w_prev,
                smoothness: self.cfg.constraints.smoothness,
            }
            .solve(phi, &f),
        }
    }

    /// The linear map from weights to the periodic steady state on the constraint grid.
    pub fn steady_state_map(&self) -> &SteadyStateMap {
        self.steady_map.get_or_init(|| {
            SteadyStateMap::shared(
                &self.kernels,
                &self.cfg.oscillator,
                self.cfg.constraints.grid,
            )
        })
    }

    /// Weights of joint `j`'s Fourier trajectory, evaluated analytically on the dense phase grid.
    pub fn fit_fourier(&self, j: usize, traj: &Fourier, omega: f64) -> Result<Vec<f64>, FitError> {
        let m = self.cfg.fit.initial_grid;
        let phi: Vec<f64> = (0..m).map(|i| i as f64 * TAU / m as f64).collect();
        let e: Vec<[f64; 3]> = phi.iter().map(|&p| traj.eval(p)).collect();
        let col = |k: usize| e.iter().map(|v| v[k]).collect::<Vec<_>>();
        self.fit(
            j,
            &Phases::new(&phi),
            &col(0),
            &col(1),
            &col(2),
            omega,
            None,
        )
    }
}
