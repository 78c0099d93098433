//! The constrained weight fit of `docs/model.md` §1.2, a quadratic program solved by clarabel:
//!
//! ```text
//! minimise   ‖A w − f_target‖² + λ‖D w‖²                 (D: periodic second difference)
//! subject to y_min ≤ y(φ_k) ≤ y_max,  |Ω y′(φ_k)| ≤ v_max,  k = 1…K     (range of motion, speed)
//!            |w_i − w_prev,i| ≤ δ                                       (per-cycle trust region)
//! ```
//!
//! y(φ) is the periodic steady state of y″ + αy′ + αβy = αβg + f(φ; w), linear in w
//! ([`SteadyStateMap`], built once per (N, h, α, β, g, r, K) and shared). The guards against
//! over-correction that \[G\]'s conclusion names as a clinical risk.
//!
//! The QP is solved by constraint generation: the unconstrained optimum (a Cholesky solve) is
//! returned when it meets every limit; otherwise the violated rows and their neighbours form a
//! working set, the QP is solved with clarabel on that set, and rows the solution violates are
//! added until none is. The result is the optimum of the full QP, at a fraction of its size.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::sync::{Arc, Mutex, OnceLock};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};

use super::config::{JointLimits, OscillatorConfig};
use super::fitting::{normal_equations, FitError};
use super::oscillator::Kernels;

/// y(φ_k) = g + Σ_i Y[k, i] w_i and y′(φ_k) = Σ_i Y′[k, i] w_i on φ_k = 2π k/K.
#[derive(Debug, Clone)]
pub struct SteadyStateMap {
    /// φ_k.
    pub phi: Vec<f64>,
    /// K × N.
    pub y: DMatrix<f64>,
    /// K × N, dy/dφ.
    pub yp: DMatrix<f64>,
    /// The attractor g.
    pub goal: f64,
}

type MapKey = (usize, u64, u64, u64, u64, u64, usize);

impl SteadyStateMap {
    /// The map for these kernels and oscillator constants on K phase points, cached per process.
    pub fn shared(kernels: &Kernels, osc: &OscillatorConfig, k: usize) -> Arc<SteadyStateMap> {
        static CACHE: OnceLock<Mutex<HashMap<MapKey, Arc<SteadyStateMap>>>> = OnceLock::new();
        let key = (
            kernels.n,
            kernels.width.to_bits(),
            kernels.amplitude.to_bits(),
            osc.alpha.to_bits(),
            osc.beta.to_bits(),
            osc.goal.to_bits(),
            k,
        );
        let cache = CACHE.get_or_init(Default::default);
        if let Some(m) = cache.lock().expect("cache lock").get(&key) {
            return m.clone();
        }
        let m = Arc::new(Self::new(kernels, osc, k));
        cache.lock().expect("cache lock").insert(key, m.clone());
        m
    }

    /// Build the map. Every basis function a_i(φ) = r ψ_i/Σψ is a_0(φ − c_i) (Σψ has period
    /// 2π/N), so one kernel's periodic response, from its Fourier series, gives all N columns.
    pub fn new(kernels: &Kernels, osc: &OscillatorConfig, k: usize) -> Self {
        let n = kernels.n;
        // Fourier coefficients c_m of a_0 from M samples.
        let samples = 8192.max(8 * n);
        let a0: Vec<f64> = (0..samples)
            .map(|j| {
                let phi = j as f64 * TAU / samples as f64;
                let den: f64 = (0..n).map(|i| kernels.psi(phi - kernels.centre(i))).sum();
                kernels.amplitude * kernels.psi(phi) / den
            })
            .collect();
        let harmonics = samples / 2 - 1;
        let mut coeffs: Vec<(f64, f64)> = Vec::new(); // response Y_m = c_m / (αβ − m² + iαm)
        let (ab, al) = (osc.alpha * osc.beta, osc.alpha);
        for m in 0..=harmonics {
            // c_m = (1/M) Σ a0_j e^{−i m φ_j}; a_0 is even, so c_m is real
            let (mut re, mut im) = (0.0, 0.0);
            let step = TAU * m as f64 / samples as f64;
            let (s1, c1) = step.sin_cos();
            let (mut s, mut c) = (0.0f64, 1.0f64);
            for &v in &a0 {
                re += v * c;
                im -= v * s;
                let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
                s = sn;
                c = cn;
            }
            re /= samples as f64;
            im /= samples as f64;
            let mf = m as f64;
            let (dr, di) = (ab - mf * mf, al * mf);
            let d2 = dr * dr + di * di;
            let y = ((re * dr + im * di) / d2, (im * dr - re * di) / d2);
            if m > 8 && (y.0.abs() + y.1.abs()) * mf < 1e-16 * (coeffs[0].0.abs() + 1e-300) {
                break;
            }
            coeffs.push(y);
        }
        // y_0(θ) = Y_0 + 2 Re Σ Y_m e^{imθ},  y_0′(θ) = 2 Re Σ i m Y_m e^{imθ}
        let eval = |theta: f64| {
            let (s1, c1) = theta.sin_cos();
            let (mut s, mut c) = (s1, c1);
            let (mut y, mut yp) = (coeffs[0].0, 0.0);
            for (m, &(yr, yi)) in coeffs.iter().enumerate().skip(1) {
                let mf = m as f64;
                y += 2.0 * (yr * c - yi * s);
                yp += 2.0 * mf * (-yr * s - yi * c);
                let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
                s = sn;
                c = cn;
            }
            (y, yp)
        };
        let phi: Vec<f64> = (0..k).map(|j| j as f64 * TAU / k as f64).collect();
        let mut y = DMatrix::zeros(k, n);
        let mut yp = DMatrix::zeros(k, n);
        for (r, &p) in phi.iter().enumerate() {
            for i in 0..n {
                let (a, b) = eval(p - kernels.centre(i));
                y[(r, i)] = a;
                yp[(r, i)] = b;
            }
        }
        SteadyStateMap {
            phi,
            y,
            yp,
            goal: osc.goal,
        }
    }

    /// (y(φ_k), y′(φ_k)) of weights w.
    pub fn steady_state(&self, w: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let w = DVector::from_column_slice(w);
        let y = &self.y * &w;
        let yp = &self.yp * &w;
        (
            y.iter().map(|v| v + self.goal).collect(),
            yp.iter().copied().collect(),
        )
    }
}

/// One inequality row a·w ≤ b.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Row {
    YMax(usize),
    YMin(usize),
    VMax(usize),
    VMin(usize),
    /// w_i ≤ w_prev,i + δ
    WMax(usize),
    /// −w_i ≤ δ − w_prev,i
    WMin(usize),
}

/// One constrained fit: the limits of a joint, the Ω at which its speed limit applies, the
/// previous weights (for the trust region) and the smoothness weight λ.
#[derive(Debug, Clone, Copy)]
pub struct ConstrainedFit<'a> {
    /// The kernel set.
    pub kernels: &'a Kernels,
    /// Weights → periodic steady state on the constraint grid.
    pub map: &'a SteadyStateMap,
    /// The joint's limits.
    pub limits: &'a JointLimits,
    /// Ω, rad/s: |Ω y′| ≤ v_max.
    pub omega: f64,
    /// The weights of the previous cycle; enables the trust region.
    pub w_prev: Option<&'a [f64]>,
    /// λ.
    pub smoothness: f64,
}

impl ConstrainedFit<'_> {
    /// The QP's quadratic form: H = AᵀA + λDᵀD and g = Aᵀf from the phase samples.
    fn normal(&self, phi: &[f64], f: &[f64]) -> Result<(DMatrix<f64>, DVector<f64>), FitError> {
        if phi.len() < 2 {
            return Err(FitError::TooFewSamples);
        }
        let (mut h, g) = normal_equations(self.kernels, phi, f);
        add_smoothness(&mut h, self.smoothness);
        Ok((h, g))
    }

    fn trust(&self) -> Option<(&[f64], f64)> {
        self.w_prev
            .filter(|_| self.limits.trust_region.is_finite())
            .map(|w| (w, self.limits.trust_region))
    }

    fn rows(&self) -> RowSet<'_> {
        RowSet {
            map: self.map,
            limits: self.limits,
            omega: self.omega,
            trust: self.trust(),
        }
    }

    /// Solve the fit of target-forcing samples f(φ).
    ///
    /// Each working-set QP is solved in its dual, min ½λᵀ(G P⁻¹ Gᵀ)λ + (b − G w₀)ᵀλ over
    /// λ ≥ 0, which has one variable per working row instead of one per weight; then
    /// w = w₀ − P⁻¹Gᵀλ.
    pub fn solve(&self, phi: &[f64], f: &[f64]) -> Result<Vec<f64>, FitError> {
        let (mut h, g) = self.normal(phi, f)?;
        let n = self.kernels.n;
        let map = self.map;
        // The unconstrained optimum.
        let scale = (0..n).map(|i| h[(i, i)]).fold(0.0, f64::max);
        for i in 0..n {
            h[(i, i)] += 1e-12 * scale;
        }
        let chol = h.cholesky().ok_or(FitError::Singular)?;
        let w0: Vec<f64> = chol.solve(&g).iter().copied().collect();
        let rows = self.rows();
        let mut working = rows.violated(&w0, 1e-9);
        if working.is_empty() {
            return Ok(w0);
        }
        // neighbours of violated grid rows join the working set
        let k = map.phi.len();
        let mut extra = Vec::new();
        for r in &working {
            for d in [-2i64, -1, 1, 2] {
                let shift = |j: usize| ((j as i64 + d).rem_euclid(k as i64)) as usize;
                extra.push(match *r {
                    Row::YMax(j) => Row::YMax(shift(j)),
                    Row::YMin(j) => Row::YMin(shift(j)),
                    Row::VMax(j) => Row::VMax(shift(j)),
                    Row::VMin(j) => Row::VMin(shift(j)),
                    other => other,
                });
            }
        }
        working.extend(extra);
        working.sort();
        working.dedup();
        for _round in 0..30 {
            let w = solve_dual(&chol, &w0, &rows, &working)?;
            let mut more = rows.violated(&w, 1e-7);
            more.retain(|r| !working.contains(r));
            if more.is_empty() {
                return Ok(w);
            }
            working.extend(more);
            working.sort();
            working.dedup();
        }
        Err(FitError::Solver(
            "constraint generation did not settle in 30 rounds".into(),
        ))
    }

    /// The same QP with every row of every limit, solved at once in the primal without
    /// constraint generation: the reference against which [`Self::solve`] is checked.
    pub fn solve_full(&self, phi: &[f64], f: &[f64]) -> Result<Vec<f64>, FitError> {
        let (h, g) = self.normal(phi, f)?;
        let limits = self.limits;
        let mut rows = Vec::new();
        for j in 0..self.map.phi.len() {
            if limits.y_max.is_finite() {
                rows.push(Row::YMax(j));
            }
            if limits.y_min.is_finite() {
                rows.push(Row::YMin(j));
            }
            if limits.v_max.is_finite() {
                rows.push(Row::VMax(j));
                rows.push(Row::VMin(j));
            }
        }
        if self.trust().is_some() {
            for i in 0..self.kernels.n {
                rows.push(Row::WMax(i));
                rows.push(Row::WMin(i));
            }
        }
        solve_qp(&h, &g, &self.rows(), &rows)
    }
}

/// Every limit of one fit as rows a·w ≤ b.
struct RowSet<'a> {
    map: &'a SteadyStateMap,
    limits: &'a JointLimits,
    omega: f64,
    trust: Option<(&'a [f64], f64)>,
}

impl RowSet<'_> {
    /// (a, b) of a row.
    fn row(&self, r: Row, n: usize) -> (DVector<f64>, f64) {
        let (m, l, om) = (self.map, self.limits, self.omega);
        let unit = |i: usize, s: f64| {
            let mut v = DVector::zeros(n);
            v[i] = s;
            v
        };
        match r {
            Row::YMax(k) => (m.y.row(k).transpose(), l.y_max - m.goal),
            Row::YMin(k) => (-m.y.row(k).transpose(), m.goal - l.y_min),
            Row::VMax(k) => (m.yp.row(k).transpose() * om, l.v_max),
            Row::VMin(k) => (m.yp.row(k).transpose() * -om, l.v_max),
            Row::WMax(i) => {
                let (wp, d) = self.trust.expect("trust rows only with a trust region");
                (unit(i, 1.0), wp[i] + d)
            }
            Row::WMin(i) => {
                let (wp, d) = self.trust.expect("trust rows only with a trust region");
                (unit(i, -1.0), d - wp[i])
            }
        }
    }

    /// Rows violated by more than `tol` at weights w.
    fn violated(&self, w: &[f64], tol: f64) -> Vec<Row> {
        let mut out = violated(self.map, self.limits, self.omega, w, tol);
        if let Some((wp, d)) = self.trust {
            for (i, (&a, &b)) in w.iter().zip(wp).enumerate() {
                if a > b + d + tol {
                    out.push(Row::WMax(i));
                }
                if a < b - d - tol {
                    out.push(Row::WMin(i));
                }
            }
        }
        out
    }
}

/// The working-set QP in its dual, solved by clarabel.
fn solve_dual(
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    w0: &[f64],
    rows: &RowSet,
    working: &[Row],
) -> Result<Vec<f64>, FitError> {
    let n = w0.len();
    let m = working.len();
    let mut gt = DMatrix::<f64>::zeros(n, m); // Gᵀ
    let mut c = Vec::with_capacity(m); // b − G w₀
    for (j, &r) in working.iter().enumerate() {
        let (a, b) = rows.row(r, n);
        let aw: f64 = a.iter().zip(w0).map(|(x, y)| x * y).sum();
        gt.set_column(j, &a);
        c.push(b - aw);
    }
    // P = 2H, so G P⁻¹ Gᵀ = ½ G H⁻¹ Gᵀ
    let z = chol.solve(&gt); // H⁻¹ Gᵀ, n × m
    let q_dual = (gt.transpose() * &z) * 0.5;
    let p = csc(&((&q_dual + q_dual.transpose()) * 0.5), true);
    // λ ≥ 0 as −λ + s = 0, s ≥ 0
    let a = CscMatrix::new(m, m, (0..=m).collect(), (0..m).collect(), vec![-1.0; m]);
    let b = vec![0.0; m];
    let lambda = clarabel_solve(&p, &c, &a, &b, m)?;
    let dw = &z * DVector::from_vec(lambda) * 0.5;
    Ok(w0.iter().zip(dw.iter()).map(|(a, b)| a - b).collect())
}

fn clarabel_solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    m_rows: usize,
) -> Result<Vec<f64>, FitError> {
    let settings = DefaultSettings::<f64> {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..Default::default()
    };
    let cones = [NonnegativeConeT(m_rows)];
    let mut solver = DefaultSolver::new(p, q, a, b, &cones, settings)
        .map_err(|e| FitError::Solver(format!("{e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
        // for the dual problem, an unbounded objective means the fit itself is infeasible
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            Err(FitError::Infeasible)
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(FitError::Infeasible)
        }
        s => Err(FitError::Solver(format!("clarabel: {s:?}"))),
    }
}

fn add_smoothness(h: &mut DMatrix<f64>, lambda: f64) {
    if lambda <= 0.0 {
        return;
    }
    let n = h.nrows();
    // DᵀD of the periodic second difference (w_{i−1} − 2w_i + w_{i+1})
    for r in 0..n {
        let idx = |d: i64| ((r as i64 + d).rem_euclid(n as i64)) as usize;
        let (a, b, c) = (idx(-1), r, idx(1));
        let row = [(a, 1.0), (b, -2.0), (c, 1.0)];
        for &(i, u) in &row {
            for &(j, v) in &row {
                h[(i, j)] += lambda * u * v;
            }
        }
    }
}

/// Rows violated by more than `tol` at weights w.
fn violated(map: &SteadyStateMap, l: &JointLimits, omega: f64, w: &[f64], tol: f64) -> Vec<Row> {
    let (y, yp) = map.steady_state(w);
    let mut out = Vec::new();
    for k in 0..y.len() {
        if y[k] > l.y_max + tol {
            out.push(Row::YMax(k));
        }
        if y[k] < l.y_min - tol {
            out.push(Row::YMin(k));
        }
        if omega * yp[k] > l.v_max + tol {
            out.push(Row::VMax(k));
        }
        if omega * yp[k] < -l.v_max - tol {
            out.push(Row::VMin(k));
        }
    }
    out
}

/// The primal QP over weights with the given rows, solved by clarabel.
fn solve_qp(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    rows: &RowSet,
    working: &[Row],
) -> Result<Vec<f64>, FitError> {
    let n = h.nrows();
    // ½ wᵀ P w + qᵀ w with P = 2H, q = −2g
    let p = csc(&(h * 2.0), true);
    let q: Vec<f64> = g.iter().map(|v| -2.0 * v).collect();
    let m_rows = working.len();
    let mut dense = DMatrix::<f64>::zeros(m_rows, n);
    let mut b = Vec::with_capacity(m_rows);
    for (r, &row) in working.iter().enumerate() {
        let (a, bound) = rows.row(row, n);
        dense.set_row(r, &a.transpose());
        b.push(bound);
    }
    clarabel_solve(&p, &q, &csc(&dense, false), &b, m_rows)
}

/// A dense matrix in clarabel's compressed-column form, zeros dropped; with `upper`, only its
/// upper triangle (clarabel's form of a symmetric P).
fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..m.ncols() {
        let rows = if upper { j + 1 } else { m.nrows() };
        for i in 0..rows {
            let v = m[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
}
