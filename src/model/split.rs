//! The deterministic train/test split over row indices, and its JSON file for other tools.

use crate::error::{Error, Result};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format string of split files.
pub const SPLIT_FORMAT: &str = "elastoss-split/1";

/// Which rows of a dataset are for training and which are held out for testing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// Always [`SPLIT_FORMAT`].
    pub format: String,
    /// Rows in the dataset.
    pub rows: usize,
    /// The seed the rows were shuffled with.
    pub seed: u64,
    /// The share of rows held out.
    pub test_fraction: f64,
    /// Training rows, ascending.
    pub train: Vec<usize>,
    /// Test rows, ascending.
    pub test: Vec<usize>,
}

/// Splits rows `0..n`: shuffles them with `StdRng::seed_from_u64(seed)`, the first
/// `round(n * test_fraction)` become the test rows; both lists are returned ascending.
/// The paper's split is `test_fraction = 0.1`.
pub fn split_rows(n: usize, test_fraction: f64, seed: u64) -> Result<(Vec<usize>, Vec<usize>)> {
    if !(0.0..1.0).contains(&test_fraction) {
        return Err(Error::new(format!(
            "test_fraction: must be in [0, 1), got {test_fraction}"
        )));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut StdRng::seed_from_u64(seed));
    let n_test = (n as f64 * test_fraction).round() as usize;
    let (test, train) = order.split_at(n_test);
    let (mut train, mut test) = (train.to_vec(), test.to_vec());
    train.sort_unstable();
    test.sort_unstable();
    Ok((train, test))
}

impl Split {
    /// The split of `n` rows by [`split_rows`].
    pub fn new(n: usize, test_fraction: f64, seed: u64) -> Result<Split> {
        let (train, test) = split_rows(n, test_fraction, seed)?;
        Ok(Split {
            format: SPLIT_FORMAT.to_string(),
            rows: n,
            seed,
            test_fraction,
            train,
            test,
        })
    }

    /// Writes the split as JSON (via a temporary file, then renamed), for e.g.
    /// `scripts/compare_sklearn.py --split`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string(self)
            .map_err(|e| Error::new(format!("cannot encode split: {e}")))?;
        crate::files::write_atomically(path, text.as_bytes())
    }

    /// Reads a split file, checking that every row is used exactly once.
    pub fn load(path: &Path) -> Result<Split> {
        let split: Split =
            crate::files::read_tagged_json(path, "split file", SPLIT_FORMAT, |s: &Split| {
                &s.format
            })?;
        if split.train.len() + split.test.len() != split.rows {
            return Err(Error::new(format!(
                "{}: {} train and {} test rows do not add up to rows = {}",
                path.display(),
                split.train.len(),
                split.test.len(),
                split.rows
            )));
        }
        let mut seen = vec![false; split.rows];
        for &r in split.train.iter().chain(&split.test) {
            if r >= split.rows || std::mem::replace(&mut seen[r], true) {
                return Err(Error::new(format!(
                    "{}: row {r} is out of range or listed twice",
                    path.display()
                )));
            }
        }
        if let Some(r) = seen.iter().position(|s| !s) {
            return Err(Error::new(format!(
                "{}: row {r} is in neither train nor test",
                path.display()
            )));
        }
        Ok(split)
    }
}
