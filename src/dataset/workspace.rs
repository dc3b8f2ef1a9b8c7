//! The paper's workspace figures from a dataset.
//!
//! All measured on the ground plane from the base's projection (the origin):
//! - d: half the side of the smallest origin-centred square holding every landing,
//!   max(|x|, |y|) over the landings (the paper's characteristic dimension, 1.256 m);
//! - the farthest landing: that square's diagonal 2 sqrt(2) d (the paper's 3.55 m, "the
//!   square diagonal");
//! - the arm's own reach: the same diagonal for the tip at the end of each throw (1.37 m);
//! - the growth: the farthest landing over the reach, in percent (the paper's ~260 %).

use super::{Dataset, RowParts};
use crate::{Error, Result};
use serde::Serialize;

/// Workspace statistics of a dataset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorkspaceStats {
    pub d_m: f64,
    pub farthest_landing_m: f64,
    pub reach_m: f64,
    pub growth_percent: f64,
    /// The largest distance of a landing from the base's projection.
    pub farthest_landing_from_base_m: f64,
    /// The largest distance of the arm's tip from the base's projection.
    pub reach_from_base_m: f64,
    pub rows: usize,
}

/// Computes the statistics; refuses an empty dataset.
pub fn workspace_stats(data: &Dataset) -> Result<WorkspaceStats> {
    if data.rows.is_empty() {
        return Err(Error::new(format!("{}: has no rows", data.path.display())));
    }
    let half_side = |points: &mut dyn Iterator<Item = [f64; 3]>| {
        points.fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()))
    };
    let farthest = |points: &mut dyn Iterator<Item = [f64; 3]>| {
        points.fold(0.0f64, |m, p| m.max(p[0].hypot(p[1])))
    };
    let d_m = half_side(&mut data.rows.iter().map(|r| r.landing()));
    let reach_half_side = half_side(&mut data.rows.iter().map(|r| r.tip_end()));
    let diagonal = 2.0 * std::f64::consts::SQRT_2;
    let farthest_landing_m = diagonal * d_m;
    let reach_m = diagonal * reach_half_side;
    Ok(WorkspaceStats {
        d_m,
        farthest_landing_m,
        reach_m,
        growth_percent: 100.0 * farthest_landing_m / reach_m,
        farthest_landing_from_base_m: farthest(&mut data.rows.iter().map(|r| r.landing())),
        reach_from_base_m: farthest(&mut data.rows.iter().map(|r| r.tip_end())),
        rows: data.rows.len(),
    })
}
