//! Landing errors of a model on a set of rows, in millimetres.

use super::inference::Predictor;
use super::mlp::Model;
use super::{INPUTS, OUTPUTS};

/// Mean and largest Euclidean distance between predicted and true landing points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingErrors {
    /// Rows evaluated.
    pub rows: usize,
    /// Mean distance, mm (0 for no rows).
    pub mean_mm: f64,
    /// Largest distance, mm (0 for no rows).
    pub max_mm: f64,
}

/// Errors of `model` on `rows` of (`inputs`, `targets`) (targets in metres).
pub fn landing_errors(
    model: &Model,
    inputs: &[[f64; INPUTS]],
    targets: &[[f64; OUTPUTS]],
    rows: &[usize],
) -> LandingErrors {
    let predictor = Predictor::new(model);
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for &r in rows {
        let p = predictor.predict(&inputs[r]);
        let d2: f64 = p
            .iter()
            .zip(&targets[r])
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        let mm = d2.sqrt() * 1000.0;
        sum += mm;
        max = max.max(mm);
    }
    LandingErrors {
        rows: rows.len(),
        mean_mm: if rows.is_empty() {
            0.0
        } else {
            sum / rows.len() as f64
        },
        max_mm: max,
    }
}
