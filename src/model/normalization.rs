//! Per-column affine normalisation: a normalised value is `(raw - shift) / scale`.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// How `shift` and `scale` are chosen from the data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NormalizationKind {
    /// Mean and (population) standard deviation.
    Zscore,
    /// Minimum and range (maximum - minimum), mapping the data onto [0, 1].
    Rescaling,
}

impl NormalizationKind {
    /// Both kinds, in the order of the paper's Table 1.
    pub const ALL: [NormalizationKind; 2] =
        [NormalizationKind::Zscore, NormalizationKind::Rescaling];

    /// The name used in model files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            NormalizationKind::Zscore => "zscore",
            NormalizationKind::Rescaling => "rescaling",
        }
    }
}

impl fmt::Display for NormalizationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for NormalizationKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        NormalizationKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                Error::new(format!(
                    "unknown normalization \"{s}\" (expected zscore or rescaling)"
                ))
            })
    }
}

/// Shift and scale of each column (in files: `kind`, `shift`, `scale`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// How the numbers were chosen (informational once fitted).
    pub kind: NormalizationKind,
    /// Subtracted first (mean or minimum).
    pub shift: Vec<f64>,
    /// Divided by second (standard deviation or range); never zero.
    pub scale: Vec<f64>,
}

impl Normalization {
    /// Fits `kind` to the columns of `rows` (which must not be empty).
    ///
    /// A constant column (e.g. `landing_z`, always the ground height) gets its value as the
    /// shift and scale 1, so it normalises to exactly 0 instead of NaN; "constant" means a range
    /// (max - min) below 1e-12 of the column's magnitude. The range decides, not the standard
    /// deviation: the mean of 55490 copies of -1.7 is off by 1.7e-12, which a deviation test
    /// took for spread, and the column then normalised to -1 on every row.
    pub fn fit<const N: usize>(kind: NormalizationKind, rows: &[[f64; N]]) -> Normalization {
        assert!(
            !rows.is_empty(),
            "Normalization::fit needs at least one row"
        );
        let mut shift = vec![0.0; N];
        let mut scale = vec![0.0; N];
        for c in 0..N {
            let column = rows.iter().map(|r| r[c]);
            let (lo, hi) = column
                .clone()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            // A NaN range also counts as constant.
            let spread = hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(1.0);
            if !spread {
                shift[c] = rows[0][c];
                scale[c] = 1.0;
                continue;
            }
            let (s, k) = match kind {
                NormalizationKind::Zscore => {
                    let n = rows.len() as f64;
                    let mean = column.clone().sum::<f64>() / n;
                    let var = column.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
                    (mean, var.sqrt())
                }
                NormalizationKind::Rescaling => (lo, hi - lo),
            };
            shift[c] = s;
            scale[c] = if k > 0.0 { k } else { 1.0 };
        }
        Normalization { kind, shift, scale }
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.shift.len()
    }

    /// True when there are no columns.
    pub fn is_empty(&self) -> bool {
        self.shift.is_empty()
    }

    /// `(raw - shift) / scale` of column `c`.
    #[inline]
    pub fn normalize(&self, c: usize, raw: f64) -> f64 {
        (raw - self.shift[c]) / self.scale[c]
    }

    /// The inverse: `value * scale + shift` of column `c`.
    #[inline]
    pub fn denormalize(&self, c: usize, value: f64) -> f64 {
        value * self.scale[c] + self.shift[c]
    }

    /// Normalises a whole row.
    pub fn normalize_row<const N: usize>(&self, raw: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|c| self.normalize(c, raw[c]))
    }

    /// De-normalises a whole row.
    pub fn denormalize_row<const N: usize>(&self, value: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|c| self.denormalize(c, value[c]))
    }
}
