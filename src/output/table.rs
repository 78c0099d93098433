//! A column table, written to Parquet and CSV through polars.

use std::path::Path;

use anyhow::Context;
use polars::prelude as pl;

/// One column of values.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// 64-bit floats.
    F64(Vec<f64>),
    /// 64-bit floats with missing values.
    OptF64(Vec<Option<f64>>),
    /// 64-bit integers.
    I64(Vec<i64>),
    /// Text.
    Str(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::OptF64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }
}

/// Named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// (name, values), in output order.
    pub columns: Vec<(String, Column)>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a column.
    pub fn with(mut self, name: &str, column: Column) -> Self {
        self.columns.push((name.to_string(), column));
        self
    }

    /// Append a float column.
    pub fn f64(self, name: &str, values: Vec<f64>) -> Self {
        self.with(name, Column::F64(values))
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    fn frame(&self) -> anyhow::Result<pl::DataFrame> {
        let height = self.height();
        let cols = self
            .columns
            .iter()
            .map(|(name, c)| {
                anyhow::ensure!(
                    c.len() == height,
                    "column {name} has {} rows, not {height}",
                    c.len()
                );
                let name = pl::PlSmallStr::from(name.as_str());
                // A figure that could not be computed (NaN, infinity) is written as null.
                let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
                let nulls = |v: Vec<Option<f64>>| -> Vec<Option<f64>> {
                    v.into_iter().map(|x| x.filter(|x| x.is_finite())).collect()
                };
                Ok(match c {
                    Column::F64(v) if finite(v) => pl::Column::new(name, v),
                    Column::F64(v) => {
                        pl::Column::new(name, nulls(v.iter().copied().map(Some).collect()))
                    }
                    Column::OptF64(v) => pl::Column::new(name, nulls(v.clone())),
                    Column::I64(v) => pl::Column::new(name, v),
                    Column::Str(v) => pl::Column::new(name, v),
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(pl::DataFrame::new(height, cols)?)
    }

    /// Write as Parquet atomically ([`super::write_atomic`]), creating parent folders.
    pub fn write_parquet(&self, path: &Path) -> anyhow::Result<()> {
        let mut df = self.frame()?;
        super::write_atomic(path, |file| {
            pl::ParquetWriter::new(file)
                .finish(&mut df)
                .with_context(|| format!("writing {}", path.display()))?;
            Ok(())
        })
    }

    /// Write as CSV with a header row atomically, creating parent folders.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        use pl::SerWriter;
        let mut df = self.frame()?;
        super::write_atomic(path, |file| {
            pl::CsvWriter::new(file)
                .finish(&mut df)
                .with_context(|| format!("writing {}", path.display()))?;
            Ok(())
        })
    }
}
