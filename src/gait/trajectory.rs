//! Joint trajectories as Fourier series in the phase φ (`docs/model.md` §1.6): the desired gait y_d,
//! the initial reference "of a different waveform", and series fitted to normative data.

use std::path::Path;

use super::config::{FourierDeg, InitialConfig, InitialWaveform};

/// y(φ) = a0 + Σ_{k=1..n} (a_k cos kφ + b_k sin kφ), in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Fourier {
    /// Mean, rad.
    pub a0: f64,
    /// Cosine coefficients, rad.
    pub a: Vec<f64>,
    /// Sine coefficients, rad.
    pub b: Vec<f64>,
}

impl Fourier {
    /// From coefficients in degrees.
    pub fn from_degrees(f: &FourierDeg) -> Self {
        let r = f64::to_radians;
        Fourier {
            a0: r(f.a0),
            a: f.a.iter().map(|&v| r(v)).collect(),
            b: f.b.iter().map(|&v| r(v)).collect(),
        }
    }

    /// (y, dy/dφ, d²y/dφ²) at φ. cos kφ, sin kφ by the angle-addition recurrence.
    #[inline]
    pub fn eval(&self, phi: f64) -> [f64; 3] {
        let (s1, c1) = phi.sin_cos();
        let (mut s, mut c) = (s1, c1);
        let (mut y, mut d1, mut d2) = (self.a0, 0.0, 0.0);
        for (k, (&a, &b)) in self.a.iter().zip(&self.b).enumerate() {
            let kf = (k + 1) as f64;
            y += a * c + b * s;
            d1 += kf * (b * c - a * s);
            d2 -= kf * kf * (a * c + b * s);
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
        [y, d1, d2]
    }

    /// The initial reference of `docs/model.md` §1.6: harmonics 1…n of `self` scaled, a0 offset.
    pub fn initial_reference(&self, init: &InitialConfig, offset_deg: f64) -> Fourier {
        match init.waveform {
            InitialWaveform::Desired => self.clone(),
            InitialWaveform::Different => {
                let n = init.harmonics.min(self.a.len());
                Fourier {
                    a0: self.a0 + offset_deg.to_radians(),
                    a: self.a[..n].iter().map(|v| v * init.scale).collect(),
                    b: self.b[..n].iter().map(|v| v * init.scale).collect(),
                }
            }
        }
    }

    /// Least-squares Fourier series of order `order` through samples (φ_j, y_j), φ in [0, 2π).
    /// With equally spaced samples over one period this is the discrete Fourier projection.
    pub fn fit(phi: &[f64], y: &[f64], order: usize) -> Fourier {
        let m = 2 * order + 1;
        let mut ata = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut aty = nalgebra::DVector::<f64>::zeros(m);
        let mut row = vec![0.0; m];
        for (&p, &v) in phi.iter().zip(y) {
            row[0] = 1.0;
            for k in 1..=order {
                let (s, c) = (k as f64 * p).sin_cos();
                row[2 * k - 1] = c;
                row[2 * k] = s;
            }
            for i in 0..m {
                aty[i] += row[i] * v;
                for j in 0..m {
                    ata[(i, j)] += row[i] * row[j];
                }
            }
        }
        let x = ata
            .cholesky()
            .map(|c| c.solve(&aty))
            .unwrap_or_else(|| nalgebra::DVector::zeros(m));
        Fourier {
            a0: x[0],
            a: (1..=order).map(|k| x[2 * k - 1]).collect(),
            b: (1..=order).map(|k| x[2 * k]).collect(),
        }
    }
}

/// One column pair (mean, SD) of the normative CSV, in degrees, at gait-cycle percentages.
#[derive(Debug, Clone, PartialEq)]
pub struct NormativeJoint {
    /// Gait cycle, % (0 = ipsilateral foot strike).
    pub pct: Vec<f64>,
    /// Mean flexion, degrees.
    pub mean_deg: Vec<f64>,
    /// Standard deviation, degrees.
    pub sd_deg: Vec<f64>,
}

/// Hip and knee rows of a normative gait CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Normative {
    /// Hip flexion.
    pub hip: NormativeJoint,
    /// Knee flexion.
    pub knee: NormativeJoint,
}

impl Normative {
    /// Read a CSV of the form of `data/gait_normative.csv`: `#` comment lines, a header with
    /// `gait_cycle_pct,hip_flexion_mean_deg,hip_flexion_sd_deg,knee_flexion_mean_deg,
    /// knee_flexion_sd_deg` (any order), then rows.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// Parse the CSV text.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| anyhow::anyhow!("no header row"))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let col = |n: &str| {
            names
                .iter()
                .position(|h| *h == n)
                .ok_or_else(|| anyhow::anyhow!("header lacks column `{n}`"))
        };
        let idx = [
            col("gait_cycle_pct")?,
            col("hip_flexion_mean_deg")?,
            col("hip_flexion_sd_deg")?,
            col("knee_flexion_mean_deg")?,
            col("knee_flexion_sd_deg")?,
        ];
        let mut cols: [Vec<f64>; 5] = Default::default();
        for (lineno, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            for (c, &i) in cols.iter_mut().zip(&idx) {
                let f = fields
                    .get(i)
                    .ok_or_else(|| anyhow::anyhow!("line {}: too few fields", lineno + 1))?;
                let v: f64 = f
                    .parse()
                    .map_err(|_| anyhow::anyhow!("line {}: `{f}` is not a number", lineno + 1))?;
                c.push(v);
            }
            check_row(&cols, &names, &idx)
                .map_err(|m| anyhow::anyhow!("line {}: {m}", lineno + 1))?;
        }
        anyhow::ensure!(cols[0].len() >= 8, "fewer than 8 data rows");
        let [pct, hm, hs, km, ks] = cols;
        Ok(Normative {
            hip: NormativeJoint {
                pct: pct.clone(),
                mean_deg: hm,
                sd_deg: hs,
            },
            knee: NormativeJoint {
                pct,
                mean_deg: km,
                sd_deg: ks,
            },
        })
    }
}

/// The allowed range of each column of a normative CSV row: a finite gait-cycle percentage in
/// [0, 100], increasing row by row; mean flexion angles in [-180, 180] degrees; standard
/// deviations in [0, 90] degrees.
const ROW_RANGES: [(f64, f64); 5] = [
    (0.0, 100.0),
    (-180.0, 180.0),
    (0.0, 90.0),
    (-180.0, 180.0),
    (0.0, 90.0),
];

/// Check the last row read into `cols` (columns in [`ROW_RANGES`] order; `names` the header's
/// fields, `idx` where each column is): every value finite and in its range, the percentage
/// above the previous row's.
fn check_row(cols: &[Vec<f64>; 5], names: &[&str], idx: &[usize; 5]) -> Result<(), String> {
    for ((c, &i), (lo, hi)) in cols.iter().zip(idx).zip(ROW_RANGES) {
        let v = c[c.len() - 1];
        if !(lo..=hi).contains(&v) {
            return Err(format!(
                "{} = {v}; allowed: a finite number in [{lo}, {hi}]",
                names[i]
            ));
        }
    }
    let pct = &cols[0];
    if let [.., a, b] = pct.as_slice() {
        if b <= a {
            return Err(format!(
                "gait_cycle_pct = {b} after {a}; allowed: increasing percentages"
            ));
        }
    }
    Ok(())
}

impl NormativeJoint {
    /// Fourier series (radians) of order `order` through `mean + k·SD` over one cycle. Samples at
    /// 100 % duplicate 0 % and are dropped.
    pub fn fit(&self, order: usize, sd_multiple: &dyn Fn(f64) -> f64) -> Fourier {
        let (mut phi, mut y) = (Vec::new(), Vec::new());
        for ((&p, &m), &s) in self.pct.iter().zip(&self.mean_deg).zip(&self.sd_deg) {
            if p >= 100.0 {
                continue;
            }
            let ph = p / 100.0 * std::f64::consts::TAU;
            phi.push(ph);
            y.push((m + sd_multiple(ph) * s).to_radians());
        }
        Fourier::fit(&phi, &y, order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let f = Fourier {
            a0: 0.3,
            a: vec![0.2, -0.05, 0.01],
            b: vec![-0.1, 0.03, 0.02],
        };
        let h = 1e-5;
        for &p in &[0.0, 1.0, 2.5, 5.9] {
            let [_, d1, d2] = f.eval(p);
            let fd1 = (f.eval(p + h)[0] - f.eval(p - h)[0]) / (2.0 * h);
            let fd2 = (f.eval(p + h)[1] - f.eval(p - h)[1]) / (2.0 * h);
            assert!((d1 - fd1).abs() < 1e-8);
            assert!((d2 - fd2).abs() < 1e-8);
        }
    }

    #[test]
    fn fit_recovers_a_series() {
        let f = Fourier {
            a0: 0.3,
            a: vec![0.2, -0.05],
            b: vec![-0.1, 0.03],
        };
        let phi: Vec<f64> = (0..100)
            .map(|i| i as f64 * std::f64::consts::TAU / 100.0)
            .collect();
        let y: Vec<f64> = phi.iter().map(|&p| f.eval(p)[0]).collect();
        let g = Fourier::fit(&phi, &y, 2);
        assert!((g.a0 - f.a0).abs() < 1e-12);
        for k in 0..2 {
            assert!((g.a[k] - f.a[k]).abs() < 1e-12 && (g.b[k] - f.b[k]).abs() < 1e-12);
        }
    }
}
