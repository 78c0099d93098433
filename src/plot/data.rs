//! Reading the tables a run or study left on disk (Parquet through polars, JSON through serde), so
//! that figures are drawn from files, never from a simulation in memory.

use std::path::Path;

use anyhow::Context;
use polars::prelude::{self as pl, SerReader};

/// A table read from a Parquet file.
pub struct Frame {
    df: pl::DataFrame,
    path: String,
}

impl Frame {
    /// Read `path`.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let file =
            std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let df = pl::ParquetReader::new(file)
            .finish()
            .with_context(|| format!("reading {}", path.display()))?;
        Ok(Frame {
            df,
            path: path.display().to_string(),
        })
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.df.height()
    }

    /// Column names in file order.
    pub fn names(&self) -> Vec<String> {
        self.df
            .get_column_names()
            .into_iter()
            .map(|n| n.to_string())
            .collect()
    }

    /// Does the table have column `name`?
    pub fn has(&self, name: &str) -> bool {
        self.df.column(name).is_ok()
    }

    /// Is column `name` of a floating-point type?
    pub fn is_float(&self, name: &str) -> bool {
        self.df.column(name).is_ok_and(|c| c.dtype().is_float())
    }

    /// Is column `name` of a numeric (integer or float) type?
    pub fn is_numeric(&self, name: &str) -> bool {
        self.df
            .column(name)
            .is_ok_and(|c| c.dtype().is_primitive_numeric())
    }

    /// Column `name` as floats (integers and booleans converted, missing values as NaN).
    pub fn f64(&self, name: &str) -> anyhow::Result<Vec<f64>> {
        let col = self
            .df
            .column(name)
            .with_context(|| format!("{} has no column `{name}`", self.path))?;
        let col = col
            .cast(&pl::DataType::Float64)
            .with_context(|| format!("column `{name}` of {} is not numeric", self.path))?;
        Ok(col.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    }

    /// Column `name` as text (other types formatted, missing values as "").
    pub fn str(&self, name: &str) -> anyhow::Result<Vec<String>> {
        let col = self
            .df
            .column(name)
            .with_context(|| format!("{} has no column `{name}`", self.path))?;
        let col = col.cast(&pl::DataType::String)?;
        Ok(col
            .str()?
            .iter()
            .map(|v| v.unwrap_or_default().to_string())
            .collect())
    }
}

/// Read a JSON file.
pub fn read_json(path: &Path) -> anyhow::Result<serde_json::Value> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Pair two columns into points, dropping pairs with a non-finite value.
pub fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect()
}

/// Reduce a densely sampled curve to at most `2 * buckets` points, keeping each bucket's minimum and
/// maximum in order, so that peaks survive and the figure files stay small.
pub fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets || buckets == 0 {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if out.last() != points.last() {
        out.push(*points.last().expect("non-empty"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::decimate;

    #[test]
    fn decimation_keeps_extremes_and_order() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, (i as f64 * 0.01).sin()))
            .collect();
        let d = decimate(&pts, 500);
        assert!(d.len() <= 1001);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!((max - 1.0).abs() < 1e-6);
    }
}
