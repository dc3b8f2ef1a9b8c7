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
use serde::{Deserialize, Serialize};

/// The paper's workspace figures (for columns labelled as the paper's only): d, the farthest
/// landing (the square's diagonal), the arm's own reach, the growth in percent (about 260 %).
pub const PAPER_D_M: f64 = 1.256;
pub const PAPER_FARTHEST_LANDING_M: f64 = 3.55;
pub const PAPER_REACH_M: f64 = 1.37;
pub const PAPER_GROWTH_PERCENT: f64 = 260.0;

/// Workspace statistics of a dataset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// The paper's Figure 3c: landings and the arm's own reach on the ground plane, as PNG.
pub fn workspace_figure(
    data: &Dataset,
    stats: &WorkspaceStats,
    path: &std::path::Path,
) -> Result<()> {
    let landings: Vec<[f64; 2]> = data.rows.iter().map(|r| [r[12], r[13]]).collect();
    let reach: Vec<[f64; 2]> = data.rows.iter().map(|r| [r[21], r[22]]).collect();
    crate::plot::workspace_figure(path, &landings, &reach, stats.d_m)
}

/// The region of the ground the dataset's throws cover: the cells of a square grid that hold
/// at least one landing. Goals are drawn from it, and a goal outside it is unreachable.
/// Model files carry it (field `workspace`), so a model knows its own reach.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachableRegion {
    /// Half side d of the landing square.
    pub d_m: f64,
    pub cell_m: f64,
    /// Lower-left corner of the grid.
    pub corner: [f64; 2],
    /// Cells per row and per column.
    pub columns: usize,
    /// Indices (row * columns + column) of the covered cells, increasing.
    pub covered: Vec<usize>,
}

impl ReachableRegion {
    /// The region covered by `landings` (x, y), with cells of 4 d / sqrt(n): about four
    /// grid spacings, so that the region has no holes between neighbouring landings.
    pub fn new(landings: &[[f64; 2]]) -> Result<ReachableRegion> {
        if landings.is_empty() {
            return Err(Error::new("the dataset has no landings"));
        }
        let d_m = landings
            .iter()
            .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
        let cell_m = (4.0 * d_m / (landings.len() as f64).sqrt()).max(1e-3);
        let mut region = ReachableRegion {
            d_m,
            cell_m,
            corner: [-d_m - cell_m, -d_m - cell_m],
            columns: ((2.0 * d_m + 2.0 * cell_m) / cell_m).ceil() as usize + 1,
            covered: Vec::new(),
        };
        let mut covered: Vec<usize> = landings.iter().filter_map(|p| region.cell(*p)).collect();
        covered.sort_unstable();
        covered.dedup();
        region.covered = covered;
        Ok(region)
    }

    /// The region of a dataset's rows.
    pub fn of_dataset(data: &Dataset) -> Result<ReachableRegion> {
        let landings: Vec<[f64; 2]> = data.rows.iter().map(|r| [r[12], r[13]]).collect();
        ReachableRegion::new(&landings)
    }

    fn cell(&self, p: [f64; 2]) -> Option<usize> {
        let i = ((p[0] - self.corner[0]) / self.cell_m).floor();
        let j = ((p[1] - self.corner[1]) / self.cell_m).floor();
        let inside = |v: f64| v >= 0.0 && (v as usize) < self.columns;
        (inside(i) && inside(j)).then(|| j as usize * self.columns + i as usize)
    }

    fn centre(&self, cell: usize) -> [f64; 2] {
        let (j, i) = (cell / self.columns, cell % self.columns);
        [
            self.corner[0] + (i as f64 + 0.5) * self.cell_m,
            self.corner[1] + (j as f64 + 0.5) * self.cell_m,
        ]
    }

    /// Whether `p` lies in a covered cell.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.cell(p)
            .is_some_and(|c| self.covered.binary_search(&c).is_ok())
    }

    /// The reachable point nearest to `p` (the centre of the nearest covered cell; `p` itself
    /// when it is reachable), and its distance.
    pub fn nearest_reachable(&self, p: [f64; 2]) -> ([f64; 2], f64) {
        if self.contains(p) {
            return (p, 0.0);
        }
        self.covered
            .iter()
            .map(|&c| {
                let q = self.centre(c);
                (q, (q[0] - p[0]).hypot(q[1] - p[1]))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("the region has cells")
    }

    /// `count` goals drawn uniformly over the region (rejection sampling in the square).
    pub fn sample(&self, count: usize, rng: &mut impl rand::Rng) -> Vec<[f64; 2]> {
        let mut goals = Vec::with_capacity(count);
        while goals.len() < count {
            let p = [
                rng.random_range(-self.d_m..=self.d_m),
                rng.random_range(-self.d_m..=self.d_m),
            ];
            if self.contains(p) {
                goals.push(p);
            }
        }
        goals
    }
}

/// The paper's goal categories by distance r from the base's projection: A r < d/2,
/// B d/2 <= r < d, C r >= d.
pub fn category(goal: [f64; 2], d_m: f64) -> char {
    let r = goal[0].hypot(goal[1]);
    if r < 0.5 * d_m {
        'A'
    } else if r < d_m {
        'B'
    } else {
        'C'
    }
}
